"""What every controller counts of its run, and how the run ended: one tally for the
look-then-move loop, the controllers in time and the calibrated baseline."""

from __future__ import annotations

import numpy as np

from uvs.records import Measurement, Outcome
from uvs.vectors import norm


class Progress:
    """Moves, camera frames, the best |omega| seen and the move that reached it, the last
    measurement, and the :class:`~uvs.records.Outcome` the run ended with."""

    def __init__(self) -> None:
        self.moves = 0
        self.frames = 0  # camera frames measured after moves (several at rest when averaging)
        self.best_norm, self.best_move = np.inf, 0
        self.last = Measurement(omega=np.zeros(0))
        self.outcome: Outcome | None = None

    def norm(self) -> float:
        """|omega| of the last measurement."""
        return norm(self.last.omega)

    def seen(self, norm: float) -> None:
        """A measured |omega|: the best so far where it is below every earlier one."""
        if norm < self.best_norm:
            self.best_norm, self.best_move = norm, self.moves

    def outcome_of(self, status: str, reason: str, norm: float | None = None) -> Outcome:
        """The outcome ``status`` for ``reason`` at |omega| ``norm`` (default: now)."""
        return Outcome(status, reason, self.moves, self.norm() if norm is None else norm,
                       self.best_norm, self.best_move, self.frames)

    def end(self, status: str, reason: str, norm: float | None = None) -> None:
        """The run ends: :attr:`outcome` is :meth:`outcome_of` these."""
        self.outcome = self.outcome_of(status, reason, norm)
