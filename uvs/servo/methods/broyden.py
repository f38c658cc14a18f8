"""``broyden``: one calibration sweep, then secant updates of the whole Jacobian after every
move (after Jaegersand & Nelson), with small exciting perturbations."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from uvs.records import Measurement, Move
from uvs.servo.fixation import Fixation
from uvs.servo.loop import ServoLoop
from uvs.servo.noise import NOISE_MARGIN
from uvs.servo.sweep import calibrate, error_scale, perturbation_size


def gain(c: ServoLoop) -> float:
    """Broyden's step gain: the configured one, else 0.8 noise-free (median path ratio
    1.17 -> 1.12 over 200 fig3a starts, same moves) and 1.0 with measured noise (with
    contours at 0.5 px: 88% / 98% success on fig3a / fig3b against 82% / 88% at 0.8)."""
    if c.config.gain is not None:
        return c.config.gain
    return 1.0 if c.noise_norm > 0 else 0.8


# The first sweep at a quarter of the perturbation size: measured median path ratio 1.26 ->
# 1.19 on fig3a (benchmarks/servo_methods.py); the estimate it gives is no worse.
INITIAL_SWEEP = 0.25
STALL_RECALIBRATE = 10  # cycles without a new best |omega| before a fresh sweep


def broyden(c: ServoLoop, fix: Fixation) -> Iterator[Move]:
    """Secant updates of the whole Jacobian after every move, within a trust region.

    Guards: the update is made in axis units normalised by the perturbation sizes (so that
    translations and rotations weigh alike); a move too small to carry information, or whose
    observed change disagrees with the prediction by more than ``reject_ratio`` times the change
    itself, is not used; three rejections in a row, or a condition number of the normalised
    Jacobian above ``condition_max``, or STALL_RECALIBRATE cycles without a new best |omega|
    trigger a fresh calibration sweep (and reset the trust factor). A trust factor on the
    step limits halves when a step reduces |omega| by less than a quarter of what the estimate
    predicted, and grows back when the prediction holds, so a stale estimate cannot overshoot.
    """
    reject_ratio = 5.0
    cfg = c.config
    scale = c.perturbation[list(c.axes)]
    yield from fix.fixate(c)
    jac = yield from calibrate(c, 1.0, INITIAL_SWEEP, c.precise_frames())
    k = len(c.axes)
    turn, sign, rejected, trust = 0, 1.0, 0, 1.0
    while True:
        yield from fix.fixate(c)
        stalled = c.stalled_cycles in (STALL_RECALIBRATE, 2 * STALL_RECALIBRATE)
        if rejected >= 3 or stalled or np.linalg.cond(jac[c.rows] * scale) > cfg.condition_max:
            sign = -sign
            jac = yield from calibrate(c, sign, error_scale(c), c.precise_frames())
            rejected, trust = 0, 1.0
        step = c.limit(gain(c) * c.solve(jac))
        reach = float(np.max(np.abs(step) / c.step_limit[list(c.axes)]))
        if reach > trust:
            step = step * (trust / reach)
        excite = np.zeros(k)
        excite[turn] = sign * cfg.excitation * perturbation_size(c, c.axes[turn], jac[:, turn])
        step = c.limit(step + excite)
        turn = (turn + 1) % k
        if turn == 0:
            sign = -sign
        before = c.last.omega
        rows = c.rows
        predicted = float(np.linalg.norm(before[rows])
                          - np.linalg.norm((before + jac @ step)[rows]))

        cmd, fix_part = fix.step_command(c, step, jac)
        fixing = fix.columns @ fix_part if fix.columns is not None else 0.0

        def update(meas: Measurement, step=step, before=before, jac=jac,
                   rows=rows, fixing=fixing) -> int | None:
            nonlocal rejected
            change = meas.omega - before - fixing  # the servo axes' part of the change
            unit = step / scale
            if float(unit @ unit) < 1e-6:
                return None
            if np.linalg.norm((jac @ step)[rows]) < NOISE_MARGIN * c.noise_norm:
                return None  # the move's effect would be lost in the measurement noise
            residual = change - jac @ step
            if np.linalg.norm(residual[rows]) > reject_ratio * np.linalg.norm(change[rows]):
                rejected += 1
                return None
            rejected = 0
            jac[:] += np.outer(residual, unit / scale) / float(unit @ unit)
            return -1

        yield from c.move(cmd, "step", update=update)
        if c.recovered:  # the step lost sight of a landmark and was undone: be more careful
            trust = max(trust * 0.25, 1e-3)
            c.end_cycle()
            continue
        actual = float(np.linalg.norm(before[rows]) - np.linalg.norm(c.last.omega[rows]))
        if predicted > max(3.0 * c.noise_norm, 0.0):  # smaller is untestable in the noise
            ratio = actual / predicted
            if ratio < 0.25:
                trust = max(trust * 0.5, 1e-3)
            elif ratio > 0.75:
                trust = min(trust * 2.0, 1.0)
        c.end_cycle()
