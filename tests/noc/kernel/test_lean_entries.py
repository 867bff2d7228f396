"""The lean one-sample entries of method "noc", forward dynamics and the joint-space model.

As the inverse dynamics' lean entry (``tests/noc/test_noc_kernel_speed.py``): one plain sample
goes to the kernel with the least Python (``noc.compiled.lean``) and gives the Python path's
numbers (1e-10), judged by an independent route too; other inputs take the full way; NaN, inf
and overflowing inputs are handed back and give the Python path's error; the compare mode
catches a planted wrong entry.
"""

from __future__ import annotations

import numpy as np
import pytest
from both_paths import LEAN_ENTRIES, close, lean_sample, needs_kernel, outcome, spied

import noc
from noc.compiled import lean

pytestmark = needs_kernel

ENTRIES = LEAN_ENTRIES


@pytest.fixture(scope="module", params=["spherical", "platform", "floating", "fivebar"])
def case(request):
    """A chain and one sample: the 3-PSP cuts from qa alone, the five-bar with q_guess."""
    chain, sample = lean_sample(request.param)
    return chain, sample, {"q_guess": chain.q_reference} if request.param == "fivebar" else {}


@pytest.mark.parametrize("entry", sorted(ENTRIES))
def test_the_lean_entry_runs_and_gives_the_python_numbers(monkeypatch, case, entry):
    chain, sample, kw = case
    call, where = ENTRIES[entry]
    monkeypatch.setenv("NOC_KERNEL", "python")
    py = call(chain, *sample, **kw)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    calls = spied(monkeypatch, where)
    cc = call(chain, *sample, **kw)
    assert calls == [True], "the lean entry handed the sample back"
    assert cc.shape == py.shape
    assert close(py, cc), np.abs(py - cc).max()


def test_the_lean_results_agree_with_the_python_inverse_dynamics(monkeypatch, case):
    """The independent route: forward dynamics inverts the inverse dynamics, and the
    joint-space model's I ddqa + C dqa - tau_g is its tau_a; method "noc" drives Pinocchio's
    constraintDynamics."""
    chain, (qa, dqa, tau), kw = case
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    ddqa = noc.forward_dynamics(chain, qa, dqa, tau, **kw)
    model = noc.joint_space_model(chain, qa, dqa, **kw)
    tau_noc = noc.inverse_dynamics(chain, qa, dqa, ddqa, method="noc", **kw)
    monkeypatch.setenv("NOC_KERNEL", "python")
    back = noc.inverse_dynamics(chain, qa, dqa, ddqa, **kw)
    assert close(tau, back, 1e-9)
    assert close(tau, model.I @ ddqa + model.C @ dqa - model.tau_g, 1e-9)
    assert noc.check_constraint_dynamics(chain, qa, dqa, ddqa, tau_a=tau_noc, **kw).ok(1e-9)


@pytest.mark.parametrize("entry", sorted(ENTRIES))
def test_other_inputs_take_the_full_way(monkeypatch, case, entry):
    """Lists, float32 arrays, batches of one: the lean entry declines."""
    chain, (qa, dqa, x), kw = case
    call, where = ENTRIES[entry]
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    want = call(chain, qa, dqa, x, **kw)
    calls = spied(monkeypatch, where)
    for args in ((list(qa), dqa, x), (qa, dqa.astype(np.float32), x),
                 (qa[None, :], dqa[None, :], x[None, :])):
        got = call(chain, *args, **kw)
        assert np.allclose(np.reshape(got, -1), np.reshape(want, -1), rtol=1e-6, atol=1e-9)
    assert calls == [False, False, False]


@pytest.mark.parametrize("entry", sorted(ENTRIES))
@pytest.mark.parametrize("slot,value", [(0, np.nan), (1, np.inf), (2, -np.inf), (1, 1e308)])
def test_bad_samples_give_the_python_error(monkeypatch, case, entry, slot, value):
    """NaN, inf or an overflowing input: handed back, the same error as on the Python path
    (or, where the Python path has none, as the five-bar's joint-space model at a huge
    velocity, its numbers)."""
    chain, sample, kw = case
    call, where = ENTRIES[entry]
    if entry == "joint space" and slot == 2:
        pytest.skip("the joint-space model takes no third vector")
    bad = [x.copy() for x in sample]
    bad[slot][0] = value
    if value == 1e308:  # a velocity whose products overflow
        bad[slot][:2] = [value, -0.5 * value]
    monkeypatch.setenv("NOC_KERNEL", "python")
    expected = outcome(lambda: call(chain, *bad, **kw))
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    calls = spied(monkeypatch, where)
    got = outcome(lambda: call(chain, *bad, **kw))
    if isinstance(expected, np.ndarray):
        assert close(expected, got)
    else:
        assert got == expected
        assert calls == [False]


@pytest.mark.parametrize("entry", sorted(ENTRIES))
def test_compare_mode_catches_a_planted_wrong_lean_entry(monkeypatch, case, entry):
    chain, sample, kw = case
    call, where = ENTRIES[entry]
    monkeypatch.setenv("NOC_KERNEL", "compare")
    good = call(chain, *sample, **kw)
    name = where.rsplit(".", 1)[1]
    real = getattr(lean, name)

    def off(*a):
        out = real(*a)
        if isinstance(out, tuple):  # the joint-space model: I off
            return (out[0] * (1.0 + 1e-9),) + out[1:]
        return out * (1.0 + 1e-9)

    monkeypatch.setattr(where, off)
    with pytest.raises(noc.KernelMismatch, match="differs"):
        call(chain, *sample, **kw)
    monkeypatch.setattr(where, real)
    assert np.array_equal(call(chain, *sample, **kw), good)


@pytest.mark.parametrize("entry", sorted(ENTRIES))
def test_none_for_a_vector_gives_the_python_error(monkeypatch, case, entry):
    """None (or a list) in place of a vector: the lean entry declines; the full way refuses."""
    chain, (qa, dqa, x), kw = case
    call, where = ENTRIES[entry]
    if entry == "joint space":
        bad = (qa, None, x)
    else:
        bad = (qa, dqa, None)
    monkeypatch.setenv("NOC_KERNEL", "python")
    expected = outcome(lambda: call(chain, *bad, **kw))
    assert isinstance(expected, tuple)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    calls = spied(monkeypatch, where)
    assert outcome(lambda: call(chain, *bad, **kw)) == expected
    assert calls == [False]


def test_the_lean_joint_space_model_is_the_same_frozen_object(monkeypatch):
    """The lean path builds its JointSpaceModel without the frozen __init__: equal to the
    one the Python path builds, with the same fields, and as frozen."""
    import dataclasses

    chain, (qa, dqa, _) = lean_sample("spherical")
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    fast = noc.joint_space_model(chain, qa, dqa)
    monkeypatch.setenv("NOC_KERNEL", "python")
    slow = noc.joint_space_model(chain, qa, dqa)
    assert type(fast) is noc.JointSpaceModel
    assert [f.name for f in dataclasses.fields(fast)] == list(vars(fast))
    for name in ("I", "C", "tau_g", "q", "dq"):
        assert close(getattr(slow, name), getattr(fast, name), 1e-10), name
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.I = slow.I  # type: ignore[misc]
    again = noc.JointSpaceModel(*(getattr(fast, f.name) for f in dataclasses.fields(fast)))
    assert all(getattr(again, f.name) is getattr(fast, f.name)
               for f in dataclasses.fields(fast))
