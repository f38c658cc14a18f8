"""Deliberate moves: the calibration sweep that estimates the Jacobian column by column, and
the size of a deliberate move, which follows the remaining error."""

from __future__ import annotations

from collections.abc import Generator

import numpy as np

from uvs.records import Measurement, Move
from uvs.servo import limits
from uvs.servo.core import ServoCore
from uvs.servo.estimate import difference_column
from uvs.servo.noise import NOISE_MARGIN, standing_move
from uvs.vectors import norm


def error_scale(loop: ServoCore) -> float:
    """Fraction by which perturbations shrink: the remaining error, within limits."""
    return limits.error_scale(loop.norm(), loop.omega0, loop.config.steps.min_perturbation)


def perturbation_size(loop: ServoCore, axis: int, column: np.ndarray | None = None,
                      fraction: float = 0.3) -> float:
    """Size of a deliberate move along ``axis`` that follows the remaining error.

    With a column estimate, the move whose predicted appearance change is ``fraction`` of
    the current |omega|; without one, the spec's size scaled by the remaining error; always
    between ``min_perturbation`` times the spec's size and the spec's size.
    """
    spec_size = loop.perturbation[axis]
    size = spec_size * error_scale(loop)
    if column is not None:
        gain = norm(column[loop.rows])
        if gain > 0:
            size = min(spec_size, fraction * loop.norm() / gain)
    # never below min_perturbation x the spec's size, nor (with an estimate) below the move
    # whose effect is NOISE_MARGIN times the measured noise: noise would swamp it
    floor = loop.config.steps.min_perturbation * spec_size
    if column is not None and loop.noise_norm > 0:
        gain = norm(column[loop.rows])
        if gain > 0:
            floor = max(floor, standing_move(loop.noise_norm, gain))
    return min(max(size, floor), spec_size)


def calibrate(loop: ServoCore, sign: float = 1.0, scale: float = 1.0,
              frames: int = 1) -> Generator[Move, None, np.ndarray]:
    """Deliberate moves along each servoed axis in turn; returns the (rows, k) Jacobian.

    Moves are chained (each column from consecutive measurements); ``sign`` alternates
    between calls so that the calibration moves do not add up to a drift. Where the change
    a move caused is under NOISE_MARGIN times the measured noise, the axis moves back by
    twice as much (up to its step limit), past where it started, and the column is taken
    from that larger move: a column below the noise is noise, and alternating signs keep
    the camera within a third of the last move of its start (where ``loop.redo_in_noise``).

    ``frames`` > 1 averages that many frames at rest for every measurement of the sweep (the
    first one too, where the last measurement averaged fewer): the noise of a column falls by
    sqrt(frames), so the moves that stand out of it are that much smaller. Written once on the
    move-and-measure protocol (:mod:`uvs.servo.core`): each move is a displacement from rest
    to rest in either timing, and the target's own motion (:attr:`drift`, per unit of the
    timing's clock) over it is taken off the change.
    """
    n = loop.last.omega.size
    jac = np.zeros((n, len(loop.axes))) if loop.jacobian is None else loop.jacobian.copy()
    loop.jacobian = jac
    if loop.last_frames < frames:
        yield from loop.at_rest(frames)
    for col, j in enumerate(loop.axes):
        delta = loop.deliberate(j, sign * loop.perturbation[j] * scale, jac[:, col])
        total = 0.0
        while True:
            before, since = loop.last.omega, loop.clock()
            total += delta

            def update(meas: Measurement, col=col, j=j, delta=delta, before=before,
                       since=since) -> int:
                after = meas.omega if loop.drift is None else \
                    meas.omega - loop.drift * (loop.clock() - since)
                jac[:, col] = difference_column(after, before, delta)
                return j

            cmd = np.zeros(loop.actuators.count)
            cmd[j] = delta
            yield from loop.displace(cmd, "calibration", axis=j, update=update, frames=frames)
            effect = norm((loop.last.omega - before)[loop.rows])
            if not loop.redo_in_noise or effect >= NOISE_MARGIN * loop.floor() \
                    or abs(total - 2 * delta) > loop.step_limit[j]:
                break
            delta *= -2.0  # back past the start: the excursion stays a third of the move
        loop.adapt(j, jac[:, col])
    loop.note_estimate()
    return jac
