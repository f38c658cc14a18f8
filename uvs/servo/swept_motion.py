"""The calibration method in time (``servo.method: calibration`` with ``servo.timing: {mode:
continuous}``): a fresh sweep of velocity pulses before every step.

Look-then-move, the calibration method sweeps every axis and then makes one step on that
estimate. In time the robot comes to rest, the axes are swept by velocity pulses (as broyden's
first estimate is, :meth:`~uvs.servo.continuous.ContinuousController._pulses`), and the camera
servoes on that estimate, ``-gain pinv(L) omega``, for one step's worth: until the motion since
the sweep reaches a step limit on some axis, or ``|omega|`` has come down to half of what it was
after the sweep. Then it sweeps again. Nothing updates the estimate between sweeps.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from uvs.records import Move
from uvs.servo.continuous import ContinuousController

SHARE = 0.5  # |omega| down to this share of the sweep's: a step made


class SweptController(ContinuousController):
    """Runs the calibration method in time, a :class:`~uvs.records.Move` per frame."""

    def _begin(self) -> Iterator[Move]:
        # a sweep measures one axis at a time: the trajectory's motion comes to rest first
        yield from self._halt(note="coming to rest for a sweep")
        yield from self._pulses()
        self._swept = (self.norm(), self.now)

    def _learn(self) -> int | None:
        return None

    def _stale(self, jac: np.ndarray) -> bool:
        norm, since = self._swept
        moved = np.abs(self.motion.between(since, self.now))
        return self.norm() < SHARE * norm or bool(np.any(moved >= self.step_limit))
