"""The servo methods: how each estimates the image-motor Jacobian and moves.

- ``calibration``: m deliberate moves per iteration, one per axis, then ``-pinv(L) omega``.
- ``perturbation``: the paper's section 3.2. The camera moves continuously at a speed per axis;
  one axis at a time is perturbed, its column estimated from the perturbed moves' effect against
  the unperturbed trajectory, and that axis' speed updated.
- ``broyden``: one calibration sweep, then rank-one secant updates of the whole Jacobian after
  every move (after Jaegersand & Nelson), with small exciting perturbations.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

from uvs.records import Measurement, Move
from uvs.servo.controller import NOISE_MARGIN, Controller


def calibration(c: Controller) -> Iterator[Move]:
    """Calibrate every axis, step, repeat; near the noise floor the last estimate is kept:
    a sweep whose moves must stand out of the noise would carry the camera away again."""
    sign = 1.0
    jac = None
    while True:
        yield from c.fixate()
        if jac is None or c.noise_norm == 0 or c.norm() > NOISE_MARGIN * c.noise_norm:
            jac = yield from c.calibrate(sign)
            sign = -sign
        cmd, _fix_part = c.step_command(c.limit(c.solve(jac)), jac)
        yield from c.move(cmd, "step")
        c.end_cycle()


FRACTION = 0.1
HORIZON_CYCLES = 1  # speeds aim to close the error over this many cycles


def perturbation(c: Controller) -> Iterator[Move]:
    """Perturbed continuous motion.

    Each axis j in turn gets three moves about the current speeds ``v``: ``v`` (the unperturbed
    reference), ``v + d e_j`` and ``v - d e_j``. The paper compares the perturbed move's change
    with the previous unperturbed move's; measured here, the curvature of a trajectory moving at
    speed swamps a small perturbation that way (the second difference ``v'Hv`` is as large as
    ``d L_j``). So the unperturbed position at the perturbed move is interpolated
    quadratically through the three on-trajectory points (t = 0, 1, 3) and compared with what
    was seen there. The minus move returns to the trajectory, so perturbations add no drift.

    Speeds are updated per axis (Gauss-Seidel): the speed of an axis is the least-squares
    solution, along that axis alone, of "the appearance predicted after one cycle (H moves) at
    the other axes' speeds is the target". Spreading the move over the H moves until the axis
    is re-estimated is what keeps it from overshooting (a speed set to the whole required move
    and repeated on every move overshoots by H times). After each axis' three moves every axis
    with an estimate is swept once more with the latest omega: updating only the estimated
    axis left a lag that made the camera oscillate about the target (measured on fig3a: 90%
    success, median 952 moves; with the sweep 100%, median 195). Perturbations shrink with
    the remaining error so that the camera can settle.
    """
    k = len(c.axes)
    horizon = HORIZON_CYCLES * 3 * k
    speed = c.initial_velocity[list(c.axes)].copy()
    n = c.last.omega.size
    jac = np.zeros((n, k))
    known = np.zeros(k, bool)
    c.jacobian = jac
    rows = c.rows
    sign = 1.0
    while True:
        for col, j in enumerate(c.axes):
            yield from c.fixate()
            delta = sign * c.perturbation_size(j, jac[:, col] if known[col] else None, FRACTION)
            plus = np.zeros(k)
            plus[col] = delta
            # With fixation, every move also turns the fixation axes to hold the fixation point
            # (predicted from the estimate so far); their effect on omega, known from the
            # fixation columns, is taken out before the comparison.
            fixed = np.zeros(n)
            f0 = c.last.omega
            cmd, part = c.step_command(speed, jac, shorten=False)
            fixed = fixed + _fixation_effect(c, part)
            yield from c.move(cmd, "perturbation", axis=j, note="reference")
            if c.recovered:  # the trajectory lost sight of a landmark: slow down, start over
                speed *= 0.5
                continue
            f1 = c.last.omega - fixed
            cmd, part = c.step_command(speed + plus, jac, shorten=False)
            fixed = fixed + _fixation_effect(c, part)
            yield from c.move(cmd, "perturbation", axis=j)
            if c.recovered:
                speed *= 0.5
                continue
            f2 = c.last.omega - fixed
            cmd, part = c.step_command(speed - plus, jac, shorten=False)
            fixed = fixed + _fixation_effect(c, part)

            def update(meas: Measurement, col=col, j=j, delta=delta, f0=f0, f1=f1,
                       f2=f2, fixed=fixed) -> int:
                # where the unperturbed trajectory would have been at f2, by quadratic
                # interpolation through the three points on it (t = 0, 1, 3)
                expected = f1 + (meas.omega - fixed - f0) / 3.0
                jac[:, col] = (f2 - expected) / delta
                known[col] = True
                c.adapt(j, jac[:, col])
                return j

            yield from c.move(cmd, "perturbation", axis=j, update=update)
            if c.recovered:
                speed *= 0.5
                continue
            # Gauss-Seidel sweep over every axis with an estimate, after each axis' moves
            for upd in [i for i in range(k) if known[i]]:
                lj = jac[rows, upd]
                denom = float(lj @ lj)
                if denom > 0:
                    others = known.copy()
                    others[upd] = False
                    rest = c.last.omega[rows] + horizon * (jac[rows][:, others] @ speed[others])
                    speed[upd] = -float(lj @ rest) / (horizon * denom)
                    lim = c.step_limit[c.axes[upd]]
                    speed[upd] = float(np.clip(speed[upd], -lim, lim))
        sign = -sign
        c.end_cycle()


def _fixation_effect(c: Controller, part: np.ndarray) -> np.ndarray:
    """Predicted change of omega caused by a move's fixation part."""
    if c.fixation_columns is None or not np.any(part):
        return np.zeros(c.last.omega.size)
    return c.fixation_columns @ part


# The first sweep at a quarter of the perturbation size: measured median path ratio 1.26 ->
# 1.19 on fig3a (benchmarks/servo_methods.py); the estimate it gives is no worse.
INITIAL_SWEEP = 0.25
STALL_RECALIBRATE = 10  # cycles without a new best |omega| before a fresh sweep


def broyden(c: Controller) -> Iterator[Move]:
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
    yield from c.fixate()
    jac = yield from c.calibrate(1.0, INITIAL_SWEEP)
    k = len(c.axes)
    turn, sign, rejected, trust = 0, 1.0, 0, 1.0
    while True:
        yield from c.fixate()
        stalled = c.stalled_cycles in (STALL_RECALIBRATE, 2 * STALL_RECALIBRATE)
        if rejected >= 3 or stalled or np.linalg.cond(jac[c.rows] * scale) > cfg.condition_max:
            sign = -sign
            jac = yield from c.calibrate(sign, c.error_scale())
            rejected, trust = 0, 1.0
        step = c.limit(c.gain * c.solve(jac))
        reach = float(np.max(np.abs(step) / c.step_limit[list(c.axes)]))
        if reach > trust:
            step = step * (trust / reach)
        excite = np.zeros(k)
        excite[turn] = sign * cfg.excitation * c.perturbation_size(c.axes[turn], jac[:, turn])
        step = c.limit(step + excite)
        turn = (turn + 1) % k
        if turn == 0:
            sign = -sign
        before = c.last.omega
        rows = c.rows
        predicted = float(np.linalg.norm(before[rows])
                          - np.linalg.norm((before + jac @ step)[rows]))

        cmd, fix_part = c.step_command(step, jac)
        fixing = c.fixation_columns @ fix_part if c.fixation_columns is not None else 0.0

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


STRATEGIES: dict[str, Callable[[Controller], Iterator[Move]]] = {
    "calibration": calibration,
    "perturbation": perturbation,
    "broyden": broyden,
}
