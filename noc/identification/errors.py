"""The errors of the identification (each a :class:`noc.NocError`)."""

from __future__ import annotations

from collections.abc import Sequence

from ..errors import NocError

__all__ = ["ExcitationError"]


class ExcitationError(NocError, ValueError):
    """The measured motion does not excite every base parameter (rank-deficient data).

    Attributes:
        unseen: the names of the base parameters in the null space of the data's base
            regressor (the data sees no combination of them apart from the others).
        rank: the rank of the data's base regressor.
        count: the number of base parameters.
    """

    def __init__(self, unseen: Sequence[str], rank: int, count: int):
        self.unseen, self.rank, self.count = list(unseen), int(rank), int(count)
        super().__init__(
            f"the excitation is rank-deficient: the data determine only {self.rank} of the "
            f"{self.count} base parameters; they cannot see {self.count - self.rank} "
            f"combinations of {', '.join(self.unseen)}; use a motion that excites them (more "
            "amplitude, speed, acceleration, or other poses)")
