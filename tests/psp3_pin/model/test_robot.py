"""Psp3: models per cut, full configurations, and closure residuals evaluated by Pinocchio."""

import numpy as np
import pinocchio as pin
import pytest

import noc
from psp3_pin import InvalidParameter, Psp3, Psp3Params, ShapeError, WorkspaceError

NONSYM = Psp3Params(rail_radii=(0.17, 0.19, 0.2), rail_angles=(0.0, 2.0, 4.3),
                    arm_angles=(0.0, 2.2, 4.2))


@pytest.fixture(scope="module", params=["seed", "nonsym"])
def robot(request):
    return Psp3() if request.param == "seed" else Psp3(NONSYM)


def random_task(rng, n, tilt_deg=20.0, heave=0.05):
    z = 0.5 + rng.uniform(-heave, heave, n)
    theta, phi = np.radians(rng.uniform(-tilt_deg, tilt_deg, (2, n)))
    return z, theta, phi


def frame_gap(model, q, closure):
    """Distance (and rotation angle for welds) between closure frames, from Pinocchio."""
    d = model.createData()
    pin.framesForwardKinematics(model, d, q)
    o1, o2 = d.oMf[model.getFrameId(closure.frame1)], d.oMf[model.getFrameId(closure.frame2)]
    gap = np.linalg.norm(o1.translation - o2.translation)
    if closure.kind == "frame":
        gap = max(gap, np.linalg.norm(pin.log3(o1.rotation.T @ o2.rotation)))
    return gap


def test_home_pose():
    r = Psp3()
    pose = r.direct_kinematics(np.array([0.5, 0.5, 0.5]))
    assert pose.position == pytest.approx([0.0, 0.0, 0.5], abs=1e-15)
    assert pose.b == pytest.approx([0.18] * 3, abs=1e-15)
    assert np.abs(pose.rotation - np.eye(3)).max() < 1e-15


@pytest.mark.parametrize("cut", ["spherical", "platform"])
def test_configuration_closes_the_loops_in_pinocchio(robot, cut, rng):
    z, theta, phi = random_task(rng, 25)
    a = robot.inverse_kinematics(z, theta, phi).a
    q = robot.configuration(a, cut)
    model = robot.model(cut)
    assert q.shape == (25, model.nq)
    for qk in q:
        for closure in robot.closures(cut):
            assert frame_gap(model, qk, closure) < 1e-12
    assert np.all(robot.closure_residual(q, cut) < 1e-12)


def test_configuration_respects_joint_limits_in_the_model(robot, rng):
    z, theta, phi = random_task(rng, 10)
    a = robot.inverse_kinematics(z, theta, phi).a
    for cut in ("spherical", "platform"):
        model = robot.model(cut)
        for qk in robot.configuration(a, cut):
            assert np.all(qk >= model.lowerPositionLimit - 1e-12)
            assert np.all(qk <= model.upperPositionLimit + 1e-12)


def test_state_velocities_satisfy_the_velocity_and_acceleration_constraints(robot, rng):
    z, theta, phi = random_task(rng, 8)
    a = robot.inverse_kinematics(z, theta, phi).a
    da, dda = rng.normal(0, 0.2, (8, 3)), rng.normal(0, 3.0, (8, 3))
    for cut in ("spherical", "platform"):
        chain = robot.chain(cut)
        q, dq, ddq = robot.state(a, da, dda, cut)
        for k in range(8):
            P = noc.Phi(chain, q[k])
            assert np.abs(P @ dq[k]).max() < 1e-12
            assert np.abs(P @ ddq[k] + noc.drift(chain, q[k], dq[k])).max() < 1e-11
            assert dq[k][chain.idx_a] == pytest.approx(da[k], abs=1e-15)


def test_closures_and_actuated_joints_are_exposed():
    r = Psp3()
    assert r.actuated_joints == ("a1", "a2", "a3")
    sph, plat = r.closures("spherical"), r.closures("platform")
    assert [c.kind for c in sph] == ["point", "point"]
    assert [c.kind for c in plat] == ["frame", "frame"]
    assert r.model("spherical").nq == 9 and r.model("platform").nq == 15
    assert r.chain("spherical") is r.chain("spherical")


def test_custom_parameters_reach_the_model():
    p = Psp3Params(slider_mass=0.7, platform_mass=1.4)
    m = Psp3(p).model("spherical")
    total = sum(m.inertias[j].mass for j in range(1, m.njoints))
    assert total == pytest.approx(3 * 0.7 + 1.4, abs=1e-14)


def test_bad_input_raises_the_documented_errors():
    r = Psp3()
    with pytest.raises(InvalidParameter):
        r.configuration(np.full(3, 0.5), cut="floating-ish")
    with pytest.raises(InvalidParameter):
        Psp3(params={"slider_mass": 1.0})
    with pytest.raises(ShapeError):
        r.configuration(np.full(4, 0.5))
    with pytest.raises(ShapeError) as info:
        r.configuration(np.array([[0.5, 0.5, 0.5], [0.5, np.nan, 0.5]]))
    assert info.value.row == 1
    with pytest.raises(WorkspaceError):
        r.configuration(np.array([0.5, 1.5, -0.5]))
    with pytest.raises(WorkspaceError) as info:
        r.configuration(np.array([[0.5, 0.5, 0.5], [0.3, 0.7, 0.3]]))
    assert info.value.sample == 1


def test_home_outside_workspace_is_refused():
    with pytest.raises(InvalidParameter):
        Psp3(Psp3Params(home_a=(0.25, 0.78, 0.25)))


@pytest.mark.parametrize("cut", ["spherical", "platform", "floating"])
def test_the_chains_compiled_completion_equals_the_closed_form(robot, cut, rng):
    z, theta, phi = random_task(rng, 12)
    a = robot.inverse_kinematics(z, theta, phi).a
    chain = robot.chain(cut)
    for ak in a:
        assert np.abs(chain.complete(ak) - robot.configuration(ak, cut)).max() < 1e-14
    with pytest.raises(WorkspaceError) as info:
        chain.complete(np.array([0.3, 0.7, 0.3]))
    assert "limit" in str(info.value)  # the limit exceeded is named
