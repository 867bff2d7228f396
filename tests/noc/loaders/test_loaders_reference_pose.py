"""The reference pose: the closed pose nearest to the file's, every joint free (issue 24, item 4).

Judged independently of the search: the planar four-bar's closed poses are known in closed
form (``fourbar.guess`` less its offset), so the nearest one to a pose is found by a dense
scan of both assembly branches, each angle shifted by whole turns to its nearest copy. The
optimality of the result is checked by the projected gradient of the distance
(:func:`noc.model.reference.stationarity`), and planted faults (no refinement, one start)
make the checks fail.
"""

from __future__ import annotations

import os
from pathlib import Path

import fourbar
import numpy as np
import pinocchio as pin
import pytest

import noc
from noc.model import reference, tracking
from noc.model.reference import ClosureProbe, LoopsLeftOpen, closest_closed_pose, stationarity

POSES = [np.zeros(3), np.array([0.3, -1.0, 0.2]), np.array([2.0, 1.0, -1.0]),
         np.array([0.5, 0.5, 0.5])]


@pytest.fixture(scope="module")
def chain() -> noc.ClosedChain:
    m = fourbar.model()
    return noc.ClosedChain(m, noc.find_closures(m), ["crank"], q_reference=fourbar.guess(0.3))


def nearest_by_scan(q_file: np.ndarray, n: int = 20001) -> float:
    """The distance from q_file to the nearest closed pose of the four-bar, by a dense scan."""
    theta = np.linspace(-np.pi, np.pi, n)
    best = np.inf
    for up in (True, False):
        Q = fourbar.guess(theta, up) - 0.05  # (3, n), closed in form
        Q = Q + 2 * np.pi * np.round((q_file[:, None] - Q) / (2 * np.pi))  # nearest turns
        best = min(best, float(np.linalg.norm(Q - q_file[:, None], axis=0).min()))
    return best


def test_the_scan_is_of_closed_poses(chain):
    for up in (True, False):
        for theta in (-2.0, 0.3, 1.7):
            q = fourbar.guess(theta, up) - 0.05
            assert np.linalg.norm(chain.residual(q)) < 1e-12


@pytest.mark.parametrize("k", range(len(POSES)))
def test_the_reference_is_the_nearest_closed_pose(chain, k):
    q_file = POSES[k]
    ref = closest_closed_pose(chain, q_file)
    assert np.linalg.norm(chain.residual(ref.q)) <= 1e-12
    assert ref.moved == pytest.approx(np.linalg.norm(ref.q - q_file), rel=1e-14)
    d = ref.moved
    assert stationarity(chain, q_file, ref.q) <= 1e-9 * max(d, 1.0)
    scan = nearest_by_scan(q_file)
    assert d <= scan + 1e-12  # no closed pose of the scan is nearer
    assert scan - d < 1e-6  # and the scan's best is it, to the scan's resolution
    # the same search on the model and closures alone (what a loader does)
    m = fourbar.model()
    probe = closest_closed_pose(ClosureProbe(m, noc.find_closures(m)), q_file)
    assert np.allclose(probe.q, ref.q, rtol=0, atol=1e-12) and probe.start == ref.start


def test_planted_faults_fail_the_checks(chain, monkeypatch):
    monkeypatch.setattr(reference, "REFINE_STEPS", 0)  # damped least squares only
    worst = max(stationarity(chain, q, closest_closed_pose(chain, q).q) for q in POSES)
    assert worst > 1e-6
    assert any(closest_closed_pose(chain, q).moved > nearest_by_scan(q) + 1e-6 for q in POSES)
    monkeypatch.undo()
    # one start only: the given pose's basin is not the nearest for some poses
    assert any(closest_closed_pose(chain, q, starts=1).moved > nearest_by_scan(q) + 1e-6
               for q in POSES)


def test_the_starts_are_seeded_and_counted(chain, monkeypatch):
    seen = []
    real = reference.solve_closure

    def spy(c, q0, free, tol, **kw):
        seen.append(q0.copy())
        return real(c, q0, free, tol, **kw)

    monkeypatch.setattr(reference, "solve_closure", spy)
    q_file = POSES[1]
    monkeypatch.setattr(reference, "REFINE_STEPS", 0)  # only the starts call solve_closure
    first = closest_closed_pose(chain, q_file)
    starts = [q.copy() for q in seen]
    assert len(starts) == reference.STARTS and np.array_equal(starts[0], q_file)
    rng = np.random.default_rng(reference.SEED)
    for k in range(1, reference.STARTS):
        dv = reference.PERTURBATION * rng.standard_normal(3)
        assert np.allclose(starts[k], pin.integrate(chain.model, q_file, dv), atol=1e-15)
    seen.clear()
    again = closest_closed_pose(chain, q_file)
    assert np.array_equal(again.q, first.q) and len(seen) == reference.STARTS


def test_start_of_uses_the_same_search(chain):
    guess = POSES[3]
    start = tracking.start_of(chain, guess)  # a guess: the first start that closes
    cheap = closest_closed_pose(chain, guess, chain.tol, exhaustive=False)
    assert np.array_equal(start.q, cheap.q) and start.moved == cheap.moved
    assert np.linalg.norm(chain.residual(start.q)) <= 1e-12
    m = fourbar.model()
    open_ref = noc.ClosedChain(m, noc.find_closures(m), ["crank"], q_reference=guess)
    full = closest_closed_pose(chain, guess, chain.tol)
    assert np.allclose(open_ref.reference_start.q, full.q, atol=1e-12)
    assert open_ref.reference_start.moved == pytest.approx(full.moved, rel=1e-12)


def two_fourbars(ground_b: float) -> str:
    """Two four-bars side by side on one root: loop a closes, loop b only if ground_b <= 2.4."""
    text = fourbar.URDF
    body = text.split("<robot name=\"fourbar\">", 1)[1].rsplit("</robot>", 1)[0]
    second = (body.replace('name="', 'name="b_').replace('link="', 'link="b_')
              .replace(f'<origin xyz="{fourbar.GROUND} 0 0"/>', f'<origin xyz="{ground_b} 0 0"/>'))
    second = second.replace('<link name="b_ground"/>', "")
    second = second.replace('link="b_ground"', 'link="ground"')
    return f'<?xml version="1.0"?>\n<robot name="two">{body}{second}</robot>\n'


def test_no_pose_closes_names_the_open_closures(tmp_path):
    urdf = two_fourbars(3.0)  # crank + coupler + rocker = 2.4 < 3: loop b cannot close
    model, _ = noc.read_urdf(urdf)
    closures = [noc.Closure("loop_1_point_1", "loop_1_point_2"),
                noc.Closure("b_loop_1_point_1", "b_loop_1_point_2")]
    with pytest.raises(LoopsLeftOpen) as info:
        closest_closed_pose(ClosureProbe(model, closures), pin.neutral(model))
    exc = info.value
    assert [label for label, _ in exc.open_closures] == [
        'point closure "b_loop_1_point_1" -- "b_loop_1_point_2"']
    # the best least squares stretches loop b straight: the gap is 3 - 2.4 m
    assert exc.open_closures[0][1] == pytest.approx(0.6, rel=1e-6)
    assert isinstance(exc, noc.NotConverged) and exc.starts == reference.STARTS
    with pytest.raises(noc.errors.InvalidFile) as info:
        noc.chain_from_urdf(urdf, ["crank", "b_crank"], closures=closures)
    msg = str(info.value)
    assert "could not be assembled" in msg and "b_loop_1_point_1" in msg
    assert '"loop_1_point_1"' not in msg and "residual 0.6" in msg
    assert info.value.open_closures == exc.open_closures
    # a pair that can close loads, its reference the nearest closed pose
    good = two_fourbars(1.0)
    chain = noc.chain_from_urdf(good, ["crank", "b_crank"], closures=closures)
    q0 = pin.neutral(chain.model)
    assert np.linalg.norm(chain.residual(chain.q_reference)) <= 1e-12
    assert stationarity(chain, q0, chain.q_reference) <= 1e-9


def test_the_mjcf_pose_is_closed_by_the_same_search():
    path = Path(__file__).parents[2] / "data" / "loaders" / "fourbar.xml"  # no keyframe
    chain = noc.chain_from_mjcf(path)
    model, closures, _ = noc.loaders.read_mjcf(path)
    q0 = pin.neutral(model)
    assert np.linalg.norm(chain.residual(q0)) > 0.1  # its qpos0 does not close the loop
    expected = closest_closed_pose(ClosureProbe(model, closures), q0)
    assert np.allclose(chain.q_reference, expected.q, atol=1e-12)
    assert stationarity(chain, q0, chain.q_reference) <= 1e-9


EPR = os.environ.get("NOC_EXAMPLE_PARALLEL_ROBOTS")
needs_epr = pytest.mark.skipif(
    not EPR, reason="set NOC_EXAMPLE_PARALLEL_ROBOTS to the robots folder of Gepetto's "
    "example-parallel-robots to run the published robots")


def _published(name: str) -> tuple[Path, Path]:
    folder = Path(EPR or "") / name
    return folder / "robot.urdf", folder / "robot.yaml"


@needs_epr
@pytest.mark.parametrize("name", ["digit_like", "wl16_like"])
def test_published_legs_close_with_their_motors_free(name):
    urdf, yaml = _published(name)
    model, _ = noc.read_urdf(urdf)
    described = noc.loaders.read_closure_file(yaml)
    model = described.apply(model)
    probe = ClosureProbe(model, described.closures)
    q0 = pin.neutral(model)
    assert np.linalg.norm(noc.model.closing.residual_and_jacobian(probe, q0)[0]) > 1e-3
    ref = closest_closed_pose(probe, q0)
    r, _ = noc.model.closing.residual_and_jacobian(probe, ref.q)
    assert np.linalg.norm(r) <= 1e-12
    assert stationarity(probe, q0, ref.q) <= 1e-9 * max(ref.moved, 1.0)
    # the motors held at zero, the loops stay open, or close far from the file's pose
    idx = [model.joints[model.getJointId(n)].idx_v for n in described.actuated]
    passive = np.array([i for i in range(model.nv) if i not in idx])
    try:
        held = noc.model.closing.solve_closure(probe, q0, passive, 1e-12)
    except noc.NotConverged:
        pass
    else:
        assert np.linalg.norm(pin.difference(model, q0, held)) > ref.moved + 1.0
    try:
        chain = noc.chain_from_urdf(urdf, closures=yaml)
    except noc.MobilityError as exc:  # idle spins, counted at the closed reference pose
        assert exc.exact and np.allclose(exc.q, ref.q, atol=1e-12)
    else:
        assert np.allclose(chain.q_reference, ref.q, atol=1e-12)


@needs_epr
def test_kangaroo_is_refused_with_its_open_closures_named():
    urdf, yaml = _published("kangaroo_like")
    with pytest.raises(noc.errors.InvalidFile) as info:
        noc.chain_from_urdf(urdf, closures=yaml)
    opened = info.value.open_closures
    assert opened and max(value for _, value in opened) > 0.05  # centimetres, not round-off
    for label, value in opened:
        assert label in str(info.value) and value > reference.OPEN
