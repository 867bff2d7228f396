"""Batches of independent samples on several threads (NOC_KERNEL_THREADS, issue 26 item 5).

The closed-form batches (3-PSP cuts without a guess) of inverse dynamics by both methods, of
the regressor, of forward dynamics by both methods and of the joint-space model give
bit-identical numbers on 1, 2 and 3 threads (the threads were really used:
the kernel's ``last_threads``), the GIL is released meanwhile (another Python thread runs), a
hand-back raised inside a worker thread reaches the caller, small batches and motions stay on
one thread, arrays that do not match are refused at the kernel's boundary, and bad values of
NOC_KERNEL_THREADS are refused with one clear error.
"""

import numpy as np
import pytest
from both_paths import built, chain_fixture, moving, needs_kernel

import noc
from noc.compiled import chains, loader, threads

pytestmark = needs_kernel

N = 200


chain = chain_fixture(["psp3-spherical", "psp3-floating"])


def kernel(chain):
    return chains.kernel_of(loader._load()[0], chain)


CALLS = {
    "fast": lambda c, *m: noc.inverse_dynamics(c, *m),
    "noc": lambda c, *m: noc.inverse_dynamics(c, *m, method="noc"),
    "regressor": lambda c, *m: noc.regressor(c, *m, friction=True),
    "forward": lambda c, qa, dqa, ddqa: noc.forward_dynamics(c, qa, dqa, 10.0 * ddqa),
    "forward-noc": lambda c, qa, dqa, ddqa: noc.forward_dynamics(c, qa, dqa, 10.0 * ddqa,
                                                                 method="noc"),
    "joint-space": lambda c, qa, dqa, ddqa: _flat(noc.joint_space_model(c, qa, dqa)),
}


def _flat(model):
    """A joint-space model's arrays side by side, (N, 2 na^2 + na + nq + nv)."""
    n = len(model.q)
    return np.hstack([np.reshape(getattr(model, k), (n, -1))
                      for k in ("I", "C", "tau_g", "q", "dq")])


@pytest.mark.parametrize("call", sorted(CALLS))
def test_threads_give_the_numbers_of_one_thread(monkeypatch, chain, call):
    m = moving(chain, N, amp=0.05)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    out = {}
    for n in (1, 2, 3):
        monkeypatch.setenv("NOC_KERNEL_THREADS", str(n))
        out[n] = CALLS[call](chain, *m)
        assert kernel(chain).last_threads == n
    assert np.array_equal(out[1], out[2]) and np.array_equal(out[1], out[3])
    monkeypatch.setenv("NOC_KERNEL", "python")  # and the Python path's numbers
    py = CALLS[call](chain, *m)
    assert np.abs(py - out[2]).max() <= 1e-10 * np.abs(py).max()


def test_small_batches_and_motions_stay_on_one_thread(monkeypatch, chain):
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    monkeypatch.setenv("NOC_KERNEL_THREADS", "4")
    noc.inverse_dynamics(chain, *moving(chain, 63))  # 31 samples per thread: too few
    assert kernel(chain).last_threads == 1
    noc.inverse_dynamics(chain, *moving(chain, 64))
    assert kernel(chain).last_threads == 2
    m = moving(chain, N)  # a motion (from a guess) is sequential: one thread
    monkeypatch.setenv("NOC_KERNEL_THREADS", "1")
    one = noc.inverse_dynamics(chain, *m, q_guess=chain.q_reference)
    monkeypatch.setenv("NOC_KERNEL_THREADS", "4")
    assert np.array_equal(noc.inverse_dynamics(chain, *m, q_guess=chain.q_reference), one)


def test_a_hand_back_inside_a_thread_reaches_the_caller(monkeypatch, chain):
    """A sample that does not close, in the second thread's block: KernelFallback, GIL held."""
    module = loader._load()[0]
    k = kernel(chain)
    k.threads = 2
    qa, dqa, ddqa = moving(chain, 100)
    Q = np.array([chain._closed_form(row) for row in qa])
    if not chain._flat:
        Q = np.array([noc_normalized(chain, q) for q in Q])
    Q[80] = chain.q_reference + 0.3  # does not close
    for entry in ("inverse_closed_batch", "regressor_closed_batch", "forward"):
        with pytest.raises(module.KernelFallback, match="does not close"):
            if entry == "forward":  # op 0: forward dynamics (fast)
                k.dynamics_closed_batch(0, Q, dqa, ddqa, chain._accepted)
            else:
                getattr(k, entry)(Q, dqa, ddqa, chain._accepted)
        assert k.last_threads == 2
    Q[80] = Q[79]
    assert np.isfinite(k.inverse_closed_batch(Q, dqa, ddqa, chain._accepted)).all()


def noc_normalized(chain, q):
    import pinocchio as pin

    return pin.normalize(chain.model, q)


@pytest.mark.parametrize("value,expected", [(None, 1), ("1", 1), (" 3 ", 3), ("256", 256),
                                            ("0", "cores"), ("auto", "cores"),
                                            ("AUTO", "cores")])
def test_the_thread_count_is_read(monkeypatch, value, expected):
    if value is None:
        monkeypatch.delenv("NOC_KERNEL_THREADS", raising=False)
    else:
        monkeypatch.setenv("NOC_KERNEL_THREADS", value)
    cores = threads._cores()
    assert cores >= 1
    assert threads.kernel_threads() == (cores if expected == "cores" else expected)


@pytest.mark.parametrize("value", ["-1", "two", "1.5", "257", "10000000000", "+2", ""])
def test_a_bad_thread_count_is_refused(monkeypatch, value):
    chain = built("psp3-spherical")
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    monkeypatch.setenv("NOC_KERNEL_THREADS", value)
    if value == "":  # empty: the default, one thread
        assert threads.kernel_threads() == 1
        return
    with pytest.raises(noc.InvalidChain, match="NOC_KERNEL_THREADS must be a whole number"):
        threads.kernel_threads()
    with pytest.raises(noc.InvalidChain, match="got '") as info:
        noc.inverse_dynamics(chain, *moving(chain, 3))
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("entry", ["inverse_closed_batch", "regressor_closed_batch",
                                   "regressor_motion"])
def test_a_batch_of_mismatched_arrays_is_refused_not_read_past(chain, entry):
    """A direct call of the kernel with arrays that do not match: ValueError, no crash."""
    k = kernel(chain)
    k.threads = 2
    qa, dqa, ddqa = moving(chain, 70)
    Q = np.tile(chain.q_reference, (70, 1))
    if entry == "regressor_motion":
        bad = [(chain.q_reference, qa, dqa[:60], ddqa), (chain.q_reference, qa[:, :1], dqa, ddqa),
               (chain.q_reference[:-1], qa, dqa, ddqa)]
        bad = [b + (True,) for b in bad]
    else:
        bad = [(Q, dqa[:60], ddqa), (Q[:, :-1], dqa, ddqa), (Q, dqa, ddqa[:, :1])]
        bad = [b + (chain._accepted,) for b in bad]
    for args in bad:
        with pytest.raises(ValueError, match="do not match|not of size nq"):
            getattr(k, entry)(*args)


def test_the_gil_is_released_during_a_threaded_batch():
    """Another Python thread runs while a threaded batch computes, and not during one thread's."""
    import threading
    import time

    chain = built("psp3-spherical")
    k = kernel(chain)
    qa, dqa, ddqa = moving(chain, 100)
    Q = np.array([chain._closed_form(row) for row in qa])
    n = 100
    Q, dqa, ddqa = (np.tile(x, (n, 1)) for x in (Q, dqa, ddqa))  # 10^4 samples
    seen = {}
    for threads_ in (1, 2):
        k.threads = threads_
        stamps, stop = [], threading.Event()

        def tick(stamps=stamps, stop=stop):
            while not stop.is_set():
                stamps.append(time.perf_counter())

        bg = threading.Thread(target=tick)
        bg.start()
        time.sleep(0.01)
        t0 = time.perf_counter()
        k.regressor_closed_batch(Q, dqa, ddqa, chain._accepted)
        t1 = time.perf_counter()
        stop.set()
        bg.join()
        assert k.last_threads == threads_
        margin = 0.1 * (t1 - t0)
        seen[threads_] = sum(t0 + margin < s < t1 - margin for s in stamps)
    assert seen[1] == 0, "one thread holds the GIL (the contrast of this test)"
    assert seen[2] > 0, "the GIL was held during the threaded batch"
