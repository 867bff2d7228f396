"""The lean one-sample entry and the vectorised closed form of the compiled path (issue 26).

``noc.inverse_dynamics`` of one plain sample (float64 vectors, no friction) goes straight to
the kernel (``noc.compiled.lean.inverse_lean``) and skips the full validation; everything
else goes the full way. Checked here: the entry runs where it should (a spy), gives the
Python numbers (1e-10) and forces that drive Pinocchio's constraintDynamics (1e-9), hands
back every input the Python path refuses (the same error, the same message), a planted wrong
kernel is caught in compare mode, and NOC_KERNEL is read once with an explicit reset.
A batch of a chain whose completion has a vectorised form (``completion.batch``, the 3-PSP's
spherical and platform cuts) is completed in one call: the same numbers as sample by sample.
"""

import os
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import noc
from noc.compiled import inverse as compiled_inverse
from noc.compiled import lean as compiled_lean
from noc.compiled import loader

sys.path.insert(0, str(Path(__file__).resolve().parent / "kernel"))
from both_paths import CHAINS, LEAN, needs_kernel, spied  # noqa: E402

FIVE = os.path.join(os.path.dirname(__file__), "..", "..", "robots", "fivebar")


def _psp3(cut):
    return CHAINS[f"psp3-{cut}"]()


class _PythonOnly:
    """A completion without its compiled closed form (``native``): its Python one-sample
    form and its vectorised ``batch``, which the kernel then uses."""

    def __init__(self, completion) -> None:
        self._completion = completion

    def __call__(self, a):
        return self._completion(a)

    def batch(self, a):
        return self._completion.batch(a)


def _vectorised(cut):
    """A 3-PSP cut whose batches take the vectorised closed form (no native one)."""
    chain = _psp3(cut)
    chain.completion = _PythonOnly(chain.completion)
    return chain


@pytest.fixture(scope="module", params=["spherical", "platform", "floating", "fivebar"])
def case(request):
    """A chain and one sample: the 3-PSP cuts from qa alone, the five-bar with q_guess."""
    if request.param == "fivebar":
        chain = noc.chain_from_urdf(os.path.join(FIVE, "fivebar.urdf"),
                                    closures=os.path.join(FIVE, "fivebar.yaml"))
        qa = chain.qa_of(chain.q_reference) + 0.05
        return chain, (qa, np.array([0.3, -0.2]), np.array([1.5, 0.7])), \
            {"q_guess": chain.q_reference}
    chain = _psp3(request.param)
    qa = chain.qa_of(chain.q_reference) + 0.01
    return chain, (qa, np.array([0.1, -0.2, 0.05]), np.array([1.0, 0.5, -0.7])), {}


@needs_kernel
def test_the_lean_entry_runs_and_gives_the_python_numbers(monkeypatch, case):
    chain, sample, kw = case
    monkeypatch.setenv("NOC_KERNEL", "python")
    py = noc.inverse_dynamics(chain, *sample, **kw)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    calls = spied(monkeypatch, LEAN)
    cc = noc.inverse_dynamics(chain, *sample, **kw)
    assert calls == [True], "the lean entry handed the sample back"
    assert cc.shape == (chain.na,)
    assert np.abs(cc - py).max() <= 1e-10 * np.abs(py).max()
    # the independent route: these forces drive Pinocchio's constraintDynamics
    monkeypatch.setenv("NOC_KERNEL", "python")
    check = noc.check_constraint_dynamics(chain, sample[0], sample[1], sample[2], tau_a=cc,
                                          **kw)
    assert np.array_equal(check.tau_a[0], cc)
    assert check.ok(1e-9), check


@needs_kernel
def test_other_inputs_take_the_full_way(monkeypatch, case):
    """Lists, int arrays, batches: the lean entry declines, the full validation runs."""
    chain, (qa, dqa, ddqa), kw = case
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    want = noc.inverse_dynamics(chain, qa, dqa, ddqa, **kw)
    calls = spied(monkeypatch, LEAN)
    for args in ((list(qa), dqa, ddqa), (qa, dqa.astype(np.float32), ddqa),
                 (qa[None, :], dqa[None, :], ddqa[None, :])):
        got = noc.inverse_dynamics(chain, *args, **kw)
        assert np.allclose(np.reshape(got, -1), want, rtol=1e-6, atol=1e-9)
    assert calls == [False, False, False]


def _error(call):
    try:
        call()
    except noc.NocError as exc:
        return type(exc), str(exc)
    raise AssertionError("no error")


@needs_kernel
@pytest.mark.parametrize("slot,value", [(0, np.nan), (1, np.inf), (2, -np.inf), (1, 1e308)])
def test_bad_samples_give_the_python_error(monkeypatch, case, slot, value):
    """NaN, inf or an overflowing input: handed back, the same error as on the Python path."""
    chain, sample, kw = case
    bad = [x.copy() for x in sample]
    bad[slot][0] = value
    if value == 1e308:  # a velocity whose products overflow
        bad[slot][:2] = [value, -0.5 * value]
    monkeypatch.setenv("NOC_KERNEL", "python")
    expected = _error(lambda: noc.inverse_dynamics(chain, *bad, **kw))
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    calls = spied(monkeypatch, LEAN)
    assert _error(lambda: noc.inverse_dynamics(chain, *bad, **kw)) == expected
    assert calls == [False]


@needs_kernel
def test_a_wrong_size_closed_form_is_handed_back(monkeypatch):
    """The kernel checks the sizes it is given: a closed form of the wrong size is refused
    by the Python path's own message, never read out of bounds."""
    chain = _psp3("spherical")
    qa = chain.qa_of(chain.q_reference)
    real = chain.completion
    monkeypatch.setattr(chain, "completion", lambda a: real(a)[:-1])
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    calls = spied(monkeypatch, LEAN)
    with pytest.raises(noc.InvalidChain, match="the completion returned shape"):
        noc.inverse_dynamics(chain, qa, np.zeros(3), np.zeros(3))
    assert calls == [False]


@needs_kernel
def test_compare_mode_catches_a_planted_wrong_lean_entry(monkeypatch, case):
    chain, sample, kw = case
    monkeypatch.setenv("NOC_KERNEL", "compare")
    good = noc.inverse_dynamics(chain, *sample, **kw)
    real = compiled_lean.inverse_lean
    monkeypatch.setattr("noc.dynamics.inverse.inverse_lean",
                        lambda *a: real(*a) * (1.0 + 1e-9))
    with pytest.raises(noc.KernelMismatch, match="tau_a differs"):
        noc.inverse_dynamics(chain, *sample, **kw)
    monkeypatch.setattr("noc.dynamics.inverse.inverse_lean", real)
    assert np.array_equal(noc.inverse_dynamics(chain, *sample, **kw), good)


def test_noc_kernel_is_read_once_until_reset(monkeypatch):
    monkeypatch.setattr(os, "environ", dict(os.environ, NOC_KERNEL="python"))
    loader.reset_path()
    assert loader.kernel_path() == "python"
    os.environ["NOC_KERNEL"] = "fortran"
    assert loader.kernel_path() == "python"  # kept
    loader.reset_path()
    with pytest.raises(noc.InvalidChain, match="NOC_KERNEL must be auto"):
        loader.kernel_path()
    os.environ["NOC_KERNEL"] = "compare"
    assert loader.kernel_path() == "compare"


@pytest.mark.parametrize("cut", ["spherical", "platform", "floating"])
def test_the_vectorised_closed_form_is_the_per_sample_one(cut):
    from psp3_pin.trajectories import aggressive

    chain = _psp3(cut)
    qa = aggressive().sample(50).a
    Q = chain.completion.batch(qa)
    one = np.array([chain.completion(a) for a in qa])
    # the floating cut's quaternions: the same operations, summed in another order
    assert np.abs(Q - one).max() <= (2e-16 if cut == "floating" else 0.0)


def test_the_vectorised_quaternions_are_eigens():
    """Both branches of the conversion (trace > 0, and each largest diagonal entry)."""
    from psp3_pin._quaternion import _quaternion, _quaternions

    rng = np.random.default_rng(7)
    R = np.array([pin.Quaternion(*rng.normal(size=4)).normalized().matrix()
                  for _ in range(200)] + [np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]),
                                          np.diag([-1.0, -1.0, 1.0])])
    expected = []
    for M in R:
        c = pin.Quaternion(M).normalized().coeffs()
        expected.append(-c if c[3] < 0.0 else c)
    assert (np.trace(R, axis1=1, axis2=2) <= 0.0).sum() > 50  # the second branch is run
    assert np.abs(_quaternions(R) - np.array(expected)).max() <= 4e-16
    # one matrix in scalar arithmetic (the one-sample closed form): the same
    one = np.array([_quaternion(M.reshape(-1).tolist()) for M in R])
    assert np.abs(one - np.array(expected)).max() <= 4e-16
    assert np.abs(one - _quaternions(R)).max() <= 2e-16
    assert np.all(one[:, 3] >= 0.0)
    # the compiled batch (the floating cut's closed-form batches): _quaternion's arithmetic
    from psp3_pin.fast.kernels import load

    out = np.zeros((len(R), 14))
    out[:, 2:11] = R.reshape(len(R), 9)
    dest = np.full((len(R), 7), np.nan)
    load("_pose").quaternion_rows(out, 2, dest, 3)
    assert np.array_equal(dest[:, 3:], one)
    assert np.isnan(dest[:, :3]).all()  # nothing written outside the four columns


def test_the_vectorised_closed_form_declines_a_batch_that_fails():
    chain = _psp3("spherical")
    qa = np.tile(chain.qa_of(chain.q_reference), (4, 1))
    qa[2] += 10.0  # beyond the workspace
    assert chain.completion.batch(qa) is None


@needs_kernel
@pytest.mark.parametrize("cut", ["spherical", "platform", "floating"])
def test_a_batch_uses_the_vectorised_closed_form(monkeypatch, cut):
    from psp3_pin.trajectories import aggressive

    chain = _vectorised(cut)
    t = aggressive().sample(30)
    monkeypatch.setenv("NOC_KERNEL", "python")
    py = noc.inverse_dynamics(chain, t.a, t.da, t.dda)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    used = []
    real = compiled_inverse._closed_batch
    monkeypatch.setattr(compiled_inverse, "_closed_batch",
                        lambda *a: used.append(1) or real(*a))
    per_sample = []
    monkeypatch.setattr(chain, "_closed_form", lambda a: per_sample.append(1))
    cc = noc.inverse_dynamics(chain, t.a, t.da, t.dda)
    assert used == [1] and per_sample == []
    assert np.abs(cc - py).max() <= 1e-10 * np.abs(py).max()


@needs_kernel
def test_compare_mode_catches_a_planted_wrong_vectorised_closed_form(monkeypatch):
    """Rows of another batch's order: every row closes, so only the comparison sees it."""
    from psp3_pin.trajectories import aggressive

    chain = _vectorised("spherical")
    t = aggressive().sample(30)
    monkeypatch.setenv("NOC_KERNEL", "compare")
    good = noc.inverse_dynamics(chain, t.a, t.da, t.dda)
    real = chain.completion.batch
    monkeypatch.setattr(chain.completion, "batch", lambda a: real(a)[::-1].copy())
    with pytest.raises(noc.KernelMismatch, match="tau_a differs"):
        noc.inverse_dynamics(chain, t.a, t.da, t.dda)
    monkeypatch.setattr(chain.completion, "batch", lambda a: real(a)[:, :-1].copy())
    assert np.array_equal(noc.inverse_dynamics(chain, t.a, t.da, t.dda), good)  # declined


@needs_kernel
def test_a_vectorised_closed_form_off_the_manifold_is_declined(monkeypatch):
    """The floating cut's rows must hold unit quaternions (to 1e-10), as one q must."""
    from psp3_pin.trajectories import aggressive

    chain = _vectorised("floating")
    t = aggressive().sample(30)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    good = noc.inverse_dynamics(chain, t.a, t.da, t.dda)
    real = chain.completion.batch
    flyer = next(j for j in chain.model.joints if j.shortname() == "JointModelFreeFlyer")
    quat = slice(flyer.idx_q + 3, flyer.idx_q + 7)
    assert np.allclose(np.linalg.norm(real(t.a)[:, quat], axis=1), 1.0)

    def scaled(a, factor):
        Q = real(a)
        Q[5, quat] *= factor
        return Q

    monkeypatch.setattr(chain.completion, "batch", lambda a: scaled(a, 1.0 + 1e-12))
    assert np.abs(noc.inverse_dynamics(chain, t.a, t.da, t.dda) - good).max() <= \
        1e-10 * np.abs(good).max()  # within 1e-10: normalised, used
    monkeypatch.setattr(chain.completion, "batch", lambda a: scaled(a, 1.1))
    per_sample = []
    real_one = chain._closed_form
    monkeypatch.setattr(chain, "_closed_form", lambda a: per_sample.append(1) or real_one(a))
    assert np.array_equal(noc.inverse_dynamics(chain, t.a, t.da, t.dda), good)  # declined
    assert len(per_sample) == 30  # the rows one by one
    kernel = chain.__dict__["_compiled_kernel"][1]
    with pytest.raises(compiled_inverse.loaded_kernel().KernelFallback, match="manifold"):
        kernel.normalized_rows(scaled(t.a, 1.1))
