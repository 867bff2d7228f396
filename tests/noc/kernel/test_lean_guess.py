"""The lean one-sample entries from a ``q_guess``: the guess checked in the kernel.

One plain sample with a ``q_guess`` goes to the kernel's ``inverse_guess`` or
``dynamics_guess``, which normalise the guess on the manifold, use it only if it closes and
then track to qa (``guess_start``). These tests hold them to the Python path:
- a guess that closes, on a flat chain (the five-bar) and on one with a quaternion (the
  3-PSP's floating cut, whose guess is also given with a scaled quaternion, which both paths
  normalise): the lean entry runs, and its numbers are the Python path's (1e-10);
- a guess that does not close: the kernel hands it back and the full way projects it onto
  the closures (``tracking.start_of``), with the Python path's numbers;
- a guess that is not finite, or whose quaternion is zero: handed back, the Python error;
- the independent route: forward dynamics from the guess inverts the inverse dynamics, and
  the joint-space model gives the same tau_a.
"""

from __future__ import annotations

import numpy as np
import pytest
from both_paths import LEAN, LEAN_ENTRIES, close, lean_sample, needs_kernel, outcome, spied

import noc

pytestmark = needs_kernel

#: entry -> (the call of one sample (chain, qa, dqa, x, **keywords), the lean function called)
ENTRIES = {"inverse fast": (lambda c, qa, dqa, x, **kw: noc.inverse_dynamics(c, qa, dqa, x, **kw),
                            LEAN),
           **LEAN_ENTRIES}


@pytest.fixture(scope="module", params=["fivebar", "floating"])
def case(request):
    """(chain, one sample (qa, dqa, x), a guess that closes, the guess's quaternion slice)."""
    chain, sample = lean_sample(request.param)
    if request.param == "fivebar":
        return chain, sample, chain.q_reference.copy(), None
    model = chain.model
    free = next(j for j in range(1, model.njoints)
                if model.joints[j].shortname() == "JointModelFreeFlyer")
    start = model.joints[free].idx_q + 3
    return chain, sample, chain.q_reference.copy(), slice(start, start + 4)


def _both(monkeypatch, chain, sample, guess, entry):
    """(the Python path's outcome, the compiled one's, whether the lean entry ran)."""
    call, where = ENTRIES[entry]
    monkeypatch.setenv("NOC_KERNEL", "python")
    py = outcome(lambda: call(chain, *sample, q_guess=guess))
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    calls = spied(monkeypatch, where)
    cc = outcome(lambda: call(chain, *sample, q_guess=guess))
    return py, cc, calls


@pytest.mark.parametrize("entry", sorted(ENTRIES))
def test_a_closing_guess_runs_lean_with_the_python_numbers(monkeypatch, case, entry):
    chain, sample, guess, _ = case
    py, cc, calls = _both(monkeypatch, chain, sample, guess, entry)
    assert calls[:1] == [True], "the lean entry handed the sample back"
    assert isinstance(py, np.ndarray) and cc.shape == py.shape
    assert close(py, cc), np.abs(py - cc).max()


@pytest.mark.parametrize("entry", sorted(ENTRIES))
def test_a_scaled_quaternion_is_normalised_as_on_the_python_path(monkeypatch, case, entry):
    chain, sample, guess, quaternion = case
    if quaternion is None:
        pytest.skip("the five-bar has no quaternion")
    scaled = guess.copy()
    scaled[quaternion] *= 3.0
    py, cc, calls = _both(monkeypatch, chain, sample, scaled, entry)
    assert calls[:1] == [True], "the lean entry handed the sample back"
    assert close(py, cc), np.abs(py - cc).max()
    _, plain, _ = _both(monkeypatch, chain, sample, guess, entry)
    assert close(plain, cc)


@pytest.mark.parametrize("entry", sorted(ENTRIES))
def test_a_guess_that_does_not_close_is_projected_on_the_full_way(monkeypatch, case, entry):
    chain, sample, guess, _ = case
    off = guess.copy()
    off[chain.idx_qa] += 0.002  # actuated joints moved: the loops open by about 2 mm
    assert np.linalg.norm(chain._evaluate(chain._normalized(off, "q"))[0]) > chain.tol
    py, cc, calls = _both(monkeypatch, chain, sample, off, entry)
    assert calls[:1] == [False], "the lean entry took a guess that does not close"
    assert isinstance(py, np.ndarray)
    assert close(py, cc), np.abs(py - cc).max()


@pytest.mark.parametrize("entry", sorted(ENTRIES))
@pytest.mark.parametrize("bad", ["nan", "inf", "zero quaternion"])
def test_a_bad_guess_gives_the_python_error(monkeypatch, case, entry, bad):
    chain, sample, guess, quaternion = case
    wrong = guess.copy()
    if bad == "zero quaternion":
        if quaternion is None:
            pytest.skip("the five-bar has no quaternion")
        wrong[quaternion] = 0.0
    else:
        wrong[0] = np.nan if bad == "nan" else np.inf
    py, cc, calls = _both(monkeypatch, chain, sample, wrong, entry)
    assert isinstance(py, tuple), "the Python path should refuse this guess"
    assert cc == py
    assert calls[:1] == [False]


def test_the_guess_entries_agree_with_each_other(monkeypatch, case):
    """The independent route: forward dynamics from the guess inverts the inverse dynamics
    (on the Python path), and I ddqa + C dqa - tau_g of the joint-space model is tau_a."""
    chain, (qa, dqa, tau), guess, _ = case
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    ddqa = noc.forward_dynamics(chain, qa, dqa, tau, q_guess=guess)
    model = noc.joint_space_model(chain, qa, dqa, q_guess=guess)
    monkeypatch.setenv("NOC_KERNEL", "python")
    back = noc.inverse_dynamics(chain, qa, dqa, ddqa, q_guess=guess)
    assert close(tau, back, 1e-9)
    assert close(tau, model.I @ ddqa + model.C @ dqa - model.tau_g, 1e-9)
