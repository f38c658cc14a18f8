"""The world in time (``servo.timing: {mode: continuous}``): frame periods of ``1 / rate``
seconds in which the robot follows its velocity command under ``robot.dynamics``, each frame
exposed at the pose of its exposure's middle and delivered ``latency`` frames later.

Ground truth lives here, as in :mod:`uvs.runs.run`; the controller gets only the delivered
frames (:meth:`TimedWorld.measure`) and sends velocities (:meth:`TimedWorld.actuate`).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

import numpy as np

from uvs.ramp import ramp_displacement, ramp_end
from uvs.records import Measurement


class TimedWorld:
    """``advance(displacement, seconds)`` moves the robot (and a moving target, by its motion
    over ``seconds``); ``capture()`` takes a frame where the camera is now."""

    def __init__(self, advance: Callable[[np.ndarray, float], object],
                 capture: Callable[[], Measurement], count: int, rate: float, latency: int,
                 exposure: float, max_velocity: np.ndarray | None = None,
                 max_acceleration: np.ndarray | None = None):
        self._advance, self._capture = advance, capture
        self.period, self.exposure = 1.0 / rate, exposure
        self.vmax = np.full(count, np.inf) if max_velocity is None else max_velocity
        self.amax = np.full(count, np.inf) if max_acceleration is None else max_acceleration
        self.velocity = np.zeros(count)
        self.time = 0.0
        # frames exposed at rest before the start, so that the first ones delivered exist
        self.queue: deque[Measurement] = deque(capture() for _ in range(latency + 1))

    def measure(self) -> Measurement:
        """The frame delivered now: exposed ``latency`` frames ago."""
        return self.queue.popleft()

    def actuate(self, command: np.ndarray) -> np.ndarray:
        """One frame period following the velocity ``command`` (reached within the limits by
        the period's end, linearly: :mod:`uvs.ramp`), the frame exposed on the way;
        the displacement made."""
        start = self.velocity
        end = ramp_end(start, command, self.vmax, self.amax, self.period)
        p = self.period
        mid = p - 0.5 * self.exposure  # the exposure's middle, from the period's start

        def made(t: float) -> np.ndarray:
            return ramp_displacement(start, end, 0.0, t, p)

        first = made(mid)
        self._advance(first, mid)
        self.queue.append(self._capture())
        rest = made(p) - first
        if mid < p:
            self._advance(rest, p - mid)
        self.velocity = end
        self.time += p
        return first + rest
