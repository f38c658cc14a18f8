"""Settling at the noise floor: average the remaining error out instead of stopping on one
noisy sample."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from uvs.records import Move
from uvs.servo.fixation import Fixation
from uvs.servo.loop import ServoLoop, Stop
from uvs.servo.noise import settle_gain
from uvs.servo.sweep import calibrate


def settle(loop: ServoLoop, fixation: Fixation, reason: str) -> Iterator[Move]:
    """At the noise floor: a fresh calibration sweep, then ``settle_moves`` steps of gain
    min(1, SETTLE_GAIN / (k + 2)) with it: stochastic approximation, so the camera ends at
    the average of the noisy corrections (pose noise down by about sqrt(k)) instead of at
    one noisy sample."""
    loop.settling = True
    assert loop.jacobian is not None
    # a fresh, noise-robust estimate first: the one that brought the camera here was
    # built from noisy steps (measured: broyden with contours at 0.5 px, 100 starts,
    # fig3a 97% -> 100%, fig3b 89% -> 97%)
    jac = (yield from calibrate(loop, 1.0)).copy()
    for k in range(loop.config.settle_moves):
        yield from fixation.fixate(loop)
        rows = loop.rows
        step = -np.linalg.pinv(jac[rows]) @ loop.last.omega[rows]  # undamped: averaged
        step = loop.limit(step * settle_gain(k))
        yield from loop.move(loop.command(step), "step", note="settle")
    raise Stop("converged", f"{reason}; then {loop.config.settle_moves} averaging moves")
