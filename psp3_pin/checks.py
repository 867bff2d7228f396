"""The verdicts of a run's independent checks: a residual, a threshold, PASS / FAIL / n/a.

:class:`Check` is one check; :class:`Checks` the five of an inverse-dynamics run
(:mod:`psp3_pin.report` computes them and says what each one compares). A check that was not
run has a NaN residual and the verdict ``n/a``, with the reason in its note.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ROUTE_THRESHOLD", "Check", "Checks"]

#: Threshold of the checks that compare two routes to the same forces (relative).
ROUTE_THRESHOLD = 1e-9

@dataclass(frozen=True)
class Check:
    """One independent check: a residual, its threshold and the verdict.

    Attributes:
        name: the check's key, e.g. ``"power_balance"``.
        text: what it checks, in words.
        residual: the largest relative residual (NaN if the check was not run).
        threshold: the largest residual that passes.
        note: why it was not run, or how the threshold was set.
    """

    name: str
    text: str
    residual: float
    threshold: float
    note: str = ""

    @property
    def ran(self) -> bool:
        """Whether the check was run."""
        return bool(np.isfinite(self.residual))

    @property
    def passed(self) -> bool:
        """Whether the check ran and its residual is within the threshold."""
        return self.ran and self.residual <= self.threshold

    @property
    def verdict(self) -> str:
        """``PASS``, ``FAIL`` or ``n/a`` (not run)."""
        return "n/a" if not self.ran else ("PASS" if self.passed else "FAIL")


@dataclass(frozen=True)
class Checks:
    """Residuals of the independent checks (dimensionless, relative); NaN if not run.

    Attributes:
        constraint_dynamics, cut_agreement, noc_form, power_balance: the residuals (relative).
        checked_samples: how many samples the first three checks used.
        power_threshold: the threshold of the power balance (from the sampling).
        power_note: why the power balance was not run, if it was not.
        power_rate: the residual of power = dE/dt at the checked samples.
        power_samples: how many samples the power = dE/dt check used.
    """

    constraint_dynamics: float
    cut_agreement: float
    noc_form: float
    power_balance: float
    checked_samples: int
    power_threshold: float = float("nan")
    power_note: str = ""
    power_rate: float = float("nan")
    power_samples: int = 0

    @classmethod
    def skipped(cls, why: str = "not run") -> Checks:
        """No check run."""
        nan = float("nan")
        return cls(nan, nan, nan, nan, 0, nan, why, nan, 0)

    def items(self) -> list[Check]:
        """The five checks with thresholds and verdicts."""
        t = ROUTE_THRESHOLD
        return [Check("constraint_dynamics", "constraintDynamics reproduces the motion",
                      self.constraint_dynamics, t),
                Check("cut_agreement", "other cut gives the same forces", self.cut_agreement, t),
                Check("noc_form", "literal NOC form (eq. 30) = reported forces", self.noc_form,
                      t),
                Check("power_rate", "power = rate of change of energy", self.power_rate, t),
                Check("power_balance", "work = change of energy", self.power_balance,
                      self.power_threshold, self.power_note)]

    @property
    def ran(self) -> bool:
        """Whether any check was run."""
        return any(c.ran for c in self.items())

    @property
    def passed(self) -> bool:
        """Whether every check that ran passed (and at least one ran)."""
        items = [c for c in self.items() if c.ran]
        return bool(items) and all(c.passed for c in items)

    def failed(self) -> list[Check]:
        """The checks that ran and failed."""
        return [c for c in self.items() if c.ran and not c.passed]

    def worst(self) -> float:
        """The largest residual of the checks that ran."""
        vals = [c.residual for c in self.items() if c.ran]
        return max(vals) if vals else float("nan")

    def rows(self) -> list[tuple[str, float]]:
        """(description, residual) rows for a table."""
        return [(c.text, c.residual) for c in self.items()]
