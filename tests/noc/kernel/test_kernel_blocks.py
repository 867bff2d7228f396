"""Phi_u by blocks (cpp/blocks.cpp): loops that share no passive joint are factored apart.

The comb of ``benchmarks/kernel_scaling.py`` (k planar four-bars on one ground, each closed by
a 3-D point: redundant rows, k blocks) and two pairs of joints held by couplings (square
blocks). On both paths to 1e-10 (the Python path factors Phi_u whole), and the forces judged
by Pinocchio's constraintDynamics.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from both_paths import (
    both,
    close,
    inverse_both,
    needs_kernel,
    spied_forward,
    spied_joint_space,
)

import noc
from noc.compiled import chains, loader

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT / "tests"))
from kernel_scaling import comb  # noqa: E402

pytestmark = needs_kernel


def kernel(chain):
    return chains.kernel_of(loader.loaded_kernel(), chain)


def couples() -> noc.ClosedChain:
    """Two arms from the ground, each a driven hinge and a hinge after it held at 0.6 times
    the driven one's angle plus 0.1 (a joint coupling): Phi_u is 2 x 2 and diagonal."""
    model = pin.Model()
    inertia = pin.Inertia(1.2, np.array([0.2, 0.0, 0.0]), np.diag([0.01, 0.02, 0.03]))
    for i, axis in ((1, pin.JointModelRZ()), (2, pin.JointModelRY())):
        drive = model.addJoint(0, axis, pin.SE3(np.eye(3), np.array([0.0, 0.5 * i, 0.0])),
                               f"drive{i}")
        model.appendBodyToJoint(drive, inertia, pin.SE3.Identity())
        follow = model.addJoint(drive, pin.JointModelRX(),
                                pin.SE3(np.eye(3), np.array([0.4, 0.0, 0.0])), f"follow{i}")
        model.appendBodyToJoint(follow, inertia, pin.SE3.Identity())
    couplings = [noc.JointCoupling(f"follow{i}", f"drive{i}", (0.1, 0.6)) for i in (1, 2)]
    return noc.ClosedChain(model, couplings, ["drive1", "drive2"])


def comb_sample(k: int, n: int | None = None):
    if n is None:
        return np.full(k, 0.31), np.linspace(1.0, 2.0, k), np.linspace(-3.0, 3.0, k)
    t = np.linspace(0.0, 1.0, n)[:, None]
    w = np.arange(1, k + 1)
    return 0.31 + 0.05 * np.sin(t * w), 0.05 * w * np.cos(t * w), -0.05 * w**2 * np.sin(t * w)


def test_independent_loops_are_factored_apart():
    assert kernel(comb(1)).blocks == 1
    assert kernel(comb(4)).blocks == 4
    assert kernel(couples()).blocks == 2
    from both_paths import built

    assert kernel(built("fivebar-urdf")).blocks == 1  # one loop
    assert kernel(built("psp3-spherical")).blocks == 1  # the legs meet at the platform
    assert kernel(built("3rps-mjcf")).blocks == 1


@pytest.mark.parametrize("n", [None, 25], ids=["one sample", "motion"])
def test_a_comb_is_the_python_result(monkeypatch, n):
    chain = comb(4)
    sample = comb_sample(4, n)
    py, cc = inverse_both(monkeypatch, chain, *sample, q_guess=chain.q_reference)
    assert close(py, cc), np.abs(py - cc).max()


@pytest.mark.parametrize("function,spy", [(noc.forward_dynamics, spied_forward),
                                          (noc.joint_space_model, spied_joint_space)])
def test_a_combs_forward_dynamics_and_joint_space_model_are_the_python_ones(
        monkeypatch, function, spy):
    chain = comb(3)
    qa, dqa, tau = comb_sample(3, 12)
    args = (qa, dqa) if function is noc.joint_space_model else (qa, dqa, tau)
    py, cc = both(monkeypatch, function, spy, chain, *args, q_guess=chain.q_reference)
    if function is noc.joint_space_model:
        for name in ("I", "C", "tau_g", "q", "dq"):
            assert close(getattr(py, name), getattr(cc, name)), name
    else:
        assert close(py, cc), np.abs(py - cc).max()


@pytest.mark.parametrize("chain_of", [lambda: comb(3), couples], ids=["comb", "couplings"])
def test_blockwise_forces_drive_constraint_dynamics(monkeypatch, chain_of):
    chain = chain_of()
    qa, dqa, ddqa = comb_sample(chain.na, 8)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    tau = noc.inverse_dynamics(chain, qa, dqa, ddqa)
    monkeypatch.setenv("NOC_KERNEL", "python")
    assert noc.check_constraint_dynamics(chain, qa, dqa, ddqa, tau_a=tau).ok(1e-9)
    assert not noc.check_constraint_dynamics(chain, qa, dqa, ddqa,
                                             tau_a=tau * (1 + 1e-7)).ok(1e-9)


def test_square_blocks_are_the_python_result(monkeypatch):
    chain = couples()
    sample = comb_sample(2, 10)
    py, cc = inverse_both(monkeypatch, chain, *sample)
    assert close(py, cc), np.abs(py - cc).max()
