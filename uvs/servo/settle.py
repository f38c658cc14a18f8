"""Settling at the noise floor: average the remaining error out instead of stopping on one
noisy sample."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from uvs.records import Move
from uvs.servo import noise
from uvs.servo.core import ServoCore
from uvs.servo.fixation import Fixation
from uvs.servo.stopping import Stop
from uvs.servo.sweep import calibrate

OFF_FLOOR = noise.OFF_FLOOR  # an averaged |omega| this many times its own noise is corrected
# a settle step that leaves the averaged |omega| over GROWTH times the best of the settle, and
# OFF_FLOOR times its noise above it, sent the camera away: the estimate is refused
GROWTH = 2.0


def settle(loop: ServoCore, fixation: Fixation, reason: str) -> Iterator[Move]:
    """At the single-frame noise floor: a fresh calibration sweep of averaged measurements,
    then steps measured by averaging frames at rest (``precise_frames``).

    While the averaged |omega| stands more than OFF_FLOOR times out of its own noise the
    step corrects it in full (least squares damped by that noise); once it is within, the
    k-th of ``settle_moves`` averaging steps has gain min(1, 2 / (k + 1)) (Robbins-Monro), so
    the camera ends at the average of the last corrections; with ``damping: measured`` those
    steps shrink each direction by its signal-to-noise ratio instead of damping it, so that a
    direction a move barely changes is still corrected. Fixation is folded into each step. The
    stall rule still applies. Written once on the move-and-measure protocol
    (:mod:`uvs.servo.core`): both timings settle by it."""
    loop.settling = True
    assert loop.jacobian is not None
    frames = loop.precise_frames()
    # a fresh estimate first: the one that brought the camera here was built from noisy
    # single-frame steps
    jac = (yield from calibrate(loop, 1.0, frames=loop.sweep_frames(1.0))).copy()
    shrink = loop.damping_mode() == "measured"
    k = resweeps = 0
    now = best = float(np.linalg.norm(loop.last.omega[loop.rows]))  # the averaged |omega|
    while k < loop.settle_moves():
        near = now <= OFF_FLOOR * loop.floor()
        # damped (or shrunk) by the noise of the mean
        step = loop.solve(jac, damping=loop.floor(), shrink=near and shrink)
        if near:
            step = step * noise.settle_gain(k)
            k += 1
        cmd, _ = fixation.step_command(loop, loop.limit(step), jac)
        yield from loop.displace(loop.in_view(cmd, jac, fixation.columns), "step",
                                 note="settle", frames=frames)
        loop.end_cycle()
        now = float(np.linalg.norm(loop.last.omega[loop.rows]))
        if now > GROWTH * best and now - best > OFF_FLOOR * loop.floor() \
                and resweeps < loop.SETTLE_RESWEEPS:
            resweeps += 1
            jac = (yield from calibrate(loop, 1.0, frames=loop.sweep_frames(1.0))).copy()
            now = float(np.linalg.norm(loop.last.omega[loop.rows]))
        best = min(best, now)
    raise Stop("converged", f"{reason}; then {loop.settle_moves()} averaging moves of "
               f"{frames} frames each (|omega| within {OFF_FLOOR:g} x the noise of the mean "
               f"{loop.floor():.3g})")
