"""Trajectories: exact derivatives, the paper's seed, the aggressive motion, CSV input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from noc.errors import ShapeError
from psp3_pin import kinematics as kin
from psp3_pin.errors import InvalidParameter
from psp3_pin.model.params import Psp3Params
from psp3_pin.trajectories import (
    NAMES,
    JointSinusoid,
    Motion,
    Quintic,
    QuinticScalar,
    Sine,
    TaskSpaceMotion,
    Trajectory,
    aggressive,
    from_csv,
    named,
    seed,
)

PARAMS = Psp3Params()


def task_quintic() -> TaskSpaceMotion:
    return TaskSpaceMotion(PARAMS, z=QuinticScalar(0.45, 0.55, 1.5),
                           theta=Sine(0.02, math.radians(10.0), 3.0, phase=0.3),
                           phi=QuinticScalar(math.radians(-12.0), math.radians(8.0), 1.5),
                           duration=1.5, name="mixed")


MOTIONS = {
    "seed": seed(),
    "sinusoid": JointSinusoid((0.45, 0.5, 0.55), (0.02, 0.01, 0.03), (3.0, 7.0, 1.0),
                              phase=(0.1, -0.2, 1.0), duration=3.0),
    "quintic": Quintic((0.45, 0.5, 0.55), (0.55, 0.48, 0.5), 1.2),
    "aggressive": aggressive(),
    "task": task_quintic(),
}


def rel_err(approx: np.ndarray, exact: np.ndarray) -> float:
    return float(np.max(np.abs(approx - exact)) / max(np.max(np.abs(exact)), 1e-300))


# --------------------------------------------------------------------- exact derivatives


@pytest.mark.parametrize("key", list(MOTIONS))
def test_derivatives_match_finite_differences(key):
    motion = MOTIONS[key]
    # interior times, plus some outside [0, duration] (held or continued laws)
    t = np.linspace(-0.3, motion.duration + 0.3, 97)
    # away from the ends of piecewise laws (the jerk jumps there)
    t = t[(np.abs(t) > 1e-2) & (np.abs(t - motion.duration) > 1e-2)]
    traj = motion.evaluate(t)
    h = 1e-5
    fd_da = (motion.evaluate(t + h).a - motion.evaluate(t - h).a) / (2.0 * h)
    assert rel_err(fd_da, traj.da) < 1e-7
    h2 = 1e-3
    d = {k: motion.evaluate(t + k * h2).da for k in (-2, -1, 1, 2)}
    fd_dda = (-d[2] + 8.0 * d[1] - 8.0 * d[-1] + d[-2]) / (12.0 * h2)
    assert rel_err(fd_dda, traj.dda) < 1e-7


@pytest.mark.parametrize("law", [Sine(0.1, 0.3, 4.0, 0.7), QuinticScalar(-0.2, 0.5, 0.8)])
def test_scalar_law_derivatives(law):
    t = np.linspace(-0.2, 1.0, 61)
    t = t[(np.abs(t) > 1e-2) & (np.abs(t - 0.8) > 1e-2)]  # the quintic's jerk jumps at the ends
    x, dx, ddx = law.evaluate(t)
    h = 1e-5
    assert rel_err((law.evaluate(t + h)[0] - law.evaluate(t - h)[0]) / (2 * h), dx) < 1e-7
    assert rel_err((law.evaluate(t + h)[1] - law.evaluate(t - h)[1]) / (2 * h), ddx) < 1e-7
    assert x.shape == dx.shape == ddx.shape == t.shape


def test_evaluate_scalar_time_and_state():
    motion = MOTIONS["aggressive"]
    one = motion.evaluate(0.37)
    assert len(one) == 1 and one.a.shape == (1, 3) and one.task.shape == (1, 3)
    a, da, dda = motion.state(0.37)
    batch = motion.evaluate(np.array([0.1, 0.37]))
    np.testing.assert_allclose(a, batch.a[1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(da, batch.da[1], rtol=0, atol=1e-13)
    np.testing.assert_allclose(dda, batch.dda[1], rtol=0, atol=1e-11)


def test_sample_is_uniform_and_inclusive():
    traj = MOTIONS["quintic"].sample(11)
    np.testing.assert_allclose(traj.t, np.linspace(0.0, 1.2, 11))
    assert traj.duration == pytest.approx(1.2)
    with pytest.raises(InvalidParameter):
        MOTIONS["quintic"].sample(1)


def test_evaluate_rejects_bad_times():
    with pytest.raises(ShapeError) as info:
        MOTIONS["seed"].evaluate(np.array([0.0, 0.2, 0.1]))
    assert info.value.row == 2
    with pytest.raises(ShapeError) as info:
        MOTIONS["aggressive"].evaluate(np.array([0.0, 0.2, 0.2]))
    assert info.value.row == 2
    with pytest.raises(ShapeError):
        MOTIONS["seed"].evaluate(np.array([0.0, np.nan]))
    with pytest.raises(ShapeError):
        MOTIONS["seed"].evaluate(np.zeros((2, 2)))
    with pytest.raises(ShapeError):
        MOTIONS["quintic"].evaluate("0.1")


# ------------------------------------------------------------------------------- seed


def test_seed_matches_table_3_in_centimetres():
    traj = seed().evaluate(np.array([0.0, 0.3, 1.1, 2.0]))
    t = traj.t
    np.testing.assert_allclose(traj.a[1, 0], 0.5 + 0.01 * 5.0 / 3.0 * math.sin(1.5),
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(traj.a[:, 0], 0.5 + 0.01 * 5 / 3 * np.sin(5 * t), atol=1e-15)
    np.testing.assert_allclose(traj.a[:, 1], 0.5 + 0.01 * 5 / 6 * np.sin(2 * t), atol=1e-15)
    np.testing.assert_allclose(traj.a[:, 2], 0.5, atol=0)
    np.testing.assert_allclose(traj.da[:, 0], 0.01 * 25 / 3 * np.cos(5 * t), atol=1e-15)
    np.testing.assert_allclose(traj.da[:, 1], 0.01 * 10 / 6 * np.cos(2 * t), atol=1e-15)
    np.testing.assert_allclose(traj.dda[:, 0], -0.01 * 125 / 3 * np.sin(5 * t), atol=1e-14)
    np.testing.assert_allclose(traj.dda[:, 1], -0.01 * 20 / 6 * np.sin(2 * t), atol=1e-15)
    np.testing.assert_array_equal(traj.da[:, 2], 0.0)
    assert seed().duration == 2.0 and traj.task is None


def test_seed_follows_home():
    params = PARAMS.replace(home_a=(0.4, 0.45, 0.5))
    np.testing.assert_allclose(seed(params).evaluate(0.0).a[0], (0.4, 0.45, 0.5), atol=0)
    kin.direct_kinematics(PARAMS, seed().sample(401).a)  # inside the workspace and limits


# ------------------------------------------------------------------------- aggressive


def test_aggressive_within_limits_and_large():
    traj = aggressive().sample(2001)
    pose = kin.direct_kinematics(PARAMS, traj.a, check_limits=False)
    kin.check_limits(PARAMS, pose)  # raises WorkspaceError otherwise
    lo, hi = PARAMS.a_limits
    assert np.all((traj.a > lo) & (traj.a < hi))
    tilt = np.degrees(np.abs(traj.task[:, 1:]))
    assert tilt[:, 0].max() >= 15.0 and tilt[:, 1].max() >= 15.0 - 1e-9
    tilt_normal = np.degrees(np.arccos(pose.rotation[:, 2, 2]))
    assert tilt_normal.max() >= 15.0
    rates = kin.rates_from_actuated(PARAMS, pose, traj.da, traj.dda)
    peak_ddz = np.abs(rates.acceleration[:, 2]).max()
    assert abs(peak_ddz - 9.81) < 0.1 * 9.81
    assert abs(peak_ddz - 0.04 * (5 * math.pi) ** 2) < 1e-6


@pytest.mark.parametrize("key", ["aggressive", "task"])
def test_task_space_round_trip(key):
    traj = MOTIONS[key].sample(301)
    pose = kin.direct_kinematics(PARAMS, traj.a)
    np.testing.assert_allclose(pose.position[:, 2], traj.task[:, 0], rtol=0, atol=1e-10)
    np.testing.assert_allclose(pose.angles[:, :2], traj.task[:, 1:], rtol=0, atol=1e-10)
    # the rates too: actuated rates back to the task rates
    rates = kin.rates_from_actuated(PARAMS, pose, traj.da, traj.dda)
    motion = MOTIONS[key]
    for col, law in enumerate((motion.z, motion.theta, motion.phi)):
        _, dx, ddx = law.evaluate(traj.t)
        got_d = rates.velocity[:, 2] if col == 0 else rates.angle_rates[:, col - 1]
        got_dd = rates.acceleration[:, 2] if col == 0 else rates.angle_accelerations[:, col - 1]
        np.testing.assert_allclose(got_d, dx, rtol=0, atol=1e-9)
        np.testing.assert_allclose(got_dd, ddx, rtol=0, atol=1e-8)


def test_task_space_limits_checked():
    from psp3_pin.errors import WorkspaceError

    motion = TaskSpaceMotion(PARAMS, Sine(0.5, 0.0, 1.0), Sine(0.0, math.radians(50), 1.0),
                             Sine(0.0, 0.0, 1.0), duration=2.0)
    with pytest.raises(WorkspaceError) as info:
        motion.sample(201)
    assert info.value.sample is not None
    loose = TaskSpaceMotion(PARAMS, motion.z, motion.theta, motion.phi, 2.0, check_limits=False)
    assert len(loose.sample(201)) == 201


# ---------------------------------------------------------------------------- quintic


def test_quintic_boundary_conditions():
    start, goal = np.array([0.45, 0.5, 0.55]), np.array([0.55, 0.48, 0.5])
    q = Quintic(start, goal, 1.2)
    traj = q.evaluate(np.array([-1.0, 0.0, 0.6, 1.2, 5.0]))
    np.testing.assert_allclose(traj.a[[0, 1]], [start, start], atol=1e-15)
    np.testing.assert_allclose(traj.a[[3, 4]], [goal, goal], atol=1e-15)
    np.testing.assert_allclose(traj.a[2], 0.5 * (start + goal), atol=1e-15)
    np.testing.assert_array_equal(traj.da[[0, 1, 3, 4]], 0.0)
    np.testing.assert_allclose(traj.dda[[0, 1, 3, 4]], 0.0, atol=1e-15)
    # peak speed of the profile 15 / 8 delta / T at the middle
    np.testing.assert_allclose(traj.da[2], 15.0 / 8.0 * (goal - start) / 1.2, rtol=1e-14)


@pytest.mark.parametrize("bad", [
    dict(start=(0.4, 0.5), goal=(0.5, 0.5, 0.5), duration=1.0),
    dict(start=(0.4, 0.5, np.nan), goal=(0.5, 0.5, 0.5), duration=1.0),
    dict(start=(0.4, 0.5, 0.5), goal=(0.5, 0.5, 0.5), duration=0.0),
    dict(start=(0.4, 0.5, 0.5), goal=(0.5, 0.5, 0.5), duration=-1.0),
])
def test_motion_parameters_validated(bad):
    with pytest.raises(InvalidParameter):
        Quintic(**bad)


def test_other_parameters_validated():
    with pytest.raises(InvalidParameter):
        JointSinusoid((0.5,) * 3, (0.0,) * 3, (1.0,) * 3, duration=-2.0)
    with pytest.raises(InvalidParameter):
        Sine(0.0, "1", 1.0)
    with pytest.raises(InvalidParameter):
        QuinticScalar(0.0, 1.0, 0.0)
    with pytest.raises(InvalidParameter):
        TaskSpaceMotion(PARAMS, 0.5, Sine(0, 0, 1), Sine(0, 0, 1))
    with pytest.raises(InvalidParameter):
        TaskSpaceMotion("params", Sine(0, 0, 1), Sine(0, 0, 1), Sine(0, 0, 1))


# -------------------------------------------------------------------------- Trajectory


def test_trajectory_validation_and_columns():
    t = np.array([0.0, 0.1, 0.2])
    a = np.full((3, 3), 0.5)
    traj = Trajectory(t, a, np.zeros((3, 3)), np.zeros((3, 3)), "x")
    assert len(traj) == 3 and traj.duration == pytest.approx(0.2)
    cols = traj.as_columns()
    assert list(cols) == ["t", "a1", "a2", "a3", "da1", "da2", "da3", "dda1", "dda2", "dda3"]
    np.testing.assert_array_equal(cols["a2"], a[:, 1])
    with pytest.raises(ValueError):
        traj.a[0, 0] = 1.0  # read-only
    with pytest.raises(ShapeError) as info:
        Trajectory(np.array([0.0, 0.1, 0.1]), a, a, a)
    assert info.value.row == 2
    with pytest.raises(ShapeError):
        Trajectory(t, a[:2], a, a)
    bad = a.copy()
    bad[1, 2] = np.inf
    with pytest.raises(ShapeError) as info:
        Trajectory(t, a, bad, a)
    assert info.value.row == 1
    with pytest.raises(ShapeError):
        Trajectory(t, a, a, a, task=np.zeros((3, 2)))


def test_named_registry():
    assert set(NAMES) == {"seed", "aggressive"}
    assert isinstance(named("seed"), Motion) and named("seed").name == "seed"
    assert named("aggressive").name == "aggressive"
    with pytest.raises(InvalidParameter) as info:
        named("nope")
    assert "seed" in str(info.value) and "aggressive" in str(info.value)


# --------------------------------------------------------------------------------- CSV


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
