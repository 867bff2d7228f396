"""``method="noc"`` (the literal eq. 30) on the compiled kernel against the Python path.

Both paths on the 3-PSP cuts, the five-bars (URDF + YAML and MJCF), the MJCF 3-RPS, 3-PSP and
Delta: one sample and a motion, from qa and from a guess, to 1e-10 relative, with a spy that the
compiled path did not hand back. Independent routes: the compiled eq. 30 equals the compiled
and the Python ``method="fast"`` (L^T rnea) to 1e-10, and its forces drive Pinocchio's
``constraintDynamics`` to the prescribed accelerations (1e-9). A kernel 1e-9 off is caught
by NOC_KERNEL=compare.
"""

import pytest
from both_paths import (
    WITHOUT_URDF_TWINS,
    agrees,
    both_of,
    built,
    chain_fixture,
    close,
    moving,
    needs_kernel,
    planted_off_is_caught,
    spied_noc,
)

import noc
from noc.compiled import chains, loader

pytestmark = needs_kernel

chain = chain_fixture(WITHOUT_URDF_TWINS)

#: tau by eq. 30 on the Python path and on the compiled path (which must not hand back)
both = both_of(noc.inverse_dynamics, spied_noc, method="noc")


@pytest.mark.parametrize("guessed", [False, True])
def test_one_sample_is_the_python_result(monkeypatch, chain, guessed):
    agrees(both, monkeypatch, chain, [x[3] for x in moving(chain, 5)], guessed)


@pytest.mark.parametrize("guessed", [False, True])
def test_a_motion_is_the_python_result(monkeypatch, chain, guessed):
    agrees(both, monkeypatch, chain, moving(chain, 40), guessed)


def test_eq_30_is_the_fast_method_and_drives_constraint_dynamics(monkeypatch, chain):
    """Independent routes: L^T rnea on both paths, and pin.constraintDynamics."""
    qa, dqa, ddqa = moving(chain, 8, amp=0.05)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    tau = noc.inverse_dynamics(chain, qa, dqa, ddqa, method="noc")
    assert close(tau, noc.inverse_dynamics(chain, qa, dqa, ddqa))
    monkeypatch.setenv("NOC_KERNEL", "python")
    assert close(tau, noc.inverse_dynamics(chain, qa, dqa, ddqa))
    check = noc.check_constraint_dynamics(chain, qa, dqa, ddqa, tau_a=tau)
    assert check.ok(1e-9), check


def test_the_kernel_is_left_on_the_fast_method(monkeypatch):
    """After a call by eq. 30 (and one handed back), the kernel computes rnea again."""
    chain = built("fivebar-urdf")
    module = loader._load()[0]
    qa, dqa, ddqa = moving(chain, 3)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    noc.inverse_dynamics(chain, qa, dqa, ddqa, method="noc")
    kernel = chains.kernel_of(module, chain)
    assert kernel.literal is False

    def refuse(*a):
        raise module.KernelFallback("planted")

    monkeypatch.setattr("noc.compiled.noc_method.inverse_fast", refuse)
    with pytest.raises(module.KernelFallback):
        noc.inverse_dynamics(chain, qa, dqa, ddqa, method="noc")
    assert kernel.literal is False


def test_compare_mode_catches_a_planted_wrong_kernel(monkeypatch):
    """NOC_KERNEL=compare raises on eq. 30 1e-9 off (one chain per completion route)."""
    for name in ("psp3-spherical", "fivebar-urdf"):
        chain = built(name)
        qa, dqa, ddqa = moving(chain, 3)
        planted_off_is_caught(
            monkeypatch, chain, chains.kernel_of, "inverse",
            lambda c=chain, m=(qa, dqa, ddqa): noc.inverse_dynamics(c, *m, method="noc"),
            match="tau_a differs", afresh=False)
        monkeypatch.undo()
