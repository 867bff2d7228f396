"""Our own mechanisms (tests/noc/fixtures/mechanisms/), each loaded as a user loads it and its
inverse dynamics judged by Pinocchio's constrained dynamics on the tree and closures that
Pinocchio and PyYAML read from the same files (``_reference.py``, ``_files.py``).

- ``delta``: a Delta robot, parallelogram forearms of six ball-ended rods: 6 idle spins;
- ``knee``: a knee linkage, a rod with two ball ends closed by a weld: 1 idle spin;
- ``fivebar3``: a planar five-bar with three motors: redundant actuation, least-norm forces;
- ``fourbar_open``: its file pose does not close with the motor at zero: the reference pose
  is the closest closed pose with every joint free;
- ``fourbar_unreachable``: no pose closes it: the error names the closure and its residual.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from _files import independent, load, smooth_motion
from _reference import (
    check_inverse_dynamics,
    closure_residuals,
    constraint_jacobian,
    constraints,
)

import noc

MECHANISMS = Path(__file__).parents[1] / "fixtures" / "mechanisms"
sys.path.insert(0, str(MECHANISMS))
import make_mechanisms  # noqa: E402

#: mechanism -> (motors, velocity coordinates, closure rows, rank of Phi, idle spins)
COUNTS = {"delta": (3, 24, 15, 15, 6), "knee": (2, 9, 6, 6, 1), "fivebar3": (3, 4, 3, 2, 0)}


def test_the_committed_files_are_what_the_generator_writes():
    for rel, text in make_mechanisms.files().items():
        assert (MECHANISMS / rel).read_text() == text, f"regenerate {rel}"


@pytest.mark.parametrize("name", sorted(COUNTS))
def test_the_fixture_closes_at_its_zero_pose_with_the_stated_mobility(name):
    """The fixture itself, by Pinocchio alone: closed at the zero pose, Phi of the stated rank,
    and the stated number of free motions with the motors locked (all rod spins)."""
    model, closures, motors = independent(MECHANISMS / name)
    na, nv, rows, rank, idle = COUNTS[name]
    assert (len(motors), model.nv) == (na, nv)
    specs, cms, cds = constraints(model, closures)
    data = model.createData()
    q = pin.neutral(model)
    J = constraint_jacobian(model, data, q, cms, cds)
    assert J.shape == (rows, nv) and np.linalg.matrix_rank(J, 1e-9) == rank
    passive = [i for i in range(nv)
               if i not in [model.joints[model.getJointId(m)].idx_v for m in motors]]
    assert nv - len(motors) - np.linalg.matrix_rank(J[:, passive], 1e-9) == idle
    assert closure_residuals(model, data, specs, q, np.zeros(nv))[0] < 1e-14


def judged(name: str, amplitude: float = 0.05):
    """Load ``name`` with no options, run a smooth motion of its motors near the reference
    pose through noc.inverse_dynamics_result, and judge it by the reference."""
    chain = load(MECHANISMS / name)
    qa, dqa, ddqa = smooth_motion(chain.qa_of(chain.q_reference), amplitude=amplitude)
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    model, closures, motors = independent(MECHANISMS / name)
    assert list(chain.actuated) == motors
    return res, check_inverse_dynamics(model, closures, motors, res.q, res.dq, res.ddq,
                                       res.tau_a, ddqa)


#: the motors' amplitude [rad]: fourbar_open's closest closed pose is 4 deg from the fold of
#: its coupler and rocker (where no motion of the motor is possible), the others have room
AMPLITUDE = {"fourbar_open": 0.02}


@pytest.mark.parametrize("name", ["delta", "knee", "fivebar3", "fourbar_open"])
def test_inverse_dynamics_matches_constraint_dynamics(name):
    _, check = judged(name, AMPLITUDE.get(name, 0.05))
    assert check.failures() == [], name


def internal_forces(model: pin.Model, closures, motors, q: np.ndarray) -> np.ndarray:
    """The actuator-force directions that produce no motion at q, (na, k): t with S^T t in the
    range of Pinocchio's closure Jacobian transposed (an SVD of [S^T, -J^T])."""
    _, cms, cds = constraints(model, closures)
    J = constraint_jacobian(model, model.createData(), q, cms, cds)
    S = np.zeros((len(motors), model.nv))
    for r, m in enumerate(motors):
        S[r, model.joints[model.getJointId(m)].idx_v] = 1.0
    A = np.hstack([S.T, -J.T])
    _, s, vt = np.linalg.svd(A)
    null = vt[np.sum(s > 1e-10 * s[0]):].T
    basis, sv, _ = np.linalg.svd(null[: len(motors)], full_matrices=False)
    return basis[:, sv > 1e-10]


def test_redundant_actuation_gives_the_least_norm_forces():
    """fivebar3 (2 degrees of freedom, 3 motors): the forces produce the motion (the reference)
    and have no component along the internal-force directions (the least 2-norm ones)."""
    res, check = judged("fivebar3")
    assert check.ok()
    model, closures, motors = independent(MECHANISMS / "fivebar3")
    for k in range(len(res.q)):
        N = internal_forces(model, closures, motors, res.q[k])
        assert N.shape == (3, 1)
        assert abs(N[:, 0] @ res.tau_a[k]) < 1e-9 * np.linalg.norm(res.tau_a[k])


def test_a_file_pose_that_does_not_close_gives_the_closest_closed_pose():
    """fourbar_open: with the motor at zero no pose closes; the reference pose is closed, moves
    the motor too, and is the closest closed pose to the file's (the move is normal to the
    closure manifold: orthogonal to the null space of Pinocchio's closure Jacobian)."""
    chain = load(MECHANISMS / "fourbar_open")
    model, closures, motors = independent(MECHANISMS / "fourbar_open")
    specs, cms, cds = constraints(model, closures)
    data = model.createData()
    q = chain.q_reference
    assert closure_residuals(model, data, specs, q, np.zeros(model.nv))[0] < 1e-10
    assert abs(q[model.joints[model.getJointId("motor")].idx_q]) > np.radians(80)
    move = pin.difference(model, pin.neutral(model), q)
    J = constraint_jacobian(model, data, q, cms, cds)
    _, s, vt = np.linalg.svd(J)
    tangent = vt[np.sum(s > 1e-10 * s[0]):]
    assert np.linalg.norm(tangent @ move) < 1e-6 * np.linalg.norm(move)


def test_a_chain_that_cannot_close_is_refused_naming_the_closure():
    with pytest.raises(noc.NocError) as info:
        load(MECHANISMS / "fourbar_unreachable")
    message = str(info.value)
    assert "\n" not in message
    assert "coupler_end" in message and "rocker_end" in message
    # its residual: the gap, 0.2 m - (0.08 + 0.05) m
    numbers = [float(x) for x in re.findall(r"\d+\.\d+(?:e-?\d+)?", message)]
    assert any(abs(x - 0.07) < 1e-3 for x in numbers), message
