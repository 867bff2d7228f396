"""Trajectories from CSV files: exact columns, spline derivatives, smoothing, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from trajectory_motions import rel_err

from noc.errors import ShapeError
from psp3_pin.errors import InvalidParameter
from psp3_pin.trajectories import JointSinusoid, Trajectory, from_csv


def _known(n: int = 401) -> Trajectory:
    return JointSinusoid((0.45, 0.5, 0.55), (0.02, 0.01, 0.015), (3.0, 5.0, 2.0),
                         phase=(0.2, 1.0, -0.5), duration=2.0).sample(n)


def _write(path, header, rows):
    with path.open("w", newline="") as handle:
        handle.write(",".join(header) + "\n")
        for row in rows:
            handle.write(",".join(repr(float(v)) if not isinstance(v, str) else v
                                  for v in row) + "\n")


def test_from_csv_with_derivatives_is_exact(tmp_path):
    known = _known()
    cols = known.as_columns()
    header = ["note", *reversed(list(cols))]  # order free, one extra column
    rows = [[str(k), *(cols[h][k] for h in header[1:])] for k in range(len(known))]
    path = tmp_path / "exact.csv"
    _write(path, header, rows)
    before = path.read_bytes()
    traj = from_csv(path)
    assert path.read_bytes() == before
    assert traj.name == "exact" and traj.task is None
    for name in ("t", "a", "da", "dda"):
        np.testing.assert_array_equal(getattr(traj, name), getattr(known, name))


def test_from_csv_spline_derivatives(tmp_path):
    known = _known()
    cols = known.as_columns()
    partial = tmp_path / "partial.csv"
    _write(partial, ["t", "a1", "a2", "a3", "da1"],
           [[cols[h][k] for h in ("t", "a1", "a2", "a3", "da1")] for k in range(len(known))])
    with pytest.raises(InvalidParameter, match="da1 but not da2"):  # never ignored silently
        from_csv(partial)
    path = tmp_path / "positions.csv"
    _write(path, ["t", "a1", "a2", "a3", "extra"],
           [[*(cols[h][k] for h in ("t", "a1", "a2", "a3")), 1.0] for k in range(len(known))])
    before = path.read_bytes()
    traj = from_csv(path)
    assert path.read_bytes() == before
    np.testing.assert_array_equal(traj.a, known.a)  # positions kept
    # 401 samples over 2 s (h = 5 ms): measured 8e-13 / 6e-10 inside, 8e-10 / 2e-7 overall
    inner = slice(10, -10)
    assert rel_err(traj.da[inner], known.da[inner]) < 1e-11
    assert rel_err(traj.dda[inner], known.dda[inner]) < 1e-8
    assert rel_err(traj.da, known.da) < 1e-8  # ends included
    assert rel_err(traj.dda, known.dda) < 1e-6


def test_from_csv_smoothing(tmp_path, rng):
    known = _known()
    noisy = known.a + 1e-5 * rng.standard_normal(known.a.shape)
    path = tmp_path / "noisy.csv"
    _write(path, ["t", "a1", "a2", "a3"],
           [[known.t[k], *noisy[k]] for k in range(len(known))])
    gcv = from_csv(path, smoothing="gcv")
    assert not np.array_equal(gcv.a, noisy)  # positions replaced by the spline's
    inner = slice(20, -20)  # the natural cubic spline has zero curvature at the ends
    assert np.max(np.abs(gcv.a[inner] - known.a[inner])) < 1e-5  # below the noise
    assert rel_err(gcv.da[inner], known.da[inner]) < 0.02
    fixed = from_csv(path, smoothing=0.0)  # lam = 0: interpolating cubic spline
    np.testing.assert_allclose(fixed.a, noisy, atol=1e-12)
    for bad in (-1.0, "fast", True, math.inf):
        with pytest.raises(InvalidParameter):
            from_csv(path, smoothing=bad)


def test_from_csv_errors(tmp_path):
    known = _known(20)
    rows = [[known.t[k], *known.a[k]] for k in range(len(known))]
    header = ["t", "a1", "a2", "a3"]

    with pytest.raises(InvalidParameter) as info:
        from_csv(tmp_path / "absent.csv")
    assert "no such file" in str(info.value)

    missing = tmp_path / "missing.csv"
    _write(missing, ["t", "a1", "a3"], [[r[0], r[1], r[3]] for r in rows])
    with pytest.raises(InvalidParameter) as info:
        from_csv(missing)
    assert "a2" in str(info.value)

    swapped = [list(r) for r in rows]
    swapped[7][0], swapped[8][0] = swapped[8][0], swapped[7][0]
    back = tmp_path / "back.csv"
    _write(back, header, swapped)
    before = back.read_bytes()
    with pytest.raises(ShapeError) as info:
        from_csv(back)
    assert info.value.row == 8 and "line 10" in str(info.value)
    assert back.read_bytes() == before

    garbage = [[repr(float(v)) for v in r] for r in rows]
    garbage[3][2] = "abc"
    bad = tmp_path / "bad.csv"
    _write(bad, header, garbage)
    with pytest.raises(InvalidParameter) as info:
        from_csv(bad)
    assert "line 5" in str(info.value) and "a2" in str(info.value)

    short = tmp_path / "short.csv"
    _write(short, header, rows[:5])
    with pytest.raises(InvalidParameter) as info:
        from_csv(short)
    assert "at least 6" in str(info.value)

    ragged = tmp_path / "ragged.csv"
    _write(ragged, header, [*rows[:6], rows[6][:3]])
    with pytest.raises(InvalidParameter) as info:
        from_csv(ragged)
    assert "line 8" in str(info.value)

    nan = tmp_path / "nan.csv"
    _write(nan, header, [*rows[:6], [rows[6][0], np.nan, 0.5, 0.5], *rows[7:]])
    with pytest.raises(ShapeError) as info:
        from_csv(nan)
    assert info.value.row == 6

    empty = tmp_path / "empty.csv"
    empty.write_text("")
    with pytest.raises(InvalidParameter):
        from_csv(empty)
    with pytest.raises(InvalidParameter):
        from_csv(tmp_path)  # a directory
