"""The errors of the noc layer.

Every error that ``noc`` raises derives from :class:`NocError`. Each subclass also derives from
the built-in exception that fits it (``ValueError``, ``LookupError``, ``RuntimeError``), keeps the
offending values as attributes and says in its message what is valid.
"""

from __future__ import annotations

import difflib
import reprlib
from collections.abc import Sequence

import numpy as np

__all__ = [
    "INTERNAL_FRAME_PREFIX",
    "MAX_MESSAGE",
    "MAX_SHOWN",
    "InvalidChain",
    "InvalidFile",
    "KernelMismatch",
    "KernelUnavailable",
    "KernelWarning",
    "MobilityError",
    "ModeChange",
    "NearSingularity",
    "NocError",
    "NotConverged",
    "ShapeError",
    "SimulationError",
    "SingularConfiguration",
    "UnknownName",
    "at_sample",
    "bounded",
    "one_line",
    "shown",
]

#: The most characters of one value (a name, a number as written, a YAML item) shown in a
#: message; a longer one is cut in the middle (:func:`shown`).
MAX_SHOWN = 80

#: The most characters of an error message as a command line prints it (:func:`one_line`).
MAX_MESSAGE = 2000

#: The prefix of the frames that :class:`noc.ClosedChain` adds to its model (one at the centre
#: of mass of each body); they are never offered as names to choose.
INTERNAL_FRAME_PREFIX = "noc_com_"

_LISTED = 20  # the most names an error lists

_REPR = reprlib.Repr()  # attributes, not keywords: Python 3.11's Repr() takes none
_REPR.maxlevel, _REPR.maxstring, _REPR.maxlong, _REPR.maxother = 3, MAX_SHOWN, 40, MAX_SHOWN
_REPR.maxtuple = _REPR.maxlist = _REPR.maxarray = _REPR.maxdict = _REPR.maxset = 6
_REPR.maxfrozenset = _REPR.maxdeque = 6


def _cut(text: str, limit: int) -> str:
    """``text`` cut in the middle to at most ``limit`` characters, saying how much."""
    if len(text) <= limit:
        return text
    keep = max((limit - 34) // 2, 1)  # the marker takes at most 34 characters
    return f"{text[:keep]}...[{len(text) - 2 * keep} characters]...{text[-keep:]}"


def shown(value: object, limit: int = MAX_SHOWN) -> str:
    """``repr(value)`` bounded for a message: at most ``limit`` characters.

    Containers show their first items and nesting levels only (:mod:`reprlib`), strings and
    other values are cut in the middle, saying how many characters were left out, so that a
    value from a hostile file (a megabyte string, a deeply nested list) never makes a message
    long. Use it for every value from user input that a message shows.

    >>> shown("crank")
    "'crank'"
    >>> len(shown("x" * 10**6)) <= 80
    True
    >>> shown([[[[1]]]])
    '[[[[...]]]]'
    """
    try:
        text = _REPR.repr(value)
    except Exception:  # noqa: BLE001 (a hostile __repr__: show the type only)
        text = f"<{type(value).__name__}>"
    return _cut(text, limit)


def bounded(text: object, limit: int = MAX_SHOWN) -> str:
    """``str(text)`` cut in the middle to at most ``limit`` characters (a name in a message).

    >>> bounded("tip2")
    'tip2'
    >>> len(bounded("n" * 10**6)) <= 80
    True
    """
    return _cut(str(text), limit)


def one_line(text: str, limit: int = MAX_MESSAGE) -> str:
    r"""An error message as one line of at most ``limit`` characters.

    Runs of white space (new lines included) become one space, and a longer text is cut in
    the middle. The command lines print every error through it.

    >>> one_line("a\n   b")
    'a b'
    >>> len(one_line("y" * 10**6)) <= 2000
    True
    """
    return _cut(" ".join(str(text).split()), limit)


class NocError(Exception):
    """Base class of every error raised by ``noc``.

    Attributes:
        sample: the index of the sample of a batch at which the error arose, or ``None``
            (a single input, or not known). The batch functions of ``noc`` set it, and then
            start the message with ``sample <k>:``.
    """

    sample: int | None = None


def at_sample(exc: NocError, sample: int | None) -> NocError:
    """``exc`` marked as raised at batch sample ``sample`` (no change if ``None`` or set).

    Sets ``exc.sample`` (and a :class:`ShapeError`'s ``row``) and starts its message with
    ``sample <k>:``; returns ``exc`` for ``raise``.
    """
    if sample is None or getattr(exc, "sample", None) is not None:
        return exc
    exc.sample = sample
    if isinstance(exc, ShapeError) and exc.row is None:
        exc.row = sample
    if exc.args and isinstance(exc.args[0], str):
        exc.args = (f"sample {sample}: {exc.args[0]}", *exc.args[1:])
    return exc


class ShapeError(NocError, ValueError):
    """An array argument has the wrong shape, dtype, or non-finite entries.

    Attributes:
        name: the argument's name.
        expected: a description of what is valid, e.g. ``"(3,) or (N, 3)"``.
        got: the shape (or value) received.
        row: the index of the first offending sample in a batch, or ``None``.
    """

    def __init__(self, name: str, expected: str, got: object, row: int | None = None,
                 detail: str = ""):
        self.name, self.expected, self.got, self.row = name, expected, got, row
        self.sample = row
        where = f" (sample {row})" if row is not None else ""
        extra = f": {detail}" if detail else ""
        super().__init__(f"{name}{where} must be {expected}; got {got}{extra}")


class UnknownName(NocError, LookupError):
    """A joint or frame name is not in the model.

    Attributes:
        name: the name asked for.
        kind: ``"joint"`` or ``"frame"``.
        valid: the names that exist.
    """

    def __init__(self, name: str, kind: str, valid: Sequence[str]):
        self.name, self.kind = name, kind
        # the frames noc adds to a chain's model are not names a user can choose
        self.valid = [str(v) for v in dict.fromkeys(valid)
                      if not (kind == "frame" and str(v).startswith(INTERNAL_FRAME_PREFIX))]
        near = difflib.get_close_matches(str(name), self.valid, n=5, cutoff=0.6)
        listed = near or self.valid[:_LISTED]
        more = 0 if near else len(self.valid) - len(listed)
        names = ", ".join(_cut(v, MAX_SHOWN) for v in listed) + (f" and {more} more"
                                                                  if more > 0 else "")
        what = f"the closest {kind} names" if near else f"valid {kind} names"
        super().__init__(f'"{_cut(str(name), MAX_SHOWN)}" is not a {kind} name of the model; '
                         f"{what}: {names}")

    def __str__(self) -> str:  # LookupError's str() would add quotes around the message
        return self.args[0]


class InvalidChain(NocError, ValueError):
    """The closed chain as described cannot work (bad actuated set, closure kinds, counts)."""


class MobilityError(InvalidChain):
    """The actuated joints do not determine the chain's motion.

    The degrees of freedom are ``dof = nv - rank(Phi)`` at a configuration that closes the
    loops (the reference pose, or the first state; see :class:`noc.ClosedChain`). The chain is
    refused when some motion that the closures leave free with every actuated joint locked is
    not an *idle* spin (:mod:`noc.model.idle`): it is underactuated, the actuators do not
    determine its motion. Idle spins and redundant actuation (more actuated joints than the
    motions they drive) are accepted.

    Attributes:
        dof: the degrees of freedom counted (a lower bound if ``exact`` is False).
        rank: the rank of Phi used (an upper bound if ``exact`` is False).
        nv: the size of the tangent space.
        actuated: the actuated joint names.
        q: the configuration at which it was counted (nq,), or None (counted without one).
        exact: whether the count is from the rank of Phi at a closed configuration (True) or a
            bound from the number of closure rows (False).
        idle: the number of idle coordinates found (spins left free, accepted).
        reason: what the free motion that is not idle moves ("" if not analysed).
    """

    def __init__(self, dof: int, rank: int, nv: int, actuated: Sequence[str],
                 q: np.ndarray | None = None, exact: bool = True, where: str = "",
                 reason: str = "", idle: int = 0, missing: int | None = None):
        self.dof, self.rank, self.nv, self.exact = int(dof), int(rank), int(nv), bool(exact)
        self.actuated = list(actuated)
        self.q = None if q is None else np.array(q, dtype=float, copy=True)
        self.idle, self.reason = int(idle), str(reason)
        na = len(self.actuated)
        count = (f"{self.dof} degrees of freedom (nv {self.nv} - rank {self.rank} of Phi"
                 f"{' ' + where if where else ''})" if exact else
                 f"at least {self.dof} degrees of freedom (nv {self.nv} - {self.rank} closure "
                 "rows)")
        more = self.dof - self.idle - na if missing is None else int(missing)
        if self.dof > na or reason:
            idle_note = f", {self.idle} of them idle spins" if self.idle else ""
            what = (f"underactuated: the chain has {count}{idle_note} but {na} actuated joints "
                    f"({', '.join(self.actuated)}), so the actuators do not determine its "
                    f"motion{': ' + reason if reason else ''}; actuate {max(more, 1)} more "
                    "joint(s) or add closures")
        else:
            what = (f"redundantly actuated: the chain has {count} but {na} actuated joints "
                    f"({', '.join(self.actuated)}); actuate only {self.dof} of them, or remove "
                    "a closure")
        if exact and self.q is not None:
            what += ("; if this configuration is a singularity of the mechanism, give the "
                     "chain a q_reference that closes the loops at a regular pose")
        super().__init__(what)


class InconsistentActuation(NocError, ValueError):
    """Redundant actuation: the given actuated motion does not keep the closures.

    With more actuated joints than the motions they drive (:attr:`noc.ClosedChain.internal_forces`
    > 0), qa, dqa and ddqa must agree with the closures; the completion drives the chain by
    some of them and compares the others.

    Attributes:
        what: ``"qa"``, ``"dqa"`` or ``"ddqa"``.
        gap: the largest disagreement [m or rad, per s, per s^2].
        joint: the actuated joint that disagrees most.
    """

    def __init__(self, what: str, gap: float, joint: str, tol: float):
        self.what, self.gap, self.joint, self.tol = what, float(gap), joint, float(tol)
        super().__init__(
            f"the redundantly actuated {what} do not keep the closures: {joint} is off by "
            f"{self.gap:.3g} (more than {self.tol:.1g}); give {what} that satisfy the "
            "closures (e.g. from noc.assemble or a motion of the driven joints)")


class SingularConfiguration(NocError, ValueError):
    """The dependent velocities are not determined by the independent ones here.

    Raised when the passive-joint block ``Phi_u`` of the constraint Jacobian is (nearly) rank
    deficient: the chain is at or near a singularity, so ``L`` (eq. 11) does not exist.

    Attributes:
        q: the configuration, shape (nq,).
        condition_number: the condition number of ``Phi_u`` (``inf`` if exactly singular).
        threshold: the largest condition number accepted.
    """

    def __init__(self, q: np.ndarray, condition_number: float, threshold: float,
                 what: str = "Phi_u"):
        self.q = np.array(q, dtype=float, copy=True)
        self.condition_number = float(condition_number)
        self.threshold = float(threshold)
        super().__init__(
            f"singular configuration: the condition number of {what} is "
            f"{self.condition_number:.3g}, above the threshold {self.threshold:.3g}; move away "
            f"from the singularity, or choose other actuated joints (q = {np.round(self.q, 6)})")


class NotConverged(NocError, RuntimeError):
    """Newton's method did not close the loops.

    Attributes:
        residual: the norm of the closure residual at the last iterate [m, rad].
        iterations: the number of iterations done.
        q: the last iterate, shape (nq,).
        reason: why, where the caller knows it (the completion: the motion reaches a limit
            of the workspace), else ``None`` (the message then says what may be wrong).
    """

    def __init__(self, residual: float, iterations: int, q: np.ndarray, tol: float,
                 reason: str | None = None):
        self.residual, self.iterations, self.tol = float(residual), int(iterations), float(tol)
        self.q = np.array(q, dtype=float, copy=True)
        self.reason = reason
        advice = reason or ("the actuated coordinates may be outside the workspace, or give a "
                            "q_guess closer to the assembly you want")
        super().__init__(
            f"the loop closures did not converge: residual {self.residual:.3g} after "
            f"{self.iterations} iterations (tolerance {self.tol:.1g}); {advice}")


def _mode(sign: int) -> str:
    return {1: "+", -1: "-"}.get(int(sign), "0")


class ModeChange(NocError, RuntimeError):
    """The assembly mode would change between two samples of a motion: never done silently.

    Raised by the completion (:mod:`noc.model.tracking`) when a step from one sample to the
    next, halved down to its smallest fraction, still changes the sign of det Phi_u (a
    crossing of a parallel, type-II, singularity) or still makes the passive coordinates jump
    more than the motion explains.

    Attributes:
        kind: ``"sign"`` (det Phi_u changes sign), ``"jump"``, or ``"leaves"`` (the loops
            cannot be closed on the way, though they can at the end).
        q_before: the last configuration reached in the mode kept, (nq,).
        q_after: the configuration the step led to, in the other mode, (nq,).
        mode_before: the signature (sign of det Phi_u, +1 or -1) of the mode kept.
        mode_after: the signature on the other side.
        condition_number: the 2-norm condition number of Phi_u at ``q_before``.
        jump: the jump of the passive coordinates [m, rad] (nan for a sign change).
        sample: the sample index (set by the batch functions), or ``None``.
        t: the time of that sample [s] where the caller knows it (the command line sets it
            and names it with the file's line), else ``None``.
    """

    t: float | None = None

    def __init__(self, kind: str, q_before: np.ndarray, q_after: np.ndarray, mode_before: int,
                 mode_after: int, condition_number: float, jump: float = float("nan")):
        self.kind = str(kind)
        self.q_before = np.array(q_before, dtype=float, copy=True)
        self.q_after = np.array(q_after, dtype=float, copy=True)
        self.mode_before, self.mode_after = int(mode_before), int(mode_after)
        self.condition_number, self.jump = float(condition_number), float(jump)
        modes = f"from mode {_mode(mode_before)} to mode {_mode(mode_after)}"
        if self.kind == "sign":
            what = (f"the motion crosses a parallel (type-II) singularity, {modes} (det Phi_u "
                    "changes sign)")
        elif self.kind == "leaves":
            what = ("the straight path in the actuated coordinates between the two samples "
                    f"leaves the workspace ({modes}, reached by damped least squares)")
        else:
            what = (f"the passive coordinates jump by {self.jump:.3g} [m, rad] between two "
                    f"samples, more than the motion explains ({modes})")
        super().__init__(
            f"assembly mode change: {what}; condition number of Phi_u {self.condition_number:.3g}"
            f"; keep the motion away from the singularity or sample it more finely, or give a "
            f"q_guess in the mode wanted")


class NearSingularity(UserWarning):
    """Samples of a motion lie near a parallel singularity (one warning names them all).

    Attributes:
        samples: the sample indices whose condition number of Phi_u exceeds the threshold.
        condition_numbers: those condition numbers (estimates, as :class:`noc.State` has them).
        threshold: the threshold (:data:`noc.model.tracking.NEAR_SINGULAR`).
    """

    def __init__(self, samples: Sequence[int], condition_numbers: Sequence[float],
                 threshold: float):
        self.samples = [int(k) for k in samples]
        self.condition_numbers = [float(c) for c in condition_numbers]
        self.threshold = float(threshold)
        shown_ = ", ".join(str(k) for k in self.samples[:_LISTED])
        more = f" and {len(self.samples) - _LISTED} more" if len(self.samples) > _LISTED else ""
        super().__init__(
            f"{len(self.samples)} sample(s) near a parallel singularity (condition number of "
            f"Phi_u above {self.threshold:.3g}, largest {max(self.condition_numbers):.3g}): "
            f"samples {shown_}{more}; the forces there are sensitive to errors")


class KernelUnavailable(NocError, ImportError):
    """NOC_KERNEL=compiled (or compare), and the compiled kernel ``noc._kernel`` does not load.

    The message names the cause (not built, or built against another ``pin``) and the fix;
    ``NOC_KERNEL=auto`` runs the Python path instead.
    """

    def __init__(self, cause: str, path: str = "compiled"):
        super().__init__(f"NOC_KERNEL={path} but the compiled kernel cannot run: {cause}; "
                         "or set NOC_KERNEL=auto to run the Python path")


class KernelMismatch(NocError, AssertionError):
    """NOC_KERNEL=compare, and the compiled and Python paths gave different numbers.

    The message names the call, the quantity, the largest difference and the tolerance
    (1e-10 relative to the largest entry of the results). It is a bug of noc: please
    report it with the chain; NOC_KERNEL=python runs the Python path meanwhile.
    """


class KernelWarning(UserWarning):
    """The compiled kernel ``noc._kernel`` cannot run; the Python path does (the message says why).

    Given once per process, by the first call that would use the kernel, under
    ``NOC_KERNEL=auto`` (the default).
    """


class InvalidFile(NocError, ValueError):
    """A model file cannot be read: missing, malformed, or with forbidden XML constructs.

    Attributes:
        path: the file (or ``"<string>"`` for text given directly).
        line: the line of the problem (1-based), or ``None``.
        column: its column (1-based), or ``None``.
        reason: what is wrong.
    """

    def __init__(self, path: str, reason: str, line: int | None = None,
                 column: int | None = None):
        # one line, bounded here, so that no file error is ever megabytes, whatever its parts
        self.path, self.reason = str(path), one_line(reason)
        self.line, self.column = line, column
        where = _cut(self.path, 4 * MAX_SHOWN)
        if line is not None:
            where += f":{line}" + (f":{column}" if column is not None else "")
        super().__init__(f"{where}: {self.reason}")


class SimulationError(NocError, RuntimeError):
    """The simulation could not continue: the state left the workspace or the solver failed.

    Attributes:
        t: the time at which it happened [s] (the last time the integrator tried).
        cause: the original error (e.g. :class:`~noc.errors.NotConverged`,
            :class:`~noc.errors.SingularConfiguration`, or a robot's workspace error), or
            ``None`` if the integrator itself gave up.
        t_reached: the last time the integrator accepted [s].
    """

    def __init__(self, message: str, t: float, cause: BaseException | None = None,
                 t_reached: float | None = None):
        self.t = float(t)
        self.cause = cause
        self.t_reached = float(t if t_reached is None else t_reached)
        super().__init__(message)
