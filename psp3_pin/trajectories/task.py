"""Task-space motions: laws of the independent coordinates (z, theta, phi) mapped to the joints.

:class:`TaskSpaceMotion` evaluates three :class:`~psp3_pin.trajectories.laws.ScalarLaw` objects
and maps them to the actuated heights by the closed-form inverse kinematics (the generalized
isogonic point of the triangle W_i = Q2^-1 V_i, :func:`psp3_pin.kinematics.inverse_kinematics`)
and to their velocities and accelerations by the loop closure differentiated once and twice
(the 9x9 systems of :func:`psp3_pin.kinematics.rates_from_task`), solved exactly.

Speed: samples are processed in chunks of :data:`CHUNK` by a compiled kernel
(:mod:`psp3_pin.fast._task`), which accepts a sample only when every check of
the reference code passes with a margin and the condition number of its rate system is
certified below :data:`~psp3_pin.kinematics.CONDITION_THRESHOLD` by a cheap bound. The other
samples (errors, borderline cases) are re-evaluated by the reference functions of
:mod:`psp3_pin.kinematics`, which give the documented errors. Memory: the output arrays plus a
working set bounded by the chunk size.

Units: SI (m, rad, s); a along z of the base frame {B}.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from noc.errors import ShapeError

from .. import kinematics as kin
from ..errors import InvalidParameter, WorkspaceError
from ..fast.layout import TASK_NWORK, pack_task
from ..model import Psp3Params
from .base import (
    Motion,
    Trajectory,
    _check_name,
    _first_not_increasing,
    _positive,
    _sample_count,
    as_times,
)
from .laws import QuinticScalar, ScalarLaw, Sine

__all__ = ["CHUNK", "TaskSpaceMotion"]

#: Samples per chunk of :meth:`TaskSpaceMotion.evaluate` (bounds its working memory).
CHUNK = 4096


def _kernel() -> object:
    """The compiled kernel module, imported on first use.

    numba is imported on first use only (its import costs about half a second, and motions in
    joint space never need it); this is not to dodge an import cycle.
    """
    from ..fast import kernels

    return kernels.load("_task")


def _law_code(law: ScalarLaw) -> tuple[int, tuple[float, float, float, float]] | None:
    """The kernel's code of a law (LAW_SINE = 0, LAW_QUINTIC = 1), or None for another law."""
    if type(law) is Sine:
        return 0, (law.offset, law.amplitude, law.omega, law.phase)
    if type(law) is QuinticScalar:
        return 1, (law.start, law.goal, law.duration, 0.0)
    return None


def _at_samples(err: Exception, idx: np.ndarray) -> Exception:
    """The error of the reference code on the samples ``idx`` as it is for the whole batch."""
    if isinstance(err, WorkspaceError) and err.sample is not None:
        return WorkspaceError(err.reason, int(idx[err.sample]), err.value)
    if isinstance(err, ShapeError) and err.row is not None:
        return ShapeError(err.name, err.expected, err.got, row=int(idx[err.row]))
    return err  # SingularConfiguration names no sample, only its configuration


@dataclass(frozen=True)
class TaskSpaceMotion(Motion):
    """Laws of the independent coordinates (z, theta, phi), mapped to the actuated joints.

    At each time the closed-form :func:`psp3_pin.kinematics.inverse_kinematics` gives the full
    pose (the parasitic x, y, lambda included) and so a; :func:`psp3_pin.kinematics.
    rates_from_task` gives da and dda from the exact rates and accelerations of the laws (the
    differentiated closure, solved exactly). Outside [0, duration] each law continues as it
    defines itself (:class:`Sine` continues, :class:`QuinticScalar` holds its end value).

    Attributes:
        params: the robot.
        z: law of the height of the platform centre P in {B} [m].
        theta: law of the rotation about x of {B} [rad].
        phi: law of the rotation about the rotated y axis [rad].
        duration: nominal length, > 0 [s].
        name: a label.
        check_limits: check the joint limits of ``params`` at every evaluated sample.

    Raises:
        InvalidParameter: ``params`` is not a Psp3Params, a law is not a :class:`ScalarLaw`,
            or ``duration <= 0``.
    """

    params: Psp3Params
    z: ScalarLaw
    theta: ScalarLaw
    phi: ScalarLaw
    duration: float = 2.0
    name: str = "task"
    check_limits: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.params, Psp3Params):
            raise InvalidParameter("params", self.params, "expected a Psp3Params")
        for name in ("z", "theta", "phi"):
            law = getattr(self, name)
            if not isinstance(law, ScalarLaw):
                raise InvalidParameter(name, law, "expected a ScalarLaw (Sine, QuinticScalar)")
        object.__setattr__(self, "duration", _positive("duration", self.duration))
        _check_name(self.name)

    def _compiled(self) -> tuple:
        """The kernel, its parameters, the laws' codes and work buffers (made once per motion).

        The laws' codes are ``None`` when a law is not exactly a :class:`Sine` or a
        :class:`QuinticScalar` (the kernel then takes the laws' values).
        """
        cache = self.__dict__.get("_kernel_cache")
        if cache is None:
            kern = _kernel()
            codes = [_law_code(law) for law in (self.z, self.theta, self.phi)]
            laws = None
            if all(code is not None for code in codes):
                laws = np.array([(c[0], *c[1]) for c in codes], dtype=float)
            work = (np.empty(TASK_NWORK), np.empty(9, dtype=np.int64))
            cache = (kern, pack_task(self.params), laws, work)
            object.__setattr__(self, "_kernel_cache", cache)
        return cache

    def __getstate__(self) -> dict:
        """The fields only: the kernel's cache (a module, work buffers) is rebuilt on use."""
        state = dict(self.__dict__)
        state.pop("_kernel_cache", None)
        return state

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at one time (compiled; for simulators).

        The same numbers as :meth:`evaluate` (the closed-form inverse kinematics and task
        rates, tested to 1e-12), computed by a compiled kernel; a sample the kernel refuses
        goes through :meth:`evaluate`, which raises the documented error.

        Args:
            t: the time [s].

        Returns:
            (a, da, dda), each of shape (3,) [m, m/s, m/s^2].
        """
        kern, par, laws, (work, piv) = self.__dict__.get("_kernel_cache") or self._compiled()
        tt = float(t)
        out = np.empty(9)
        if laws is not None:
            status = kern.state_at(par, laws, tt, self.check_limits, out, work, piv)
        else:
            v = np.empty(9)
            for j, law in enumerate((self.z, self.theta, self.phi)):
                v[j::3] = [float(np.asarray(val).reshape(-1)[0]) for val in law.evaluate(tt)]
            status = kern.state_of(par, v, self.check_limits, out, work, piv)
        if status:
            return super().state(tt)
        return out[0:3], out[3:6], out[6:9]

    def evaluate(self, t: float | np.ndarray) -> Trajectory:
        """The actuated trajectory at time(s) ``t``, with ``task`` filled.

        See :meth:`Motion.evaluate`.

        Raises:
            ShapeError: ``t`` is not a finite scalar or a strictly increasing (N,) array.
            WorkspaceError: the pose at a sample is outside the workspace or (with
                ``check_limits``) beyond a joint limit; the error names the sample.
            SingularConfiguration: the rate system is singular at a sample.
        """
        tt, _ = as_times(t)
        if tt.size > 1:
            k = _first_not_increasing(tt)
            if k is not None:
                raise ShapeError("t", "strictly increasing", f"t[{k}] <= t[{k - 1}]", row=k)
        if isinstance(t, np.ndarray) and np.may_share_memory(tt, t):
            tt = tt.copy()  # the trajectory keeps its own times
        return self._evaluate(tt)

    def sample(self, samples: int = 2001) -> Trajectory:
        """The motion on a uniform grid of ``samples`` times over [0, duration], both ends in.

        Raises:
            InvalidParameter: ``samples`` is not an integer >= 2.
            WorkspaceError, SingularConfiguration: as :meth:`evaluate`.
        """
        return self._evaluate(np.linspace(0.0, self.duration, _sample_count(samples)))

    def _evaluate(self, tt: np.ndarray) -> Trajectory:
        """:meth:`evaluate` at the valid times tt (N,), which the trajectory takes over."""
        n = tt.shape[0]
        kern, par, _, _ = self._compiled()
        a, da, dda, task = (np.empty((n, 3)) for _ in range(4))
        vals = np.empty((9, min(n, CHUNK)))
        status = np.empty(vals.shape[1], dtype=np.int8)
        refer, refer_vals = [], []
        for start in range(0, n, CHUNK):
            stop = min(start + CHUNK, n)
            m = stop - start
            for j, law in enumerate((self.z, self.theta, self.phi)):
                for d, value in enumerate(law.evaluate(tt[start:stop])):
                    if not (isinstance(value, np.ndarray) and value.shape == (m,)
                            and value.dtype == np.float64):
                        return self._reference(tt)  # a law of its own kind: no fast path
                    vals[j + 3 * d, :m] = value
            task[start:stop] = vals[0:3, :m].T
            kern.task_batch(par, vals[:, :m], self.check_limits, a[start:stop],
                            da[start:stop], dda[start:stop], status[:m])
            bad = np.flatnonzero(status[:m])
            if bad.size:
                refer.append(start + bad)
                refer_vals.append(vals[:, bad])
        if refer:
            idx = np.concatenate(refer)
            a[idx], da[idx], dda[idx] = self._reference_rows(np.concatenate(refer_vals, axis=1),
                                                             idx)
        return Trajectory._owned(tt, a, da, dda, self.name, task)

    def _reference_rows(self, vals: np.ndarray, idx: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """a, da, dda of the samples ``idx`` (law values ``vals`` (9, K)) by the reference code.

        Every sample the reference code refuses is among them (the kernel accepts a sample only
        when all its checks pass with a margin), so its first error is that of the whole batch
        once the sample index is mapped back.
        """
        try:
            pose = kin.inverse_kinematics(self.params, vals[0], vals[1], vals[2],
                                          check_limits=self.check_limits)
            rates = kin.rates_from_task(self.params, pose, *vals[3:9])
        except (WorkspaceError, ShapeError) as err:
            raise _at_samples(err, idx) from None
        return pose.a, rates.da, rates.dda

    def _reference(self, tt: np.ndarray) -> Trajectory:
        """The whole evaluation by the reference functions of :mod:`psp3_pin.kinematics`."""
        (z, dz, ddz), (th, dth, ddth), (ph, dph, ddph) = (
            law.evaluate(tt) for law in (self.z, self.theta, self.phi))
        pose = kin.inverse_kinematics(self.params, z, th, ph, check_limits=self.check_limits)
        rates = kin.rates_from_task(self.params, pose, dz, dth, dph, ddz, ddth, ddph)
        return Trajectory(tt, pose.a, rates.da, rates.dda, self.name,
                          task=np.stack([z, th, ph], axis=1))
