"""The independent checks that ``noc inverse-dynamics`` prints (private).

At up to :data:`CHECK_SAMPLES` samples spread evenly over the motion (the first and the last
among them):

- *constraintDynamics*: Pinocchio's constrained forward dynamics
  (:func:`noc.check_constraint_dynamics`), driven by the forces the command computed, at the
  configuration the command completed, gives the prescribed accelerations back:
  max ``|ddq_pin - ddq_noc|`` / max(``|ddq_noc|``, 1);
- *closures*: the position, velocity and acceleration closure residuals of the completed
  states (:meth:`noc.InverseDynamicsResult.constraint_residual`), ``|phi(q)|`` [m, rad],
  ``|Phi dq|`` / max(``|dq|``, 1) and ``|Phi ddq + gamma|`` / max(``|ddq|``, 1).

Each has the threshold :data:`THRESHOLD` and the verdict PASS or FAIL.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import noc

__all__ = ["CHECK_SAMPLES", "THRESHOLD", "Check", "check_indices", "run_checks", "table"]

#: The most samples checked, and the threshold of every check (relative).
CHECK_SAMPLES = 101
THRESHOLD = 1e-9


@dataclass(frozen=True)
class Check:
    """One printed check of a run.

    Attributes:
        text: what is checked, in words.
        residual: the largest residual over the checked samples (relative).
        threshold: the largest residual that passes.
        worst: the sample where the residual is largest (an index into the motion).
    """

    text: str
    residual: float
    threshold: float
    worst: int

    @property
    def passed(self) -> bool:
        """Whether the residual is finite and within the threshold."""
        return bool(np.isfinite(self.residual) and self.residual <= self.threshold)

    @property
    def verdict(self) -> str:
        """``PASS`` or ``FAIL``."""
        return "PASS" if self.passed else "FAIL"


def check_indices(n: int) -> np.ndarray:
    """The samples checked out of n: all if n <= CHECK_SAMPLES, else evenly spread."""
    if n <= CHECK_SAMPLES:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, CHECK_SAMPLES)).astype(int))


def _worst(values: np.ndarray, index: np.ndarray) -> tuple[float, int]:
    bad = ~np.isfinite(values)
    k = int(np.argmax(bad)) if bad.any() else int(np.argmax(values))
    return (float("inf") if bad.any() else float(values[k])), int(index[k])


def run_checks(chain: noc.ClosedChain, result: noc.InverseDynamicsResult, qa: np.ndarray,
               dqa: np.ndarray, ddqa: np.ndarray, index: np.ndarray,
               friction: noc.Friction | None = None) -> list[Check]:
    """The checks at the samples ``index`` of the motion.

    Args:
        chain: the chain.
        result: the command's states and forces at those samples, (k, ...) arrays.
        qa, dqa, ddqa: the prescribed motion at those samples, (k, na).
        index: the samples' indices in the motion, (k,).
        friction: the joints' friction the forces include (an identified model's).
    """
    acc = np.empty(len(index))
    for i in range(len(index)):
        check = noc.check_constraint_dynamics(chain, qa[i], dqa[i], ddqa[i],
                                              q_guess=result.q[i], tau_a=result.tau_a[i],
                                              friction=friction)
        acc[i] = float(np.max(check.acceleration_error))
    res = np.atleast_2d(result.constraint_residual())
    scale_v = np.maximum(np.linalg.norm(np.atleast_2d(result.dq), axis=1), 1.0)
    scale_a = np.maximum(np.linalg.norm(np.atleast_2d(result.ddq), axis=1), 1.0)
    rows = [("constraintDynamics reproduces the motion", acc),
            ("closures hold: position |phi(q)|", res[:, 0]),
            ("closures hold: velocity |Phi dq|", res[:, 1] / scale_v),
            ("closures hold: acceleration |Phi ddq + gamma|", res[:, 2] / scale_a)]
    return [Check(text, *_worst(values, index)[:1], THRESHOLD, _worst(values, index)[1])
            for text, values in rows]


def table(checks: list[Check], checked: int, total: int) -> list[str]:
    """The lines of the checks' table."""
    lines = [f"checks (at {checked} of the {total} samples):",
             f"  {'':<46s} {'residual':>9s} {'threshold':>9s}"]
    for c in checks:
        lines.append(f"  {c.text:<46s} {c.residual:9.2e} {c.threshold:9.1e}  {c.verdict}")
    return lines
