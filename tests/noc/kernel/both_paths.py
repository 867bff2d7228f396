"""The shared helpers of the compiled-kernel tests: one call on both paths, spies, planted kernels.

* :data:`CHAINS` (the 3-PSP cuts with their closed form, the five-bar, the 3-RPS and the Delta
  by URDF + YAML and by MJCF, the 3-PSP's MJCF), :func:`built`, :func:`chain_fixture`,
  :func:`motion` (and :func:`moving`, never at rest), :func:`close`;
* :func:`spied` (did a compiled call run, or hand back?), :func:`both` (a call on the Python
  and the compiled path, the compiled one spied; :func:`both_of` makes one for a function),
  :func:`agrees` (the test of one sample or a motion on both paths);
* :data:`LEAN_ENTRIES` (the one-sample calls that have a lean entry besides
  ``method="fast"``), :func:`flat_model` (a joint-space model as one vector) and
  :func:`outcome` (a call's result, or its error as (type, message));
* :func:`judged_by_constraint_dynamics` (the compiled forces and Pinocchio's check of them);
* the planted faults: :class:`Off` (a real kernel 1e-9 off), :func:`planted_off_is_caught`
  (the compare mode catches it), :func:`heavier` (a chain on masses 0.1 % off, to build a
  wrong kernel on) and :func:`a_heavier_kernel_differs` (the comparison catches it).

Imported by name (``from both_paths import ...``): pytest puts this folder on ``sys.path``
for its own test files; the files of other folders add it first.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import noc
from noc.compiled import loader

ROBOTS = Path(__file__).resolve().parents[3] / "robots"
FIVE = ROBOTS / "fivebar"

needs_kernel = pytest.mark.skipif(loader._load()[0] is None,
                                  reason="noc._kernel is not built here (pip install .)")


def _psp3(cut):
    from psp3_pin import Psp3

    return Psp3().chain(cut)


#: a chain's name: a function that makes it afresh
CHAINS = {
    "psp3-spherical": lambda: _psp3("spherical"),
    "psp3-platform": lambda: _psp3("platform"),
    "psp3-floating": lambda: _psp3("floating"),
    "fivebar-urdf": lambda: noc.chain_from_urdf(str(FIVE / "fivebar.urdf"),
                                                closures=str(FIVE / "fivebar.yaml")),
    "fivebar-mjcf": lambda: noc.chain_from_mjcf(str(FIVE / "fivebar.xml")),
    "3rps-urdf": lambda: noc.chain_from_urdf(str(ROBOTS / "3rps" / "robot.urdf"),
                                             closures=str(ROBOTS / "3rps" / "robot.yaml")),
    "3rps-mjcf": lambda: noc.chain_from_mjcf(str(ROBOTS / "3rps" / "rps3.xml")),
    "psp3-mjcf": lambda: noc.chain_from_mjcf(str(ROBOTS / "psp3" / "psp3.xml")),
    "delta-urdf": lambda: noc.chain_from_urdf(str(ROBOTS / "delta" / "delta.urdf"),
                                              closures=str(ROBOTS / "delta" / "delta.yaml")),
    "delta-mjcf": lambda: noc.chain_from_mjcf(str(ROBOTS / "delta" / "delta.xml")),
}

#: the chains less the URDF + YAML twins of the 3-RPS and the Delta (their MJCF stays)
WITHOUT_URDF_TWINS = sorted(set(CHAINS) - {"3rps-urdf", "delta-urdf"})


def built(name: str) -> noc.ClosedChain:
    """``CHAINS[name]`` made afresh, its mobility counted (as the first call of any function
    does: the kernel runs from the second call on)."""
    chain = CHAINS[name]()
    chain.dof  # noqa: B018
    return chain


def chain_fixture(names):
    """A module-scoped fixture ``chain``: each chain of ``names`` (of CHAINS, in that order),
    built once per test file; the test ids are the names. Assign it to ``chain``."""

    @pytest.fixture(scope="module", params=list(names))
    def chain(request):
        return built(request.param)

    return chain


def motion(chain: noc.ClosedChain, n: int, amp: float = 0.01, *, w=None,
           dqa_offset: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A smooth motion of n samples about the reference: qa, dqa, ddqa, (n, na) each.

    qa = qa_ref + amp sin(w t) [rad or m] for t in [0, 1] s, with the angular frequencies
    ``w`` (na,) [rad/s] (default: from 1 to 2), dqa its derivative plus ``dqa_offset`` (a
    velocity never zero, for the friction columns), ddqa the derivative of amp w cos(w t).
    """
    qa0 = chain.qa_of(chain.q_reference)
    t = np.linspace(0.0, 1.0, n)[:, None]
    w = np.linspace(1.0, 2.0, chain.na)[None, :] if w is None else np.asarray(w)[None, :]
    qa = qa0 + amp * np.sin(w * t)
    dqa = amp * w * np.cos(w * t) + dqa_offset
    ddqa = -amp * w**2 * np.sin(w * t)
    return qa, dqa, ddqa


def moving(chain: noc.ClosedChain, n: int, amp: float = 0.01
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`motion` with 0.003 [rad/s or m/s] added to every velocity: never at rest (the
    friction columns' sign(dqa) is never 0)."""
    return motion(chain, n, amp, dqa_offset=0.003)


def with_and_without(kernel, flag: str, call: Callable) -> tuple:
    """(call() with the kernel's boolean ``flag`` on, call() with it off); the flag must be
    on at first and is on again afterwards, whatever call() does."""
    assert getattr(kernel, flag), flag
    try:
        with_flag = call()
        setattr(kernel, flag, False)
        return with_flag, call()
    finally:
        setattr(kernel, flag, True)


def close(a, b, rtol: float = 1e-10) -> bool:
    """max |a - b| <= rtol max |a|: b equals the reference a to ``rtol`` relative."""
    a, b = np.asarray(a), np.asarray(b)
    scale = max(float(np.abs(a).max()), 1e-300)
    return float(np.abs(a - b).max()) <= rtol * scale


# ------------------------------------------------------------------ spies, both paths

#: the compiled calls, as the noc modules that call them name them (what :func:`spied` takes)
LEAN = "noc.dynamics.inverse.inverse_lean"
FAST = "noc.dynamics.inverse.inverse_fast"
NOC = "noc.dynamics.inverse.inverse_noc"
HYBRID = "noc.dynamics.inverse.inverse_hybrid"
FORWARD = "noc.dynamics.forward.forward_fast"
JOINT_SPACE = "noc.dynamics.joint_space.joint_space_fast"
REGRESSOR = "noc.identification.regressor.regressor_fast"
NOC_LEAN = "noc.dynamics.inverse.inverse_noc_lean"
FORWARD_LEAN = "noc.dynamics.forward.forward_lean"
JOINT_SPACE_LEAN = "noc.dynamics.joint_space.joint_space_lean"


def flat_model(model) -> np.ndarray:
    """A joint-space model's I, C, tau_g, q and dq as one vector."""
    return np.concatenate([np.ravel(getattr(model, k)) for k in ("I", "C", "tau_g", "q", "dq")])


#: entry -> (the call of one sample (chain, qa, dqa, x, **keywords), the lean function where
#: it is called), for the lean entries of method "noc", forward dynamics and the joint-space
#: model (its x is not used)
LEAN_ENTRIES = {
    "inverse noc": (lambda c, qa, dqa, x, **kw: noc.inverse_dynamics(c, qa, dqa, x,
                                                                     method="noc", **kw),
                    NOC_LEAN),
    "forward fast": (lambda c, qa, dqa, x, **kw: noc.forward_dynamics(c, qa, dqa, x, **kw),
                     FORWARD_LEAN),
    "forward noc": (lambda c, qa, dqa, x, **kw: noc.forward_dynamics(c, qa, dqa, x,
                                                                     method="noc", **kw),
                    FORWARD_LEAN),
    "joint space": (lambda c, qa, dqa, x, **kw: flat_model(noc.joint_space_model(c, qa, dqa,
                                                                                 **kw)),
                    JOINT_SPACE_LEAN),
}


def lean_sample(name: str) -> tuple:
    """(chain, one sample (qa, dqa, x)) of the lean entries' tests: "fivebar" (URDF + YAML)
    near its reference pose, or a 3-PSP cut ("spherical", "platform", "floating") near its
    reference, from its closed form."""
    if name == "fivebar":
        chain = noc.chain_from_urdf(str(FIVE / "fivebar.urdf"),
                                    closures=str(FIVE / "fivebar.yaml"))
        qa = chain.qa_of(chain.q_reference) + 0.05
        return chain, (qa, np.array([0.3, -0.2]), np.array([1.5, 0.7]))
    chain = built(f"psp3-{name}")
    qa = chain.qa_of(chain.q_reference) + 0.01
    return chain, (qa, np.array([0.1, -0.2, 0.05]), np.array([30.0, 5.0, -7.0]))


def outcome(call: Callable) -> object:
    """``call()``'s result, or its NocError as (type, message)."""
    try:
        return call()
    except noc.NocError as exc:
        return type(exc), str(exc)


class Calls(list):
    """Whether each spied call ran compiled (True: it returned a result) or handed the call
    back (False: None), in order; ``named`` has every call as (function name, ran)."""

    def __init__(self):
        super().__init__()
        self.named: list[tuple[str, bool]] = []
        self.spies: list[tuple[object, str, Callable]] = []  # (module, name, what it was)


def spied(monkeypatch: pytest.MonkeyPatch, *wheres: str, goes_on: tuple[str, ...] = ()
          ) -> Calls:
    """Replace each compiled call ``where`` ("module.name", as :data:`LEAN` ...) by a spy of
    the real one, for the rest of the test (or until :func:`both` puts it back).

    A None of a name in ``goes_on`` is no verdict (the caller goes on to another compiled
    entry): it is in ``calls.named`` only.
    """
    calls = Calls()
    for where in wheres:
        module_name, name = where.rsplit(".", 1)
        module = importlib.import_module(module_name)
        before = getattr(module, name)
        real = getattr(before, "spied_real", before)  # a spy of a spy spies the real call

        def spy(*a, _real=real, _name=name, **kw):
            out = _real(*a, **kw)
            ran = out is not None
            calls.named.append((_name, ran))
            if ran or _name not in goes_on:
                calls.append(ran)
            return out

        spy.spied_real = real
        monkeypatch.setattr(module, name, spy)
        calls.spies.append((module, name, before))
    return calls


def spied_inverse(monkeypatch: pytest.MonkeyPatch) -> Calls:
    """The spy of noc.inverse_dynamics' two compiled entries: the lean entry (one plain
    sample; its None is no verdict, the call then goes on to inverse_fast) and inverse_fast
    (a batch, or what the lean entry leaves)."""
    return spied(monkeypatch, LEAN, FAST, goes_on=("inverse_lean",))


def spied_noc(monkeypatch: pytest.MonkeyPatch) -> Calls:
    """The spy of ``method="noc"``'s two compiled entries (its lean entry, inverse_noc), as
    :func:`spied_inverse`."""
    return spied(monkeypatch, NOC_LEAN, NOC, goes_on=("inverse_noc_lean",))


def spied_forward(monkeypatch: pytest.MonkeyPatch) -> Calls:
    """The spy of noc.forward_dynamics' two compiled entries (forward_lean, forward_fast)."""
    return spied(monkeypatch, FORWARD_LEAN, FORWARD, goes_on=("forward_lean",))


def spied_joint_space(monkeypatch: pytest.MonkeyPatch) -> Calls:
    """The spy of noc.joint_space_model's two compiled entries (the lean one, the batch one)."""
    return spied(monkeypatch, JOINT_SPACE_LEAN, JOINT_SPACE, goes_on=("joint_space_lean",))


def both(monkeypatch: pytest.MonkeyPatch, function: Callable, spy: str | Callable,
         *args, named: list[tuple[str, bool]] | None = None, **kw) -> tuple:
    """``function(*args, **kw)`` by the Python path and by the compiled path, which must not
    hand the call back: the spy (a name for :func:`spied`, or a function of ``monkeypatch``
    giving :class:`Calls`) records [True], or exactly ``named`` if given (``calls.named``).

    Returns (the Python result, the compiled result); the spied calls are put back after.
    """
    monkeypatch.setenv("NOC_KERNEL", "python")
    py = function(*args, **kw)
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    calls = spy(monkeypatch) if callable(spy) else spied(monkeypatch, spy)
    cc = function(*args, **kw)
    for module, name, before in calls.spies:
        monkeypatch.setattr(module, name, before)
    if named is None:
        assert calls == [True], "the compiled path handed the call back"
    else:
        assert calls.named == named, "the compiled path handed the call back"
    return py, cc


def both_of(function: Callable, spy: str | Callable, **fixed) -> Callable:
    """``both(monkeypatch, *args, **kw)``: :func:`both` of ``function(*args, **fixed, **kw)``
    with ``spy``, for a test file of one compiled call."""

    def both_(monkeypatch: pytest.MonkeyPatch, *args, **kw) -> tuple:
        return both(monkeypatch, function, spy, *args, **fixed, **kw)

    return both_


#: tau_a of noc.inverse_dynamics by both paths; the compiled one by the lean entry or
#: inverse_fast, without a hand back (:func:`spied_inverse`)
inverse_both = both_of(noc.inverse_dynamics, spied_inverse)


def agrees(both: Callable, monkeypatch: pytest.MonkeyPatch, chain, sample: tuple,
           guessed: bool) -> None:
    """``both(monkeypatch, chain, *sample)`` (qa, dqa, ddqa: one sample or a motion), from qa
    alone or, ``guessed``, from ``q_guess=chain.q_reference``: results of shape (na,) or
    (N, na), the compiled one the Python one to 1e-10 relative."""
    qa = sample[0]
    kw = {"q_guess": chain.q_reference} if guessed else {}
    py, cc = both(monkeypatch, chain, *sample, **kw)
    assert py.shape == cc.shape == ((chain.na,) if np.ndim(qa) == 1 else (len(qa), chain.na))
    assert close(py, cc), np.abs(py - cc).max()


def judged_by_constraint_dynamics(monkeypatch: pytest.MonkeyPatch, chain, sample: tuple
                                  ) -> tuple:
    """The independent route: tau_a of noc.inverse_dynamics of ``sample`` (qa, dqa, ddqa) on
    the compiled path, and noc.check_constraint_dynamics of those forces (Pinocchio's
    constraintDynamics, its state by the Python path). Returns (tau_a, the check);
    NOC_KERNEL is left at python."""
    qa, dqa, ddqa = sample
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    tau = noc.inverse_dynamics(chain, qa, dqa, ddqa)
    monkeypatch.setenv("NOC_KERNEL", "python")  # the check's own state by the other path
    return tau, noc.check_constraint_dynamics(chain, qa, dqa, ddqa, tau_a=tau)


# ------------------------------------------------------------------ planted faults


class Off:
    """A real kernel whose results of the calls named ``prefix*`` are off by 1e-9 relative."""

    def __init__(self, real, prefix: str):
        object.__setattr__(self, "_real", real)
        object.__setattr__(self, "_prefix", prefix)

    def __getattr__(self, name):
        attr = getattr(self._real, name)
        if not name.startswith(self._prefix):
            return attr
        return lambda *a: np.asarray(attr(*a)) * (1.0 + 1e-9)

    def __setattr__(self, name, value):  # literal, threads: on the real kernel
        setattr(self._real, name, value)


def planted_off_is_caught(monkeypatch: pytest.MonkeyPatch, chain, kernel_of: Callable,
                          prefix: str, *calls: Callable, match: str, afresh: bool = True
                          ) -> None:
    """NOC_KERNEL=compare (the suite's mode) raises on a kernel 1e-9 off, and passes the real.

    ``calls[0]()`` runs on the real kernel (built afresh unless ``afresh`` is False: then the
    one the chain keeps), and they agree; then ``kernel_of(module, chain)``, planted on the
    chain with its ``prefix*`` results 1e-9 off (:class:`Off`), makes every call raise
    KernelMismatch (``match``); the Python path then gives the first result again, exactly.
    """
    module = loader._load()[0]
    monkeypatch.setenv("NOC_KERNEL", "compare")
    if afresh:
        monkeypatch.delitem(chain.__dict__, "_compiled_kernel", raising=False)
    good = calls[0]()  # the real kernel agrees
    real = kernel_of(module, chain)
    monkeypatch.setitem(chain.__dict__, "_compiled_kernel", (chain.model, Off(real, prefix)))
    for call in calls:
        with pytest.raises(noc.KernelMismatch, match=match):
            call()
    monkeypatch.setenv("NOC_KERNEL", "python")
    assert np.array_equal(calls[0](), good)


def a_heavier_kernel_differs(monkeypatch: pytest.MonkeyPatch, chain, kernel_of: Callable,
                             sample: tuple) -> None:
    """The comparison can fail: a kernel built by ``kernel_of(module, ...)`` on
    :func:`heavier` (every mass 0.1 % off) and planted on the chain gives forces of ``sample``
    (qa, dqa, ddqa) off the Python path's by more than 1e-6 relative. NOC_KERNEL is left at
    compiled, the planted kernel kept for the rest of the test."""
    module = loader._load()[0]
    monkeypatch.setenv("NOC_KERNEL", "python")
    py = noc.inverse_dynamics(chain, *sample)
    kernel = kernel_of(module, heavier(chain))
    monkeypatch.setitem(chain.__dict__, "_compiled_kernel", (chain.model, kernel))
    monkeypatch.setenv("NOC_KERNEL", "compiled")
    cc = noc.inverse_dynamics(chain, *sample)
    assert not close(py, cc, 1e-6)


def heavier(chain: noc.ClosedChain, factor: float = 1.001) -> noc.ClosedChain:
    """A copy of ``chain`` on a copy of its model with every mass times ``factor``, and no
    kernel kept: the chain to build a planted wrong kernel on (the chain's own is untouched)."""
    wrong = chain.model.copy()
    for i in range(1, wrong.njoints):
        inertia = wrong.inertias[i]
        inertia.mass *= factor
        wrong.inertias[i] = inertia
    planted = chain.__class__.__new__(chain.__class__)
    planted.__dict__.update(chain.__dict__)
    planted.__dict__["model"] = wrong
    planted.__dict__.pop("_compiled_kernel", None)
    return planted
