"""The identification regressor on the compiled kernel against the Python path.

Both paths on the 3-PSP cuts, the five-bars and the MJCF robots, a batch and one sample, from
qa and from a guess, with and without the friction columns, to 1e-10 relative, with a spy that
the compiled path did not hand back. The independent route: Y_a theta (the chain's own
parameters, noc.parameters) equals noc.inverse_dynamics with and without friction. A kernel
1e-9 off is caught by NOC_KERNEL=compare.
"""

import numpy as np
import pytest
from both_paths import (
    REGRESSOR,
    WITHOUT_URDF_TWINS,
    both_of,
    built,
    chain_fixture,
    close,
    moving,
    needs_kernel,
    planted_off_is_caught,
)

import noc
from noc.compiled import chains

pytestmark = needs_kernel

chain = chain_fixture(WITHOUT_URDF_TWINS)

#: Y_a on the Python path and on the compiled path (which must not hand back)
both = both_of(noc.regressor, REGRESSOR)


@pytest.mark.parametrize("guessed", [False, True])
@pytest.mark.parametrize("friction", [False, True])
def test_a_batch_is_the_python_result(monkeypatch, chain, guessed, friction):
    qa, dqa, ddqa = moving(chain, 30)
    dqa[4, 0] = 0.0  # sign(0) = 0 on both paths
    kw = {"q_guess": chain.q_reference} if guessed else {}
    py, cc = both(monkeypatch, chain, qa, dqa, ddqa, friction=friction, **kw)
    p = 10 * (chain.model.njoints - 1) + (2 * chain.na if friction else 0)
    assert py.shape == cc.shape == (30, chain.na, p)
    assert close(py, cc), np.abs(py - cc).max()


def test_one_sample_is_the_python_result(monkeypatch, chain):
    qa, dqa, ddqa = (x[2] for x in moving(chain, 5))
    py, cc = both(monkeypatch, chain, qa, dqa, ddqa, friction=True)
    assert py.shape == cc.shape == (chain.na, 10 * (chain.model.njoints - 1) + 2 * chain.na)
    assert close(py, cc)


def test_the_regressor_times_the_parameters_is_the_inverse_dynamics(monkeypatch, chain):
    """Independent route: Y_a theta = tau_a (L^T rnea + friction) to 1e-10."""
    qa, dqa, ddqa = moving(chain, 12, amp=0.05)
    fric = noc.Friction(viscous={j: 0.3 + 0.2 * k for k, j in enumerate(chain.actuated)},
                        coulomb={j: 0.7 + 0.1 * k for k, j in enumerate(chain.actuated)})
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    for friction in (None, fric):
        theta = noc.parameters(chain, friction=friction)
        Y = noc.regressor(chain, qa, dqa, ddqa, friction=friction is not None)
        monkeypatch.setenv("NOC_KERNEL", "python")
        tau = noc.inverse_dynamics(chain, qa, dqa, ddqa, friction=friction)
        monkeypatch.setenv("NOC_KERNEL", "compiled")
        assert close(Y @ theta, tau), np.abs(Y @ theta - tau).max()


def test_compare_mode_catches_a_planted_wrong_kernel(monkeypatch):
    """NOC_KERNEL=compare raises on a regressor 1e-9 off (one chain per completion route)."""
    for name in ("psp3-platform", "fivebar-mjcf"):
        chain = built(name)
        qa, dqa, ddqa = moving(chain, 3)
        planted_off_is_caught(
            monkeypatch, chain, chains.kernel_of, "regressor",
            lambda c=chain, m=(qa, dqa, ddqa): noc.regressor(c, *m, friction=True),
            match="Y_a differs", afresh=False)
        monkeypatch.undo()


def test_a_sample_that_overflows_is_named_on_both_paths(monkeypatch):
    """What the kernel hands back (an overflow) gives the Python path's error and row."""
    chain = built("psp3-spherical")
    qa, dqa, ddqa = moving(chain, 4)
    dqa[2, 0] = 1e200  # its square overflows
    errors = []
    for path in ("python", "compiled"):
        monkeypatch.setenv("NOC_KERNEL", path)
        with pytest.raises(noc.ShapeError) as info:
            noc.regressor(chain, qa, dqa, ddqa)
        errors.append((str(info.value), info.value.sample))
    assert errors[0] == errors[1] and errors[0][1] == 2
