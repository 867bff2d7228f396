"""Newton's method on the passive coordinates: the corrector of the one completion routine.

:class:`NewtonSteps` gives :class:`noc.ClosedChain` its :meth:`~NewtonSteps.newton`: from a
start near a closed configuration (the prediction of :mod:`noc.model.tracking`), least-squares
steps on the passive coordinates through ``pin.integrate``, each from one Pinocchio pass of
the closure residual and Jacobian (:meth:`noc.model.equations.ClosureEquations._evaluate`).
With idle coordinates (:mod:`noc.model.idle`) Phi_u has ni null directions and every step is
the minimum-norm one (the pseudo-inverse truncated at rank nu - ni): it has no component along
the idle directions, so the completion does not drift the idle coordinates.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .._linalg import least_squares, minimum_norm
from ..errors import NotConverged
from ..validation import as_vector

__all__ = ["NewtonSteps"]

#: Residual below which a converged Newton iterate is not polished further [m, rad].
_POLISHED = 1e-15


class NewtonSteps:
    """Newton's method for a chain (mixed into :class:`noc.ClosedChain`, which has the rest)."""

    def _step(self, A: np.ndarray, r: np.ndarray) -> np.ndarray:
        """The least-squares x of A x = r; minimum-norm at rank nu - ni with idle joints."""
        analysis = getattr(self, "_idle", None)
        if analysis is None or not analysis.idle:
            return least_squares(A, r)
        return minimum_norm(A, r, A.shape[1] - len(analysis.idle))

    def newton(self, qa: np.ndarray, q0: np.ndarray) -> np.ndarray:
        """Close the loops by Newton's method on the passive coordinates, from q0.

        Steps dv (nv,) go through ``pin.integrate`` in the tangent space of the passive joints;
        each is the least-squares step (minimum-norm, so a singular iterate does not stop it),
        and a step that does not reduce the residual is halved (up to 10 times). The residual
        and Phi come from one Pinocchio pass per iterate. A q0 (nq,) that already closes the
        loops to ``chain.tol`` is returned as it is (normalized, with ``qa`` put in). q0 is
        normalized first (``pin.normalize``).

        Raises:
            ShapeError: q0 is not of shape (nq,), not finite, or has a zero quaternion.
            NotConverged: the residual is still above ``chain.tol`` after ``max_iter`` steps.
        """
        qa = as_vector(qa, self.na, "qa")  # type: ignore[attr-defined]
        return self._newton(qa, as_vector(q0, self.nq, "q_guess"))[0]

    def _newton(self, qa: np.ndarray, q0: np.ndarray, data: pin.Data | None = None,
                owned: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Newton from a finite q0 (nq,): q and the local r, Phi of :meth:`_evaluate` at q.

        The anchors' datas and ``data`` hold the pass at the returned q. With ``owned``, q0
        is a fresh normalized array of the caller's (``pin.integrate``'s), used in place.
        """
        q = q0 if owned else self._normalized(q0, "q_guess")
        q[self.idx_qa] = qa
        if self.nc == 0:
            return q, np.zeros(0), np.zeros((0, self.nv))
        model, idx_u, tol = self.model, self.idx_u, self.tol
        r, P = self._evaluate(q, data)
        norm = math.sqrt(float(r @ r))
        steps = 0
        dv = np.zeros(self.nv)
        while norm > tol:
            if steps >= self.max_iter:
                raise NotConverged(norm, self.max_iter, q, tol)
            dv[idx_u] = -self._step(P[:, idx_u], r)
            step = 1.0
            for _ in range(10):
                q_new = pin.integrate(model, q, dv if step == 1.0 else step * dv)
                r_new, P_new = self._evaluate(q_new, data)
                norm_new = math.sqrt(float(r_new @ r_new))
                if norm_new < norm or norm_new <= tol:
                    break
                step *= 0.5
            else:
                raise NotConverged(norm, steps + 1, q, tol)
            q, r, P, norm = q_new, r_new, P_new, norm_new
            steps += 1
        if steps and norm > _POLISHED:
            # converged from afar but not to round-off: one more step, kept if it helps
            dv[idx_u] = -self._step(P[:, idx_u], r)
            q_new = pin.integrate(model, q, dv)
            r_new, P_new = self._evaluate(q_new, data)
            if math.sqrt(float(r_new @ r_new)) < norm:
                q, r, P = q_new, r_new, P_new
            else:
                r, P = self._evaluate(q, data)  # leave the pass at the returned q
        return q, r, P
