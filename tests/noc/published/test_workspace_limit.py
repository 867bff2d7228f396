"""A motion that leaves the workspace through a fold, with an idle spin on the way: the cause of
wl16_like's failure (issue 24's integration), reproduced on a small mechanism written here.

wl16_like's smooth motion of amplitude 0.02 stops at sample 12: from sample 11 the loops close
up to 41 % of the step, where the smallest singular value of Phi_u (nu - ni of them; the idle
spins' zeros aside) falls to zero, its square linearly in the step (a fold: two branches of
closed configurations meet and end), while Phi keeps its full rank and the lost direction moves
the foot with every motor locked: a parallel singularity, a limit of the actuated coordinates,
not of noc's solver. The completion must say so, in one line.

The mechanism: a spatial four-bar. The crank (motor, about y at the origin, 0.1 m) carries a
coupler rod (0.5 m) on a ball of three revolutes (``b_y`` first, the plane's axis, so that
the ball stays far from gimbal lock), whose end is closed by a point to the rocker's tip
(about y at (0.3, 0, 0), 0.2 m). The rod spins about its line: one idle coordinate. The loop
closes only while the crank tip is at least coupler - rocker = 0.3 m from the rocker's pivot
(|crank angle| >= acos(1/6) = 80.4 deg): a ramp of the crank past that angle leaves the
workspace. Pinocchio's forward kinematics alone says which sample is beyond; before it, the
motion computes and Pinocchio's constrained dynamics agrees (``_reference.py``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from _reference import check_inverse_dynamics

import noc

CRANK, COUPLER, ROCKER, PIVOT = 0.1, 0.5, 0.2, 0.3
#: the crank angle [rad] of the reference pose (its tip 0.385 m from the pivot)
T0 = 2.5


def _body(mass: float, com, diag, seed: int) -> pin.Inertia:
    """A rigid body with a full, non-axisymmetric inertia tensor about its centre of mass."""
    Q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return pin.Inertia(mass, np.asarray(com, dtype=float), Q @ np.diag(diag) @ Q.T)


def _joint(model: pin.Model, parent: int, name: str, joint, placement: pin.SE3,
           inertia: pin.Inertia) -> int:
    j = model.addJoint(parent, joint, placement, name)
    model.appendBodyToJoint(j, inertia, pin.SE3.Identity())
    model.addFrame(pin.Frame(name + "_link", j, pin.SE3.Identity(), pin.FrameType.BODY))
    return j


def _xz(t: float) -> np.ndarray:
    """The x axis of a frame turned by t [rad] about y, in (x, z)."""
    return np.array([np.cos(t), -np.sin(t)])


def spatial_fourbar() -> tuple[pin.Model, list[tuple[str, str, str]], np.ndarray]:
    """The mechanism: (model, closures as (frame1, frame2, '3d'), closed q_reference (nq,))."""
    a = CRANK * _xz(T0)
    b = np.array([PIVOT, 0.0])
    d = float(np.linalg.norm(b - a))
    # the rocker's tip R: |R - a| = COUPLER, |R - b| = ROCKER, on the side z > 0
    along = (d**2 + COUPLER**2 - ROCKER**2) / (2 * d)
    e = (b - a) / d
    normal = np.array([-e[1], e[0]])
    r = a + along * e + np.sqrt(COUPLER**2 - along**2) * normal
    if r[1] < 0:
        r = a + along * e - np.sqrt(COUPLER**2 - along**2) * normal
    rocker_angle = float(np.arctan2(-(r[1] - b[1]), r[0] - b[0]))
    u = np.array([r[0] - a[0], 0.0, r[1] - a[1]]) / COUPLER  # the rod's line, world
    x, y = u, np.array([0.0, 1.0, 0.0])
    R_rod_world = np.column_stack([x, y, np.cross(x, y)])

    m = pin.Model()
    m.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    light = pin.Inertia(1e-3, np.zeros(3), 1e-6 * np.eye(3))
    crank = _joint(m, 0, "motor", pin.JointModelRY(), pin.SE3.Identity(),
                   _body(0.3, [CRANK / 2, 0, 0], [1e-4, 4e-4, 4e-4], 1))
    by = _joint(m, crank, "b_y", pin.JointModelRY(),
                pin.SE3(np.eye(3), np.array([CRANK, 0.0, 0.0])), light)
    bx = _joint(m, by, "b_x", pin.JointModelRX(), pin.SE3.Identity(), light)
    R_rod = pin.utils.rotate("y", T0).T @ R_rod_world  # in b_x's frame at b = 0
    rod = _joint(m, bx, "b_z", pin.JointModelRZ(), pin.SE3(R_rod, np.zeros(3)),
                 _body(0.5, [0.45 * COUPLER, 0.01, -0.01], [2e-3, 1.1e-2, 1.2e-2], 2))
    rocker = _joint(m, 0, "rocker_pivot", pin.JointModelRY(),
                    pin.SE3(np.eye(3), np.array([PIVOT, 0.0, 0.0])),
                    _body(0.4, [ROCKER / 2, 0, 0], [1e-4, 2e-3, 2e-3], 3))
    m.addFrame(pin.Frame("rod_end", rod, pin.SE3(np.eye(3), np.array([COUPLER, 0.0, 0.0])),
                         pin.FrameType.OP_FRAME))
    m.addFrame(pin.Frame("rocker_tip", rocker, pin.SE3(np.eye(3), np.array([ROCKER, 0, 0.0])),
                         pin.FrameType.OP_FRAME))
    q = pin.neutral(m)
    q[m.joints[crank].idx_q] = T0
    q[m.joints[rocker].idx_q] = rocker_angle
    return m, [("rod_end", "rocker_tip", "3d")], q


def chain_of(model: pin.Model, closures, q: np.ndarray) -> noc.ClosedChain:
    return noc.ClosedChain(model, [noc.Closure(f1, f2) for f1, f2, _ in closures], ["motor"],
                           q_reference=q)


def tip_to_pivot(model: pin.Model, qa: float) -> float:
    """The crank tip's distance to the rocker's pivot at crank angle qa [m], by Pinocchio."""
    data = model.createData()
    q = pin.neutral(model)
    q[model.joints[model.getJointId("motor")].idx_q] = qa
    pin.forwardKinematics(model, data, q)
    tip = data.oMi[model.getJointId("b_y")].translation
    return float(np.linalg.norm(tip - data.oMi[model.getJointId("rocker_pivot")].translation))


def ramp(n: int, end: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The crank from T0 to ``end`` [rad] at constant speed over 1 s, n samples."""
    qa = np.linspace(T0, end, n)[:, None]
    return qa, np.full((n, 1), end - T0), np.zeros((n, 1))


def test_the_mechanism_closes_with_one_idle_spin():
    model, closures, q = spatial_fourbar()
    chain = chain_of(model, closures, q)
    assert len(chain._idle.idle) == 1 and "b_z_link" in chain._idle.idle[0].name
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    gap = data.oMf[model.getFrameId("rod_end")].translation - \
        data.oMf[model.getFrameId("rocker_tip")].translation
    assert np.linalg.norm(gap) < 1e-14


def test_inside_the_workspace_the_motion_computes_and_is_pinocchios():
    model, closures, q = spatial_fourbar()
    chain = chain_of(model, closures, q)
    qa, dqa, ddqa = ramp(12, 1.6)  # the fold is at 1.403 rad
    assert tip_to_pivot(model, 1.6) > COUPLER - ROCKER
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    check = check_inverse_dynamics(model, closures, ["motor"], res.q, res.dq, res.ddq,
                                   res.tau_a, ddqa)
    assert check.failures() == []


def test_a_motion_past_the_fold_is_refused_as_a_limit_of_the_mechanism():
    """The ramp crosses the fold between two samples: the first sample beyond (by Pinocchio's
    geometry alone) is named, and the message says that the loops close part of the way, to
    a singularity, and that this is the mechanism's limit (its condition number of Phi_u
    counted without the idle spin's zero singular value), in one line."""
    model, closures, q = spatial_fourbar()
    chain = chain_of(model, closures, q)
    qa, dqa, ddqa = ramp(16, 1.0)
    reach = np.array([tip_to_pivot(model, float(a)) for a in qa[:, 0]])
    beyond = int(np.argmax(reach < COUPLER - ROCKER))
    assert beyond > 0 and np.all(reach[:beyond] > COUPLER - ROCKER)
    with pytest.raises(noc.NotConverged) as info:
        noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    err, message = info.value, str(info.value)
    assert err.sample == beyond and message.startswith(f"sample {beyond}: ")
    assert "\n" not in message
    assert "leaves the workspace" in message and "of the way" in message
    assert "singularity" in message and "limit of the mechanism" in message
    assert err.reason is not None and err.reason in message
    # the completion of that sample alone, from the reference pose, says the same
    with pytest.raises(noc.NotConverged) as info:
        chain.complete(qa[beyond])
    assert "from the start" in str(info.value) and "limit of the mechanism" in str(info.value)
