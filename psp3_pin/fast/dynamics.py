"""A compiled fast path for the 3-PSP's dynamics: control loops and long trajectories.

:class:`FastDynamics` computes exactly what ``noc.inverse_dynamics`` and
``noc.forward_dynamics`` compute on any cut of the 3-PSP (all cuts give the same forces), in
compiled code (numba, :mod:`psp3_pin.fast._dynamics` and :mod:`psp3_pin.fast._pose`): the
closed-form direct kinematics, the velocity and acceleration solves, and the natural orthogonal
complement restricted to the bodies that carry mass (the three sliders and the platform). One
sample costs a few microseconds, most
of it the Python call; a batch is one compiled loop with no per-sample Python objects and
memory linear in N (inputs and outputs only).

Scope: no friction (use :func:`noc.inverse_dynamics` with ``friction=``). Gravity, masses and
the platform inertia come from :class:`~psp3_pin.model.params.Psp3Params`. The tests check it
against the paper's literal form and Pinocchio's constrained dynamics at 1e-12.

The first use compiles the kernels (several seconds; numba caches them on disk when it can).
A :class:`FastDynamics` keeps one work buffer: use one object per thread. Batches of at least
:data:`PARALLEL_MIN` samples are spread over all cores (numba threads).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from noc.errors import ShapeError
from noc.validation import as_batch, same_batch

from .. import kinematics as kin
from ..errors import InvalidParameter, SingularConfiguration, WorkspaceError
from ..model import Psp3Params
from . import layout as L
from .layout import buffers, pack

__all__ = ["PARALLEL_MIN", "FastDynamics", "Psp3Like"]


class Psp3Like(Protocol):
    """A robot that carries its parameters (:class:`psp3_pin.Psp3` is one)."""

    params: Psp3Params

_F64 = np.dtype(np.float64)

#: Batches at least this long run on all cores.
PARALLEL_MIN = 4096


def _is_vec3(x: object) -> bool:
    return (type(x) is np.ndarray and x.shape == (3,) and x.dtype is _F64  # noqa: E721
            and x.flags.c_contiguous)


class FastDynamics:
    """Compiled inverse and forward dynamics of the 3-PSP for one parameter set.

    Args:
        params: the robot's parameters, a :class:`~psp3_pin.model.params.Psp3Params`; or a
            :class:`~psp3_pin.Psp3` robot (its parameters); or ``None`` for the seed
            robot (the paper's parameters).

    Raises:
        InvalidParameter: ``params`` is anything else (e.g. ``0`` or ``[]``).

    Example:
        >>> import numpy as np
        >>> from psp3_pin.trajectories import aggressive
        >>> traj = aggressive().sample(5)           # a, da, dda: (5, 3) [m, m/s, m/s^2]
        >>> fast = FastDynamics()
        >>> tau = fast.inverse(traj.a, traj.da, traj.dda)      # (3,) or (N, 3) [N]
        >>> dda = fast.forward(traj.a, traj.da, tau)           # (3,) or (N, 3) [m/s^2]
        >>> bool(np.allclose(dda, traj.dda, rtol=1e-9, atol=1e-9))
        True
    """

    def __init__(self, params: Psp3Params | Psp3Like | None = None):
        if params is None:
            params = Psp3Params()
        elif isinstance(getattr(params, "params", None), Psp3Params):  # a psp3_pin.Psp3
            params = params.params
        elif not isinstance(params, Psp3Params):
            raise InvalidParameter("params", params, "expected a Psp3Params, a Psp3 robot, or "
                                   f"None for the seed robot; got {type(params).__name__}")
        from .kernels import load  # numba compiles (or loads its cache) on the first use

        self.params = params
        self._k = load("_dynamics")
        self._par = pack(params)
        self._w, self._piv = buffers()
        self._d = None  # the derivative kernels and their buffers, loaded on first use

    # ------------------------------------------------------------------ errors

    def _raise(self, status: int, a: np.ndarray, sample: int | None, names: str):
        if status == L.NONFINITE:
            raise ShapeError(names, "finite, of magnitudes for which the results stay finite",
                             "NaN, inf or an overflow", row=sample)
        if status in (L.NO_ISOGONIC, L.FLIPPED, L.CLOSURE, L.LIMITS):
            try:  # the reference implementation words the reason precisely
                kin.direct_kinematics(self.params, a)
            except WorkspaceError as exc:
                raise WorkspaceError(exc.reason, sample, exc.value) from None
            raise WorkspaceError("outside the workspace", sample, a)  # pragma: no cover
        if status == L.SINGULAR:
            ratio = float(self._w[L.W_T + 12])
            raise SingularConfiguration(a, 1.0 / ratio if ratio > 0 else float("inf"),
                                        1.0 / L.PIVOT_RATIO, what="the rate system of the closure")
        raise WorkspaceError(f"unexpected status {status}", sample, a)  # pragma: no cover

    def _check_status(self, status: np.ndarray, A: np.ndarray, names: str) -> None:
        bad = np.flatnonzero(status)
        if bad.size:
            k = int(bad[0])
            if status[k] == L.SINGULAR:  # recompute that sample for its pivot ratio
                self._k.inverse_one(self._par, A[k], np.zeros(3), np.zeros(3), np.empty(3),
                                    self._w, self._piv)
            self._raise(int(status[k]), A[k], k, names)

    def _batches(self, named: dict[str, object]) -> tuple[list[np.ndarray], bool]:
        batches = [as_batch(v, 3, n) for n, v in named.items()]
        _, single = same_batch(batches, list(named))
        return [np.ascontiguousarray(b, dtype=float) for b, _ in batches], single

    def _run(self, one, batch, parallel, names: tuple[str, str, str], x: object, y: object,
             z: object) -> np.ndarray:
        """Call a kernel on one sample (the control-loop path) or on a batch."""
        label = ", ".join(names)
        if _is_vec3(x) and _is_vec3(y) and _is_vec3(z):
            out = np.empty(3)
            st = one(self._par, x, y, z, out, self._w, self._piv)
            if st:
                self._raise(st, x, None, label)
            return out
        (X, Y, Z), single = self._batches(dict(zip(names, (x, y, z), strict=True)))
        out = np.empty_like(X)
        if X.shape[0] >= PARALLEL_MIN:
            status = np.zeros(X.shape[0], dtype=np.int64)
            parallel(self._par, X, Y, Z, out, status)
            self._check_status(status, X, label)
            return out
        bad = batch(self._par, X, Y, Z, out, self._w, self._piv)
        if bad >= 0:
            self._raise(int(self._w[L.NWORK - 1]), X[bad], None if single else int(bad),
                        label)
        return out[0] if single else out

    # ------------------------------------------------------------------ public

    def inverse(self, a: object, da: object, dda: object) -> np.ndarray:
        """Actuator forces: slider force along +z per leg, (3,) or (N, 3) [N].

        Args:
            a: actuated positions, (3,) or (N, 3) [m].
            da: actuated velocities [m/s], same shape.
            dda: actuated accelerations [m/s^2], same shape.

        Raises:
            ShapeError: wrong shapes, mismatched batches, NaN, inf, or an overflow (names the
                row).
            WorkspaceError: a sample is outside the workspace or its joint limits (names it).
            SingularConfiguration: the rate system is singular at a sample.
        """
        k = self._k
        return self._run(k.inverse_one, k.inverse_batch, k.inverse_batch_parallel,
                         ("a", "da", "dda"), a, da, dda)

    def forward(self, a: object, da: object, tau: object) -> np.ndarray:
        """Actuator accelerations under actuator forces (eq. 33), (3,) or (N, 3) [m/s^2].

        Args:
            a: actuated positions, (3,) or (N, 3) [m].
            da: actuated velocities [m/s], same shape.
            tau: slider forces along +z [N], same shape.

        Raises:
            ShapeError, WorkspaceError, SingularConfiguration: as :meth:`inverse`.
        """
        k = self._k
        return self._run(k.forward_one, k.forward_batch, k.forward_batch_parallel,
                         ("a", "da", "tau"), a, da, tau)

    def inverse_derivatives(self, a: object, da: object, dda: object
                            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact derivatives of :meth:`inverse`, compiled: ``(dtau_da, dtau_dda, dtau_ddda)``.

        Entry ``[i, j]`` of each is d tau_i / d x_j, with x the positions a [m], the velocities
        da [m/s] or the accelerations dda [m/s^2]: units N/m, N s/m and N s^2/m (= kg; the
        last is the joint-space inertia I of eq. 33). Computed by the complex step through
        the same kernels as the forces in a; in closed form (I) and by the exact central
        difference of the quadratic velocity terms in da (:mod:`psp3_pin.fast._derivatives`):
        exact to rounding.

        Args:
            a, da, dda: as :meth:`inverse`, (3,) or (N, 3).

        Returns:
            three arrays of shape (3, 3), or (N, 3, 3) for a batch.

        Raises:
            ShapeError, WorkspaceError, SingularConfiguration: as :meth:`inverse` (the same
            errors for the same input).
        """
        if self._d is None:
            from .kernels import load

            pars = np.stack([self._par, self._par])
            pars[1, L.G0:L.G0 + 3] = 0.0  # the velocity terms without gravity
            self._d = (load("_derivatives"), pars, np.zeros(18, dtype=np.int64),
                       np.zeros(L.NWORK + 12, dtype=complex), np.zeros((10, 3)))
        k, pars, ipiv, wz, rs = self._d
        names = ("a", "da", "dda")
        if _is_vec3(a) and _is_vec3(da) and _is_vec3(dda):
            out = np.empty((3, 3, 3))
            st = k.derivatives_one(pars, a, da, dda, out, self._w, ipiv, wz, rs)
            if st:
                self._raise(st, a, None, ", ".join(names))
            return out[0], out[1], out[2]
        (X, Y, Z), single = self._batches(dict(zip(names, (a, da, dda), strict=True)))
        out = np.empty((X.shape[0], 3, 3, 3))
        bad = k.derivatives_batch(pars, X, Y, Z, out, self._w, ipiv, wz, rs)
        if bad >= 0:
            self._raise(int(self._w[L.NWORK - 1]), X[bad], None if single else int(bad),
                        ", ".join(names))
        if single:
            return out[0, 0], out[0, 1], out[0, 2]
        return out[:, 0], out[:, 1], out[:, 2]

    def __repr__(self) -> str:
        return f"FastDynamics({self.params!r})"
