"""The calibration method in time (``servo.method: calibration`` with ``servo.timing: {mode:
continuous}``): a fresh sweep of velocity pulses before every step.

Look-then-move, the calibration method sweeps every axis and then makes one step on that
estimate. In time the robot comes to rest, the axes are swept by velocity pulses (as broyden's
first estimate is, :meth:`~uvs.servo.continuous.ContinuousController._pulses`), and the camera
servoes on that estimate, ``-gain pinv(L) omega``, for one step's worth: until the motion since
the sweep reaches a step limit on some axis, or ``|omega|`` has come down to half of what it was
after the sweep. Then it sweeps again. Nothing updates the estimate between sweeps.

With measured noise it sweeps as look-then-move's calibration does
(:mod:`uvs.servo.methods.calibration`): the pulses never shrink with the error (a column's
precision grows with its move), and once ``|omega|`` is within ``NOISE_MARGIN`` times the noise
an estimate from a sized sweep (below) is kept: a sweep whose pulses must stand out of the
noise would carry the camera away again, and its frames at rest would spend the budget. With
an estimate to say how much each axis changes omega, each pulse is as long as makes its change
stand NOISE_MARGIN times out of the noise of a column from means of :data:`SWEEP_FRAMES` frames
(never shorter than the perturbation size, nor longer than half a step limit): a longer pulse
costs a few frames of motion where the same precision from the means costs several times more
at rest. The error's correction is shrunk by each direction's signal-to-noise ratio rather
than damped by the noise (:func:`uvs.servo.noise.solve`): damped, a direction that a pulse
barely moves was corrected twenty times slower than the others, and a start far off in it
servoed on at |omega| several times the noise until the frame budget ran out.

Measured on fig3a-continuous, 50 starts, success at 0.5 / 1 px: 4% / 4% before (the sweeps
averaging 64 frames per mean and shrinking with the error spent the 3,000 frames); 96% / 98%
with all of the above, in a median 2,078 / 2,144 frames.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from uvs.records import Move
from uvs.servo.continuous import ContinuousController
from uvs.servo.noise import NOISE_MARGIN
from uvs.vectors import norm

SHARE = 0.5  # |omega| down to this share of the sweep's: a step made
SWEEP_FRAMES = 16  # with noise and an estimate: frames in each mean of a sweep (on 12 starts
# at 0.5 / 1 px: 8 frames 83 / 67%, 16 100 / 83%, 32 92 / 58%, before the shrunk correction)


class SweptController(ContinuousController):
    """Runs the calibration method in time, a :class:`~uvs.records.Move` per frame."""

    _kept = False  # the estimate in hand is from a sized sweep: kept near the floor
    shrink_steps = True

    def _begin(self) -> Iterator[Move]:
        # a sweep measures one axis at a time: the trajectory's motion comes to rest first
        yield from self._halt(note="coming to rest for a sweep")
        sized = self._sized()
        yield from self._pulses(1.0 if self.noise_norm > 0 else None)
        self._kept = sized  # an estimate precise enough to keep near the floor
        self._swept = (self.norm(), self.now)

    def _learn(self) -> int | None:
        return None

    def _stale(self, jac: np.ndarray) -> bool:
        swept, since = self._swept
        if self._kept and self.norm() <= NOISE_MARGIN * self.noise_norm:
            return False
        moved = np.abs(self.motion.between(since, self.now))
        return self.norm() < SHARE * swept or bool(np.any(moved >= self.step_limit))

    def _sized(self) -> bool:
        """Whether a sweep's pulses are sized by the estimate (measured noise, an estimate)."""
        return self.noise_norm > 0 and self.jacobian is not None and \
            bool(np.all(np.any(self.jacobian != 0, axis=0)))

    def sweep_frames(self, scale: float) -> int:
        """:data:`SWEEP_FRAMES` for a sized sweep; else as broyden's sweeps."""
        if self._sized():
            return min(SWEEP_FRAMES, self.config.noise.frames)
        return super().sweep_frames(scale)

    def deliberate(self, axis: int, delta: float, column: np.ndarray | None) -> float:
        """A sized sweep's pulse of ``axis``: its change NOISE_MARGIN times the noise of a
        column from two means of SWEEP_FRAMES frames, within the perturbation size and half
        the step limit."""
        if not self._sized() or column is None:
            return delta
        gain = norm(column)
        frames = min(SWEEP_FRAMES, self.config.noise.frames)
        wanted = NOISE_MARGIN * self.noise_norm * float(np.sqrt(2.0 / frames)) / gain
        size = max(abs(delta), min(wanted, 0.5 * float(self.step_limit[axis])))
        return float(np.copysign(size, delta))
