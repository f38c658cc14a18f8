"""The velocity ramp of one frame period in time (``servo.timing: {mode: continuous}``): the
law by which the simulated robot follows a velocity command and by which the controller models
its own motion (vocabulary, since the servo may not import a robot). In each period the
velocity goes linearly from where it was to the command within the velocity limits, reached as
far as the acceleration limits allow."""

from __future__ import annotations

import numpy as np


def ramp_end(velocity: np.ndarray, wanted: np.ndarray, max_velocity: np.ndarray,
             max_acceleration: np.ndarray, period: float) -> np.ndarray:
    """The velocity at the end of a period that starts at ``velocity`` and is asked for
    ``wanted``: ``wanted`` within ``max_velocity``, reached as far as ``max_acceleration``
    allows in ``period`` seconds."""
    target = np.clip(wanted, -max_velocity, max_velocity)
    step = max_acceleration * period
    return velocity + np.clip(target - velocity, -step, step)


def ramp_displacement(start: np.ndarray, end: np.ndarray, t0: float, t1: float,
                      period: float) -> np.ndarray:
    """The displacement made from ``t0`` to ``t1`` seconds into a period whose velocity ramps
    linearly from ``start`` to ``end``."""
    return start * (t1 - t0) + (end - start) * (t1 * t1 - t0 * t0) / (2 * period)
