"""The workspace map: reachability agrees with the kinematics' own limit checks."""

import numpy as np
import pytest

from psp3_pin import Psp3Params, WorkspaceError
from psp3_pin import kinematics as kin
from psp3_pin.viz.workspace import workspace_figure
from psp3_pin.workspace import actuator_space_map, margins, task_space_map

P = Psp3Params()


@pytest.fixture(scope="module")
def ws():
    return task_space_map(P, resolution=9, tilt_max=np.radians(45))


def test_no_nan_and_consistent_fields(ws):
    assert ws.reachable.shape == (9, 9, 9)
    assert not np.isnan(ws.margin).any() and not np.isnan(ws.condition).any()
    assert np.all(ws.margin[ws.reachable] >= 0)
    assert np.all(np.isfinite(ws.condition[ws.reachable]))
    assert np.all(ws.condition[ws.reachable] >= 1.0)
    assert 0.0 < ws.fraction_reachable < 1.0
    assert "reachable" in ws.summary()


def test_reachability_equals_the_limit_check_sample_by_sample(ws):
    z, th, ph = ws.axes
    for i, j, k in np.ndindex(ws.reachable.shape):
        try:
            kin.inverse_kinematics(P, z[i], th[j], ph[k])
            ok = True
        except WorkspaceError:
            ok = False
        assert ok == ws.reachable[i, j, k], (z[i], th[j], ph[k])


def test_home_is_central_and_margins_match_a_hand_computation():
    home = kin.direct_kinematics(P, np.array([0.5, 0.5, 0.5]))
    # a at the middle of [0.2, 0.8] (margin 1), b = 0.18 in [0.05, 0.35]: (0.15-0.02)/0.15
    assert float(margins(P, home)) == pytest.approx((0.15 - 0.02) / 0.15, rel=1e-12)
    ws = task_space_map(P, z=[0.5], theta=[0.0], phi=[0.0])
    assert ws.reachable.item() and ws.margin.item() == pytest.approx((0.15 - 0.02) / 0.15)


def test_actuator_map_agrees_with_direct_kinematics():
    wa = actuator_space_map(P, resolution=5)
    a1, a2, a3 = wa.axes
    for i, j, k in np.ndindex(wa.reachable.shape):
        a = np.array([a1[i], a2[j], a3[k]])
        try:
            kin.direct_kinematics(P, a)
            ok = True
        except WorkspaceError:
            ok = False
        assert ok == wa.reachable[i, j, k], a


def test_figure_draws(ws, tmp_path):
    from psp3_pin.viz import plots

    plots.save(workspace_figure(ws), tmp_path / "ws.png")
    assert (tmp_path / "ws.png").stat().st_size > 1000


def test_workspace_command(tmp_path, capsys):
    import csv

    from psp3_pin.cli import main

    out, png = tmp_path / "ws.csv", tmp_path / "ws.png"
    assert main(["workspace", "--resolution", "5", "--output", str(out), "--plot",
                 str(png)]) == 0
    assert "reachable" in capsys.readouterr().out
    with open(out) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 125
    assert {r["reachable"] for r in rows} == {"0.0", "1.0"}
    assert png.stat().st_size > 1000
    assert main(["workspace", "--resolution", "5", "--output", str(out)]) == 2  # exists
    assert main(["workspace", "--resolution", "1"]) == 2
    assert main(["workspace", "--space", "actuator", "--plot", str(tmp_path / "a.png")]) == 2
    assert main(["workspace", "--space", "actuator", "--resolution", "4"]) == 0


# ------------------------------------------------- the batched maps against one sample at a time
# The reference is written here from the public kinematics, one sample at a time, with the
# definitions of the module docstring (margins by hand, the velocity map from
# kin.rates_from_actuated, inf where it raises).

def _reference(params, kind, axes):
    from psp3_pin import SingularConfiguration

    shape = tuple(len(a) for a in axes)
    reachable = np.zeros(shape, dtype=bool)
    margin = np.full(shape, -np.inf)
    condition = np.full(shape, np.inf)
    r = float(np.mean(params.rail_radii))

    def frac(x, lo, hi):
        half = 0.5 * (hi - lo)
        return float(np.min((half - np.abs(np.asarray(x) - 0.5 * (lo + hi))) / half))

    for ijk in np.ndindex(shape):
        v = [axes[n][ijk[n]] for n in range(3)]
        try:
            pose = (kin.inverse_kinematics(params, *v, check_limits=False) if kind == "task"
                    else kin.direct_kinematics(params, np.array(v), check_limits=False))
        except WorkspaceError:
            continue
        margin[ijk] = min(frac(pose.a, *params.a_limits), frac(pose.b, *params.b_limits),
                          frac(pose.angles, -params.angle_limit, params.angle_limit))
        reachable[ijk] = margin[ijk] >= 0.0
        J = np.empty((3, 3))
        try:
            for k in range(3):
                rates = kin.rates_from_actuated(params, pose, np.eye(3)[k])
                J[:, k] = rates.velocity[2], r * rates.angle_rates[0], r * rates.angle_rates[1]
        except SingularConfiguration:
            continue
        condition[ijk] = np.linalg.cond(J)
    return reachable, margin, condition


def _assert_same(ws, ref):
    reachable, margin, condition = ref
    assert np.array_equal(ws.reachable, reachable)
    for got, want in ((ws.margin, margin), (ws.condition, condition)):
        assert np.array_equal(np.isinf(got), np.isinf(want))
        fin = np.isfinite(want)
        assert np.all(np.abs(got[fin] - want[fin]) <= 1e-12 * np.maximum(np.abs(want[fin]), 1))


@pytest.mark.parametrize("resolution, tilt_deg", [(9, 45.0), (8, 30.0), (11, 80.0), (7, 89.5)])
def test_task_map_equals_the_sample_by_sample_kinematics(resolution, tilt_deg):
    ws = task_space_map(P, resolution=resolution, tilt_max=np.radians(tilt_deg))
    _assert_same(ws, _reference(P, "task", ws.axes))
    if tilt_deg > 60:  # well past the region where every sample has a solution
        assert np.isinf(ws.margin).mean() > 0.3


def test_task_map_with_unsolvable_and_steep_samples():
    from common import NONSYM

    axes = (np.array([-2e3, 0.1, 0.45, 0.7, 1.2]), np.radians([-95, -90, -60, -20, 0, 35, 89.9]),
            np.radians([-89.9, -50, -5, 0, 10, 70, 90]))
    for params in (P, NONSYM):
        ws = task_space_map(params, z=axes[0], theta=axes[1], phi=axes[2])
        _assert_same(ws, _reference(params, "task", axes))
        assert not ws.reachable[0].any() and np.isinf(ws.margin[0]).all()  # |z| > MAX_POSITION


@pytest.mark.parametrize("resolution", [5, 9])
def test_actuator_map_equals_the_sample_by_sample_kinematics(resolution):
    ws = actuator_space_map(P, resolution=resolution)
    _assert_same(ws, _reference(P, "actuator", ws.axes))


def test_actuator_map_beyond_the_stroke():
    from common import NONSYM

    g = np.linspace(-0.4, 1.4, 8)
    for params in (P, NONSYM):
        ws = actuator_space_map(params, a1=g, a2=g[::-1], a3=np.linspace(0.3, 0.9, 5))
        _assert_same(ws, _reference(params, "actuator", ws.axes))
        assert np.isinf(ws.margin).any() and ws.reachable.any()


def test_cond9_bound_is_an_upper_bound_within_a_small_factor(rng):
    from common import NONSYM

    from psp3_pin.workspace import _cond9_bound

    for params in (P, NONSYM):
        a = rng.uniform(*params.a_limits, size=(4000, 3))
        a[:40] = 0.5 + rng.normal(scale=1e-9, size=(40, 3))  # near level, well conditioned
        ok = [k for k in range(len(a)) if _solves(params, a[k])]
        pose = kin.direct_kinematics(params, a[ok], check_limits=False)
        mats = np.zeros((len(ok), 9, 9))
        u = np.einsum("nkj,ij->nik", pose.rotation, params.arm_directions)
        for i in range(3):
            ux, uy, uz = u[:, i].T
            skew = np.zeros((len(ok), 3, 3))
            skew[:, 0, 1], skew[:, 0, 2], skew[:, 1, 2] = -uz, uy, -ux
            skew = skew - np.swapaxes(skew, 1, 2)
            mats[:, 3 * i:3 * i + 3, 0:3] = np.eye(3)
            mats[:, 3 * i:3 * i + 3, 3:6] = -pose.b[:, i, None, None] * skew
            mats[:, 3 * i:3 * i + 3, 6 + i] = u[:, i]
        exact = np.linalg.cond(mats)
        bound = _cond9_bound(params, pose.b)
        assert np.all(bound >= exact * (1 - 1e-12))
        assert np.all(bound <= 10.0 * exact)
    # singular blocks: collinear arm tips (Z) and a singular C give an infinite bound
    b = np.array([[0.2, 0.0, 0.0], [0.0, 0.0, 0.0]])
    assert np.all(_cond9_bound(P, b) > 1e15)


def test_the_svd_decides_where_the_bound_is_not_conclusive(monkeypatch):
    import psp3_pin.workspace as w

    grid = {"resolution": 9, "tilt_max": np.radians(80)}
    fast = task_space_map(P, **grid)
    monkeypatch.setattr(w, "_cond9_bound", lambda params, b: np.full(len(b), np.inf))
    slow = task_space_map(P, **grid)
    assert np.array_equal(fast.reachable, slow.reachable)
    assert np.array_equal(fast.condition, slow.condition)
    monkeypatch.setattr(w.kin, "CONDITION_THRESHOLD", 2.0)  # every sample is now "singular"
    none = task_space_map(P, **grid)
    assert np.isinf(none.condition).all() and np.array_equal(none.reachable, fast.reachable)


def _solves(params, a):
    try:
        kin.direct_kinematics(params, a, check_limits=False)
    except WorkspaceError:
        return False
    return True


# --------------------------------------------------------------------- progress and memory


@pytest.mark.parametrize("space", ["task", "actuator"])
def test_progress_counts_every_sample_once_per_chunk(space):
    from psp3_pin.workspace import CHUNK

    calls = []
    if space == "task":
        ws = task_space_map(P, resolution=29, tilt_max=np.radians(80), progress=calls.append)
    else:
        ws = actuator_space_map(P, resolution=29, progress=calls.append)
    total = ws.reachable.size
    assert sum(calls) == total == 29**3
    assert len(calls) == -(-total // CHUNK) > 1
    assert all(isinstance(c, int) and 0 < c <= CHUNK for c in calls)
    assert calls == [CHUNK] * (len(calls) - 1) + [total - CHUNK * (len(calls) - 1)]


@pytest.mark.parametrize("bad", [3, "tqdm", object()])
def test_a_progress_that_is_not_callable_is_refused(bad):
    from psp3_pin import InvalidParameter, Psp3Error

    for fn in (task_space_map, actuator_space_map):
        with pytest.raises(InvalidParameter, match="progress") as info:
            fn(P, resolution=3, progress=bad)
        assert isinstance(info.value, Psp3Error) and info.value.value is bad


def test_bad_grids_are_refused():
    from psp3_pin import InvalidParameter

    for kwargs in ({"resolution": 0}, {"resolution": 2.5}, {"resolution": True},
                   {"tilt_max": np.nan}, {"tilt_max": -0.1}, {"z": [0.5, np.nan]},
                   {"theta": []}, {"phi": np.zeros((2, 2))}, {"z": "high"}):
        with pytest.raises(InvalidParameter, match=next(iter(kwargs))):
            task_space_map(P, **kwargs)
    with pytest.raises(InvalidParameter, match="a2"):
        actuator_space_map(P, a2=[0.5, np.inf])
    ws = task_space_map(P, z=0.5, theta=0.0, phi=[0.0, 0.1])  # scalars are 1-sample axes
    assert ws.reachable.shape == (1, 1, 2)


def test_peak_memory_does_not_grow_with_the_grid():
    import tracemalloc

    # 45^3 = 91125 samples, several chunks; the output arrays take 17 bytes per sample
    # (1.5 MB). Evaluating the whole grid at once took more than 200 MB here.
    tracemalloc.start()
    try:
        ws = task_space_map(P, resolution=45, tilt_max=np.radians(40))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    output = ws.reachable.nbytes + ws.margin.nbytes + ws.condition.nbytes
    assert peak < output + 100e6, peak / 1e6
