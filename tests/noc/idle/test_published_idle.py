"""The published parallel robots with idle spins load with no options and compute (issue 24).

Gepetto's example-parallel-robots are not part of this repository: the test reads the folder
of robots from the environment variable ``NOC_EXAMPLE_PARALLEL_ROBOTS`` (each robot a folder
with ``robot.urdf`` and ``robot.yaml``) and is skipped without it. The idle counts are the
issue's. The hybrid inverse dynamics over a short motion is checked against the equations of
motion themselves (M ddq + h - S^T tau_a in the range of Phi^T, Phi ddq + gamma = 0, by numpy),
not against a solver with a regularisation (the spins of these robots have inertias down to
1e-11 kg m^2, where a proximal solver's mu dominates), and the forward dynamics inverts it.
"""

import os
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import noc

ROOT = os.environ.get("NOC_EXAMPLE_PARALLEL_ROBOTS")
pytestmark = pytest.mark.skipif(
    not ROOT, reason="set NOC_EXAMPLE_PARALLEL_ROBOTS to the folder of example-parallel-robots")

IDLE = {"5bar_linkage": 1, "robot_delta": 3, "cassie_like": 2, "digit_like": 3,
        "disney_like": 3, "wl16_like": 6, "5bar_linkage_iso3d": 0, "5bar_linkage_iso6d": 0}


#: robot -> the motors' amplitude [rad] where 0.02 leaves the workspace (wl16_like's reference
#: pose lies where two folds of its motors' workspace meet)
AMPLITUDE = {"wl16_like": 0.0005}


def _inward(chain: noc.ClosedChain, qa0: np.ndarray, i: int) -> float:
    """+1 or -1: the side toward which motor i moves from qa0 by 0.02 with a closed pose."""
    step = np.zeros(chain.na)
    step[i] = 0.02
    try:
        chain.complete(qa0 + step)
    except noc.NocError:
        return -1.0
    return 1.0


@pytest.mark.parametrize("robot", sorted(IDLE))
def test_the_robot_loads_and_its_hybrid_dynamics_hold(robot):
    folder = Path(ROOT) / robot
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a nearly idle spin is announced by a warning
        chain = noc.chain_from_urdf(folder / "robot.urdf", closures=folder / "robot.yaml")
    assert len(chain.idle) == IDLE[robot] and chain.internal_forces == 0
    assert chain.dof == chain.na + IDLE[robot]
    t = np.linspace(0.0, 1.0, 5)[:, None]
    k = np.arange(1, chain.na + 1)
    # each motor moves toward the side where the chain completes on its own: a reference pose
    # closest to a file pose that does not close lies at the end of the motors' workspace
    qa0 = chain.qa_of(chain.reference_start.q)
    a = AMPLITUDE.get(robot, 0.02) * np.array([_inward(chain, qa0, i) for i in range(chain.na)])
    qa = qa0 + a * (1.0 - np.cos(t * k))
    dqa, ddqa = a * k * np.sin(t * k), a * k**2 * np.cos(t * k)
    res = noc.inverse_dynamics_result(chain, qa, dqa, ddqa)
    model, data = chain.model, chain.model.createData()
    for i in range(len(t)):
        M = pin.crba(model, data, res.q[i])
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.rnea(model, data, res.q[i], res.dq[i], np.zeros(chain.nv))
        Phi = noc.Phi(chain, res.q[i])
        tau = np.zeros(chain.nv)
        tau[chain.idx_a] = res.tau_a[i]
        e = M @ res.ddq[i] + h - tau
        lam = np.linalg.lstsq(Phi.T, e, rcond=None)[0]
        assert np.abs(e - Phi.T @ lam).max() < 1e-9 * max(1.0, np.abs(e).max())
        gamma = noc.drift(chain, res.q[i], res.dq[i])
        assert np.abs(Phi @ res.ddq[i] + gamma).max() < 1e-9 * max(1.0, np.abs(res.ddq[i]).max())
    assert np.abs(noc.forward_dynamics(chain, qa, dqa, res.tau_a) - ddqa).max() < 1e-9
