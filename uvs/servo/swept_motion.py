"""The calibration method in time (``servo.method: calibration`` with ``servo.timing: {mode:
continuous}``): a fresh sweep of velocity pulses before every step.

Look-then-move, the calibration method sweeps every axis and then makes one step on that
estimate. In time the robot comes to rest, the axes are swept by velocity pulses (as broyden's
first estimate is, :meth:`~uvs.servo.continuous.ContinuousController._pulses`), and the camera
servoes on that estimate, ``-gain pinv(L) omega``, for one step's worth: until the motion since
the sweep reaches a step limit on some axis, or ``|omega|`` has come down to half of what it was
after the sweep. Then it sweeps again. Nothing updates the estimate between sweeps.

With measured noise it sweeps as look-then-move's calibration does
(:mod:`uvs.servo.methods.calibration`), by the noisy rules of
:meth:`~uvs.servo.continuous.ContinuousController._noisy` (which broyden in time follows too,
where it does not estimate a target's motion): full-size pulses sized by the estimate, so that
each column stands out of the noise at a few frames of motion where the same precision from
means would cost many more at rest; the estimate of a sized sweep kept within NOISE_MARGIN times
the noise (a sweep there would carry the camera away again); and the correction shrunk per
direction by its signal-to-noise ratio (damped by the noise, a direction that a pulse barely
moves was corrected twenty times slower than the others, and a start far off in it servoed on
at |omega| several times the noise until the frame budget ran out).

Measured on fig3a-continuous, 50 starts, success at 0.5 / 1 px: 4% / 4% before (the sweeps
averaging 64 frames per mean and shrinking with the error spent the 3,000 frames); 96% / 98%
with all of the above, in a median 2,078 / 2,144 frames.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from uvs.records import Move
from uvs.servo.continuous import ContinuousController


class SweptController(ContinuousController):
    """Runs the calibration method in time, a :class:`~uvs.records.Move` per frame."""

    def _noisy(self) -> bool:
        # the noisy rules (ContinuousController._noisy) with a moving target too: nothing here
        # estimates the target's motion
        return self.noise_norm > 0

    def _begin(self) -> Iterator[Move]:
        # a sweep measures one axis at a time: the trajectory's motion comes to rest first
        yield from self._sweep()

    def _learn(self) -> int | None:
        return None

    def _stale(self, jac: np.ndarray) -> bool:
        return self._swept_stale()
