"""The public boundary of noc: a wrong chain object, and errors that name their sample."""

import fourbar
import numpy as np
import pinocchio as pin
import pytest

import noc
from psp3_pin import Psp3, WorkspaceError

Q3 = np.zeros(3)

# every public function of noc that takes a chain, with otherwise plausible arguments
CALLS = {
    "inverse_dynamics": lambda c: noc.inverse_dynamics(c, Q3, Q3, Q3),
    "inverse_dynamics_result": lambda c: noc.inverse_dynamics_result(c, Q3, Q3, Q3),
    "forward_dynamics": lambda c: noc.forward_dynamics(c, Q3, Q3, Q3),
    "joint_space_model": lambda c: noc.joint_space_model(c, Q3, Q3),
    "check_constraint_dynamics": lambda c: noc.check_constraint_dynamics(c, Q3, Q3, Q3),
    "simulate": lambda c: noc.simulate(c, Q3, Q3, (0.0, 1.0), lambda t, qa, dqa: Q3),
    "energy": lambda c: noc.energy(c, np.zeros(9), np.zeros(9)),
    "regularized_chain": lambda c: noc.regularized_chain(c),
    "rigid_constraints": lambda c: noc.rigid_constraints(c),
    "complement": lambda c: noc.complement(c, np.zeros(9)),
    "Phi": lambda c: noc.Phi(c, np.zeros(9)),
    "Phi_a": lambda c: noc.Phi_a(c, np.zeros(9)),
    "Phi_u": lambda c: noc.Phi_u(c, np.zeros(9)),
    "Phi_dot": lambda c: noc.Phi_dot(c, np.zeros(9), np.zeros(9)),
    "L": lambda c: noc.L(c, np.zeros(9)),
    "L_dot": lambda c: noc.L_dot(c, np.zeros(9), np.zeros(9)),
    "L_dot_dqa": lambda c: noc.L_dot_dqa(c, np.zeros(9), np.zeros(9)),
    "drift": lambda c: noc.drift(c, np.zeros(9), np.zeros(9)),
    "K": lambda c: noc.K(c, np.zeros(9)),
    "K_dot": lambda c: noc.K_dot(c, np.zeros(9), np.zeros(9)),
    "T": lambda c: noc.T(c, np.zeros(9)),
    "M": lambda c: noc.M(c, np.zeros(9)),
    "Omega": lambda c: noc.Omega(c, np.zeros(9), np.zeros(9)),
    "w_g": lambda c: noc.w_g(c),
    "twists": lambda c: noc.twists(c, np.zeros(9), np.zeros(9)),
    "twist_rates": lambda c: noc.twist_rates(c, np.zeros(9), np.zeros(9), np.zeros(9)),
    "State": lambda c: noc.State(c, np.zeros(9)),
    "State.from_actuated": lambda c: noc.State.from_actuated(c, Q3),
    "check_chain": lambda c: noc.check_chain(c),
}


@pytest.mark.parametrize("name", sorted(CALLS))
def test_a_robot_instead_of_its_chain_is_refused_clearly(name, robot):
    with pytest.raises(noc.InvalidChain) as info:
        CALLS[name](robot)
    message = str(info.value)
    assert "chain must be a noc.ClosedChain" in message
    assert "got Psp3" in message
    assert "Psp3().chain('spherical')" in message


@pytest.mark.parametrize("name", ["inverse_dynamics", "L", "simulate", "w_g"])
def test_other_objects_are_refused_with_what_to_pass(name):
    for wrong in (None, "fourbar.urdf", fourbar.model()):
        with pytest.raises(noc.InvalidChain) as info:
            CALLS[name](wrong)
        assert f"got {type(wrong).__name__}" in str(info.value)
        assert "noc.ClosedChain(model, closures, actuated)" in str(info.value)


def test_the_documented_example_message(robot):
    with pytest.raises(noc.InvalidChain, match=r"^chain must be a noc\.ClosedChain \(e\.g\. "
                       r"Psp3\(\)\.chain\('spherical'\)\); got Psp3$"):
        noc.inverse_dynamics(robot, Q3, Q3, Q3)


# ------------------------------------------------------------------ a bad sample is named


def test_a_workspace_error_in_a_batch_names_sample_3():
    robot = Psp3()
    a = np.full((5, 3), 0.5)
    a[3, 1] = 0.95  # outside the actuator limits: the closed-form completion refuses it
    for fn in (lambda: noc.inverse_dynamics(robot.chain(), a, 0 * a, 0 * a),
               lambda: noc.inverse_dynamics_result(robot.chain(), a, 0 * a, 0 * a),
               lambda: noc.forward_dynamics(robot.chain(), a, 0 * a, 0 * a),
               lambda: noc.joint_space_model(robot.chain(), a, 0 * a)):
        with pytest.raises(WorkspaceError) as info:
            fn()
        assert info.value.sample == 3
        assert str(info.value).startswith("sample 3: ")


def test_a_single_sample_has_no_sample_index():
    robot = Psp3()
    with pytest.raises(WorkspaceError) as info:
        noc.inverse_dynamics(robot.chain(), [0.5, 0.95, 0.5], Q3, Q3)
    assert info.value.sample is None


def test_newton_failure_in_a_batch_names_its_sample():
    # a four-bar with its ground pivot at 1.9 m: the loop closes for some crank angles only
    urdf = fourbar.URDF.replace(f'<origin xyz="{fourbar.GROUND} 0 0"/>', '<origin xyz="1.9 0 0"/>')
    far = pin.buildModelFromXML(urdf)
    chain = noc.ClosedChain(far, noc.find_closures(far), ["crank"], max_iter=8)
    # |AD| = 1.9 - 0.4 cos(qa): closes for qa = 0 (1.5 < 2), not for qa = pi (2.3 > 2)
    qa = np.array([[0.0], [0.1], [0.2], [np.pi], [0.3]])
    guess = fourbar.guess(0.0)
    with pytest.raises(noc.NotConverged) as info:
        noc.inverse_dynamics(chain, qa, 0 * qa, 0 * qa, q_guess=guess)
    assert info.value.sample == 3
    assert "sample 3" in str(info.value)


def test_an_overflow_in_a_batch_names_its_sample():
    m = fourbar.model()
    chain = noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    qa = np.full((5, 1), 0.3)
    dqa = np.ones((5, 1))
    dqa[3] = 1e300
    with pytest.raises(noc.ShapeError) as info:
        noc.inverse_dynamics(chain, qa, dqa, 0 * qa, q_guess=fourbar.guess(0.3))
    assert info.value.row == 3 and info.value.sample == 3
