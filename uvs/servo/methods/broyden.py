"""``broyden``: one calibration sweep, then secant updates of the whole Jacobian after every
move (after Jaegersand & Nelson), with small exciting perturbations; with ``target_motion:
estimate`` the dynamic Broyden update (Piepmeier, McMurray & Lipkin 2004), which estimates the
target's own motion term of omega beside the Jacobian and steps ahead of it."""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

from uvs.records import Measurement, Move
from uvs.servo.estimate import Secant
from uvs.servo.fixation import Fixation
from uvs.servo.loop import ServoLoop
from uvs.servo.sweep import calibrate, error_scale, perturbation_size
from uvs.vectors import norm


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
# keeping the view: a fresh sweep once a landmark looks this much larger (less one) than at
# the last sweep (the estimate's translation columns fall short by as much)
STALE = 1.0


def updater(c: ServoLoop, secant: Secant, jac: np.ndarray, step: np.ndarray,
            before: np.ndarray, fixing: np.ndarray | float) -> Callable[[Measurement], int | None]:
    """The secant update of ``jac`` (in place) once the step's measurement comes, one move of
    time after ``before``: ``fixing`` is the predicted change caused by the fixation part of the
    move, taken out first."""

    def update(meas: Measurement) -> int | None:
        return secant.update(jac, meas.omega - before - fixing, step, c.rows, c.noise_norm)

    return update


def joint_updater(c: ServoLoop, joint: Secant, jac: np.ndarray, columns: np.ndarray,
                  step: np.ndarray, fix_part: np.ndarray, before: np.ndarray
                  ) -> Callable[[Measurement], int | None]:
    """Under measured noise, the secant update of ``jac`` and of fixation's omega columns
    together (in place), over the whole move, servo part ``step`` and fixation part
    ``fix_part`` (``joint``: a :class:`Secant` scaled by the servoed and then the fixation
    axes' perturbation sizes). Fixation's own moves correct its columns only where their effect
    stands out of the noise (:meth:`Fixation.fixate`), so under noise the columns would stay
    those of the start's probe, and the error of their prediction, taken off each step's change,
    went into ``jac``. ``columns``: fixation's (rows, 2) array, corrected in place."""
    k = jac.shape[1]

    def update(meas: Measurement) -> int | None:
        both = np.hstack([jac, columns])
        updated = joint.update(both, meas.omega - before, np.concatenate([step, fix_part]),
                               c.rows, c.noise_norm)
        if updated is not None:
            jac[:] = both[:, :k]
            columns[:] = both[:, k:]
        return updated
    return update


class Trust:
    """The trust factor on the step limits: a step reaches at most ``factor`` of them. It
    halves when a step reduces |omega| by less than a quarter of what the estimate predicted,
    grows back (doubling, up to 1) when the prediction holds, and falls to a quarter when a
    step lost sight of a landmark; never below 1e-3."""

    def __init__(self) -> None:
        self.factor = 1.0

    def bound(self, c: ServoLoop, step: np.ndarray) -> np.ndarray:
        """``step`` shortened so that no axis goes past ``factor`` of its step limit."""
        reach = float(np.max(np.abs(step) / c.step_limit[list(c.axes)]))
        return step * (self.factor / reach) if reach > self.factor else step

    def judge(self, predicted: float, actual: float, noise_norm: float) -> None:
        """After a step: the predicted and the actual decrease of |omega| on the servoed rows
        (a prediction within 3x the noise is untestable and leaves the factor as it is)."""
        if predicted > max(3.0 * noise_norm, 0.0):
            ratio = actual / predicted
            if ratio < 0.25:
                self.factor = max(self.factor * 0.5, 1e-3)
            elif ratio > 0.75:
                self.factor = min(self.factor * 2.0, 1.0)

    def lost(self) -> None:
        self.factor = max(self.factor * 0.25, 1e-3)


def broyden(c: ServoLoop, fix: Fixation) -> Iterator[Move]:
    """Secant updates of the whole Jacobian after every move, within a trust region.

    Guards: the update is made in axis units normalised by the perturbation sizes (so that
    translations and rotations weigh alike); a move too small to carry information, or whose
    observed change disagrees with the prediction by more than ``REJECT_RATIO`` times the
    change itself, is not used (:class:`~uvs.servo.estimate.Secant`); three rejections in a
    row, or a condition
    number of the normalised Jacobian above ``condition_max``, or STALL_RECALIBRATE cycles
    without a new best |omega| trigger a fresh calibration sweep (and reset the trust factor).
    A trust factor on the step limits (:class:`Trust`) keeps a stale estimate from
    overshooting.
    """
    cfg = c.config
    scale = c.perturbation[list(c.axes)]
    # the target's own motion term of omega per move (dynamic Broyden, estimated with the
    # Jacobian by the secant update): the sweeps' columns are taken net of it
    drift = np.zeros(c.last.omega.size) if cfg.target_motion == "estimate" else None
    c.drift = drift
    secant = Secant(scale, drift)
    # under noise, with fixation and no target motion: the step's update takes in fixation's
    # columns too (joint_updater)
    joint = Secant(c.perturbation[list(c.axes) + list(c.fixation_axes)]) \
        if c.fixation_axes and drift is None and c.noise_norm > 0 else None
    yield from fix.fixate(c)
    jac = yield from calibrate(c, 1.0, INITIAL_SWEEP, c.precise_frames())
    k = len(c.axes)
    turn, sign, trust = 0, 1.0, Trust()
    while True:
        yield from fix.fixate(c)
        # tracking a moving target, no new best |omega| is no sign of a stale estimate, and a
        # sweep, made while the target moves on, loses it
        stalled = drift is None and \
            c.stalled_cycles in (STALL_RECALIBRATE, 2 * STALL_RECALIBRATE)
        rejected = max(secant.rejected, joint.rejected if joint is not None else 0)
        if rejected >= 3 or stalled or c.staleness() > STALE \
                or np.linalg.cond(jac[c.rows] * scale) > cfg.condition_max:
            sign = -sign
            jac = yield from calibrate(c, sign, error_scale(c), c.precise_frames())
            secant.rejected, trust = 0, Trust()
            if joint is not None:
                joint.rejected = 0
        step = trust.bound(c, c.limit(gain(c) * c.solve(jac)))
        if drift is not None:  # to where the target will be after the move: the trust
            # region bounds the correction of the error, not the following of the target
            step = c.limit(step + c.ahead(jac, drift))
        excite = np.zeros(k)
        excite[turn] = sign * cfg.excitation * perturbation_size(c, c.axes[turn], jac[:, turn])
        step = c.limit(step + excite)
        turn = (turn + 1) % k
        if turn == 0:
            sign = -sign
        before = c.last.omega
        rows = c.rows
        cmd, fix_part = fix.step_command(c, step, jac)
        kept = c.in_view(cmd, jac, fix.columns)
        if kept is not cmd:  # shortened or bent to keep the landmarks in view
            cmd, step = kept, kept[list(c.axes)]
            fix_part = kept[list(c.fixation_axes)] if c.fixation_axes else fix_part
        expected = before + jac @ step + (0.0 if drift is None else drift)
        predicted = norm(before[rows]) - norm(expected[rows])
        if joint is not None and fix.columns is not None and np.any(fix_part):
            update = joint_updater(c, joint, jac, fix.columns, step, fix_part, before)
        else:
            fixing = fix.columns @ fix_part if fix.columns is not None else 0.0
            update = updater(c, secant, jac, step, before, fixing)
        yield from c.move(cmd, "step", update=update)
        if c.recovered:  # the step lost sight of a landmark and was undone: be more careful
            trust.lost()
        else:
            actual = norm(before[rows]) - norm(c.last.omega[rows])
            # tracking, a prediction within the target's own motion in a move is untestable
            trust.judge(predicted, actual, c.noise_norm if drift is None else
                        max(c.noise_norm, norm(drift[rows])))
        c.end_cycle()
