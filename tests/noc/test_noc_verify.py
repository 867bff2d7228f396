"""noc.check_constraint_dynamics can fail: a planted fault must make its residual large.

The check drives Pinocchio's constraintDynamics with the NOC forces and compares accelerations
and closure forces. A check that passes whatever it is given proves nothing, so each test here
plants one fault in the NOC side (a perturbed force, a missing term, wrong closure forces) and
requires the matching error to be large and ``ok`` to fail, next to the same check passing on
the true results.
"""

import dataclasses

import fourbar
import numpy as np
import pinocchio as pin
import pytest

import noc
import noc.state
import noc.verify
from psp3_pin.trajectories import aggressive

TOL = 1e-9


@pytest.fixture(scope="module")
def motion(robot):
    return aggressive(robot.params).sample(9)


@pytest.fixture(scope="module", params=["spherical", "platform", "floating"])
def chain(request, robot):
    return robot.chain(request.param)


def test_the_true_forces_pass(chain, motion):
    check = noc.check_constraint_dynamics(chain, motion.a, motion.da, motion.dda)
    assert check.ok(TOL), (check.acceleration_error.max(), check.force_error.max())
    assert check.acceleration_error.max() < 1e-11


def _planted(monkeypatch, change):
    """Make the check's NOC side return ``change(result)`` instead of the true result."""
    true = noc.verify.inverse_dynamics_result

    def faulty(*args, **kwargs):
        return change(true(*args, **kwargs))

    monkeypatch.setattr(noc.verify, "inverse_dynamics_result", faulty)


def test_a_perturbed_force_fails(chain, motion, monkeypatch):
    # one actuator force wrong by 1 mN (about 1e-4 relative) on every sample
    def perturb(res):
        tau = res.tau_a.copy()
        tau[:, 1] += 1e-3
        return dataclasses.replace(res, tau_a=tau)

    _planted(monkeypatch, perturb)
    check = noc.check_constraint_dynamics(chain, motion.a, motion.da, motion.dda)
    assert not check.ok(TOL)
    assert check.acceleration_error.min() > 1e-6


def test_a_missing_velocity_term_fails(chain, motion, monkeypatch):
    # a wrong term: the tree forces without the Coriolis and centrifugal part (rnea at dq = 0)
    def without_velocity(self, tau_f=None):
        tree = pin.rnea(self.chain.model, self._data, self.q, np.zeros(self.chain.nv), self.ddq)
        return tree if tau_f is None else tree + tau_f

    monkeypatch.setattr(noc.state.State, "tree_forces", without_velocity)
    check = noc.check_constraint_dynamics(chain, motion.a, motion.da, motion.dda)
    assert not check.ok(TOL)
    assert check.acceleration_error.max() > 1e-4


def test_a_missing_gravity_term_fails(chain, motion, monkeypatch):
    # the forces of a robot without gravity: constraintDynamics (with gravity) must disagree
    def without_gravity(self, tau_f=None):
        model = pin.Model(self.chain.model)
        model.gravity = pin.Motion.Zero()
        tree = pin.rnea(model, model.createData(), self.q, self.dq, self.ddq)
        return tree if tau_f is None else tree + tau_f

    monkeypatch.setattr(noc.state.State, "tree_forces", without_gravity)
    check = noc.check_constraint_dynamics(chain, motion.a, motion.da, motion.dda)
    assert not check.ok(TOL)
    assert check.acceleration_error.min() > 1e-3


def test_wrong_closure_forces_fail(chain, motion, monkeypatch):
    # right actuator forces, closure forces 1 % off: only the force error may see it
    _planted(monkeypatch, lambda res: dataclasses.replace(
        res, closure_forces=1.01 * res.closure_forces))
    check = noc.check_constraint_dynamics(chain, motion.a, motion.da, motion.dda)
    assert check.acceleration_error.max() < 1e-11
    assert check.force_error.min() > 1e-3
    assert not check.ok(TOL)


def test_a_fault_on_one_sample_is_found(chain, motion, monkeypatch):
    def one_sample(res):
        tau = res.tau_a.copy()
        tau[4, 0] *= 1 + 1e-6
        return dataclasses.replace(res, tau_a=tau)

    _planted(monkeypatch, one_sample)
    check = noc.check_constraint_dynamics(chain, motion.a, motion.da, motion.dda)
    assert not check.ok(TOL)
    assert int(np.argmax(check.acceleration_error)) == 4
    others = np.delete(check.acceleration_error, 4)
    assert others.max() < 1e-11


def test_nan_never_passes():
    ok = noc.ConstraintDynamicsCheck(np.zeros((1, 3)), np.full((1, 3), np.nan), np.zeros((1, 2)),
                                     np.zeros((1, 2)), np.zeros((1, 1)), ())
    assert not ok.ok(1.0)
    bad_force = noc.ConstraintDynamicsCheck(np.zeros((1, 3)), np.zeros((1, 3)),
                                            np.zeros((1, 2)), np.full((1, 2), np.nan),
                                            np.zeros((1, 1)), ())
    assert not bad_force.ok(1.0)


def test_the_four_bar_check_fails_on_a_perturbed_force(monkeypatch):
    m = fourbar.model()
    chain = noc.ClosedChain(m, noc.find_closures(m), ["crank"])
    qa, dqa, ddqa = np.array([0.3]), np.array([2.0]), np.array([-3.0])
    up = fourbar.guess(0.3, True)
    assert noc.check_constraint_dynamics(chain, qa, dqa, ddqa, q_guess=up).ok(1e-12)
    _planted(monkeypatch, lambda res: dataclasses.replace(res, tau_a=res.tau_a + 1e-6))
    check = noc.check_constraint_dynamics(chain, qa, dqa, ddqa, q_guess=up)
    assert not check.ok(TOL)
    assert check.acceleration_error.min() > 1e-8
