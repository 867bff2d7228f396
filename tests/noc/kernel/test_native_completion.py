"""A completion's compiled closed form in the kernel (``noc.Completion``'s ``native``).

The 3-PSP's three cuts give their closed form as a numba ``cfunc``
(``psp3_pin.fast._pose.complete_native``); the kernel calls it in place of the Python
completion, one sample or a batch. These tests hold it to the Python closed form:
- its q is the Python completion's, bit for bit (both normalised on the manifold, as the
  kernel does any q), on samples across the workspace;
- the lean entries and the batches then never call the Python completion, and give the
  numbers the Python completion gives (bit for bit: the same q, the same kernel);
- a sample outside the workspace is declined and gives the Python path's error;
- a planted wrong native closed form (its q off the closures) is handed back by the
  kernel's closure check, so the results stay right;
- a batch on two threads gives the numbers of one (the function is thread-safe).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from both_paths import built, flat_model, needs_kernel, outcome

import noc
from noc.compiled import loader
from noc.compiled.chains import kernel_of

pytestmark = needs_kernel

CUTS = ["spherical", "platform", "floating"]


def _samples(chain, n: int = 40) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(qa, dqa, ddqa) (n, 3) about the reference, inside the workspace."""
    rng = np.random.default_rng(3)
    qa = chain.qa_of(chain.q_reference) + rng.uniform(-0.03, 0.03, (n, 3))
    return qa, rng.normal(0.0, 0.2, (n, 3)), rng.normal(0.0, 5.0, (n, 3))


class _Counted:
    """A completion without ``native`` that counts its calls (the Python closed form)."""

    def __init__(self, completion) -> None:
        self._completion, self.calls = completion, 0

    def __call__(self, a):
        self.calls += 1
        return self._completion(a)

    def batch(self, a):
        self.calls += 1
        return self._completion.batch(a)


def _calls(monkeypatch, chain, name, *args):
    """A compiled call's result, with the Python completion's calls counted."""
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    cls, calls = type(chain.completion), []
    call, batch = cls.__call__, cls.batch
    with monkeypatch.context() as m:
        m.setattr(cls, "__call__", lambda self, a: (calls.append(1), call(self, a))[1])
        m.setattr(cls, "batch", lambda self, a: (calls.append(1), batch(self, a))[1])
        out = getattr(noc, name)(chain, *args)
    return out, len(calls)


@pytest.mark.parametrize("cut", CUTS)
def test_the_native_q_is_the_python_closed_forms(monkeypatch, cut):
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    chain = built(f"psp3-{cut}")
    kernel = kernel_of(loader.loaded_kernel(), chain)
    assert kernel.native
    qa = _samples(chain)[0]
    Q = np.reshape(kernel.native_rows(qa), (len(qa), chain.nq))
    for k, row in enumerate(qa):  # normalised on the manifold, as the kernel does any q
        assert np.array_equal(Q[k], pin.normalize(chain.model, chain._closed_form(row))), k


@pytest.mark.parametrize("cut", CUTS)
@pytest.mark.parametrize("name", ["inverse_dynamics", "forward_dynamics", "joint_space_model"])
def test_the_kernel_completes_without_the_python_closed_form(monkeypatch, cut, name):
    """One sample and a batch: no call of the Python completion, the same numbers as with a
    completion that has no native form (the Python closed form's q in the same kernel)."""
    chain = built(f"psp3-{cut}")
    qa, dqa, third = _samples(chain)
    args = (qa, dqa) if name == "joint_space_model" else (qa, dqa, third)

    def flat(x):
        return flat_model(x) if name == "joint_space_model" else x

    for sample in ([a[7] for a in args], list(args)):
        got, calls = _calls(monkeypatch, chain, name, *sample)
        assert calls == 0, "the Python closed form was called"
        plain = built(f"psp3-{cut}")
        plain.completion = _Counted(plain.completion)  # no native: the Python q
        monkeypatch.setenv("NOC_KERNEL", "compiled")
        want = getattr(noc, name)(plain, *sample)
        assert plain.completion.calls >= 1
        assert np.array_equal(flat(got), flat(want))


@pytest.mark.parametrize("cut", CUTS)
def test_a_sample_outside_the_workspace_gives_the_python_error(monkeypatch, cut):
    chain = built(f"psp3-{cut}")
    qa, dqa, ddqa = _samples(chain, 5)
    qa[2] += [0.5, -0.5, 0.0]  # far outside: the closed form has no pose there
    for sample in ((qa[2], dqa[2], ddqa[2]), (qa, dqa, ddqa)):
        monkeypatch.setenv("NOC_KERNEL", "python")
        expected = outcome(lambda s=sample: noc.inverse_dynamics(chain, *s))
        assert isinstance(expected, tuple)
        monkeypatch.setenv("NOC_KERNEL", "compiled")
        assert outcome(lambda s=sample: noc.inverse_dynamics(chain, *s)) == expected


@pytest.mark.parametrize("cut", CUTS)
def test_a_wrong_native_closed_form_is_handed_back(monkeypatch, cut):
    """A planted fault: the native q's entries permuted (off the closures). The kernel's
    closure check hands every sample back, and the results are the Python closed form's."""
    chain = built(f"psp3-{cut}")
    qa, dqa, ddqa = _samples(chain, 6)
    monkeypatch.setenv("NOC_KERNEL", "python")
    want = noc.inverse_dynamics(chain, qa, dqa, ddqa)
    address, context, owner = chain.completion.native
    wrong = context.copy()
    nq = int(wrong[0])
    gather = wrong[len(wrong) - nq:]
    gather[[0, 1]] = gather[[1, 0]]  # leg 1's slider and the next joint swapped
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    kernel = kernel_of(loader.loaded_kernel(), chain)
    kernel.set_native(address, wrong, owner)
    try:
        with pytest.raises(loader.loaded_kernel().KernelFallback, match="does not close"):
            kernel.inverse_native(qa[0], dqa[0], ddqa[0], chain._accepted)
        for k in range(len(qa)):
            assert np.allclose(noc.inverse_dynamics(chain, qa[k], dqa[k], ddqa[k]), want[k],
                               rtol=1e-10, atol=1e-12)
        assert np.allclose(noc.inverse_dynamics(chain, qa, dqa, ddqa), want,
                           rtol=1e-10, atol=1e-12)
    finally:
        kernel.set_native(address, context, owner)


def test_a_batch_on_two_threads_is_the_batch_on_one(monkeypatch):
    chain = built("psp3-floating")
    qa, dqa, ddqa = _samples(chain, 400)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    monkeypatch.setenv("NOC_KERNEL_THREADS", "1")
    one = noc.inverse_dynamics(chain, qa, dqa, ddqa)
    monkeypatch.setenv("NOC_KERNEL_THREADS", "2")
    assert np.array_equal(noc.inverse_dynamics(chain, qa, dqa, ddqa), one)


@pytest.mark.parametrize("native,what", [
    ([1, np.zeros(3), None], "native form is list"),
    ((0, np.zeros(3), None), "native address is 0"),
    (("0x10", np.zeros(3), None), "native address is '0x10'"),
    ((True, np.zeros(3), None), "native address is True"),
    ((16, np.zeros((2, 2)), None), "native context"),
    ((16, [np.nan], None), "native context"),
    ((16, "abc", None), "native context"),
], ids=["list", "zero", "str", "bool", "2-d", "nan", "text"])
def test_a_malformed_native_form_is_a_clear_error(monkeypatch, native, what):
    """A completion's ``native`` that is not what noc.Completion says: InvalidChain, which
    names the part and what to give, before any call into the address."""
    chain = built("psp3-spherical")
    plain = chain.completion

    class Bad:
        def __call__(self, a):
            return plain(a)

    Bad.native = native
    chain.completion = Bad()
    qa, dqa, ddqa = _samples(chain, 3)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    for sample in ((qa[0], dqa[0], ddqa[0]), (qa, dqa, ddqa)):
        with pytest.raises(noc.InvalidChain, match=what):
            noc.inverse_dynamics(chain, *sample)
