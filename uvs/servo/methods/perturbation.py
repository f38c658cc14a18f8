"""``perturbation``: the paper's perturbed continuous motion (section 3.2)."""

from __future__ import annotations

from collections.abc import Generator, Iterator

import numpy as np

from uvs.records import Measurement, Move
from uvs.servo.estimate import secant_correction
from uvs.servo.fixation import Fixation
from uvs.servo.loop import ServoLoop, Update
from uvs.servo.noise import NOISE_MARGIN
from uvs.servo.sweep import perturbation_size

INITIAL_SPEED = 0.25  # initial speed along the optical axis, as a fraction of its step limit


def initial_motion(c: ServoLoop) -> Generator[Move, None, np.ndarray]:
    """One move along the optical axis, towards the landmarks if they look too small: the
    initial speed of the continuous trajectory (the paper, section 5). Returns the velocity."""
    velocity = np.zeros(c.actuators.count)
    opt = c.actuators.optical_axis
    if c.config.initial_motion != "optical_axis" or opt is None or opt not in c.axes:
        return velocity
    assert c.layout is not None
    div = c.layout.mean(c.last.omega, "div")
    if abs(div) < c.config.stopping.tolerance:
        return velocity
    velocity[opt] = -np.sign(div) * c.step_limit[opt] * INITIAL_SPEED
    yield from c.move(velocity.copy(), "initial", axis=opt, note=f"div = {div:.3g}")
    return velocity


FRACTION = 0.1
HORIZON_CYCLES = 1  # speeds aim to close the error over this many cycles


def perturbation(c: ServoLoop, fix: Fixation) -> Iterator[Move]:
    """Perturbed continuous motion.

    Each axis j in turn gets three moves about the current speeds ``v``: ``v`` (the unperturbed
    reference), ``v + d e_j`` and ``v - d e_j``. The paper compares the perturbed move's change
    with the previous unperturbed move's; measured here, the curvature of a trajectory moving at
    speed swamps a small perturbation that way (the second difference ``v'Hv`` is as large as
    ``d L_j``). So the unperturbed position at the perturbed move is interpolated
    quadratically through the three on-trajectory points (t = 0, 1, 3) and compared with what
    was seen there. The minus move returns to the trajectory, so perturbations add no drift.

    Speeds: until every axis has an estimate, per axis (Gauss-Seidel): the speed of an axis is
    the least-squares solution, along that axis alone, of "the appearance predicted after one
    cycle (H moves) at the other axes' speeds is the target". Spreading the move over the H
    moves until the axis is re-estimated is what keeps it from overshooting (a speed set to the
    whole required move and repeated on every move overshoots by H times). After each axis'
    three moves every axis with an estimate is swept once more with the latest omega. Once
    every axis has one, the speeds are the least-squares solution over all axes at once
    (``-pinv(L) omega / H``): per-axis sweeps over columns as nearly parallel as a single
    landmark's x translation and y rotation took hundreds of moves to leave the valley
    between them (visp-4pts at 1e-8: still 6e-5 after 1,000 moves; with the joint solution
    converged in 333).

    Between perturbations, each reference move also refines the estimate along the speeds it
    moved at (the comparison of measured and predicted change the paper mentions, with its
    reference [11]): a secant correction of the estimated columns along ``v``. Without it
    the columns are as old as a cycle (3k moves), and a camera approaching a landmark from
    far away (the RVC3 start, 6 units from the landmark, target 1 unit in front of it) kept
    the far-away columns of div, 36 times too small at the target, and drove past the
    landmark at full speed: lost at move 61 behind the camera. With it, rvc3 converges at
    1e-3 and 1e-8. Perturbations shrink with the remaining error so that the camera can
    settle.
    """
    velocity = yield from initial_motion(c)
    k = len(c.axes)
    horizon = HORIZON_CYCLES * 3 * k
    speed = velocity[list(c.axes)].copy()
    jac = np.zeros((c.last.omega.size, k))
    known = np.zeros(k, bool)
    c.jacobian = jac
    sign = 1.0
    while True:
        for col, j in enumerate(c.axes):
            yield from fix.fixate(c)
            column = jac[:, col] if known[col] else None
            delta = c.deliberate(j, sign * perturbation_size(c, j, column, FRACTION), column)
            if (yield from probe(c, fix, speed, jac, known, col, delta)):
                update_speeds(c, speed, jac, known, horizon)
            else:  # the trajectory lost sight of a landmark, or was about to: slow down
                speed *= 0.5
            # a probe's three moves at these speeds keep the landmarks in view
            probe_moves = c.command(3.0 * speed)
            kept = c.in_view(probe_moves, jac)
            if kept is not probe_moves:
                speed[:] = kept[list(c.axes)] / 3.0
        sign = -sign
        c.end_cycle()


def probe(c: ServoLoop, fix: Fixation, speed: np.ndarray, jac: np.ndarray, known: np.ndarray,
          col: int, delta: float) -> Generator[Move, None, bool]:
    """The three moves about the current speeds for the servoed axis ``col`` (reference,
    plus, minus) and its column from them; False when a move lost sight of a landmark (the
    column is then not measured)."""
    j = c.axes[col]
    n = c.last.omega.size
    plus = np.zeros(len(c.axes))
    plus[col] = delta
    # With fixation, every move also turns the fixation axes to hold the fixation point
    # (predicted from the estimate so far); their effect on omega, known from the
    # fixation columns, is taken out before the comparison.
    fixed = np.zeros(n)
    f0 = c.last.omega
    cmd, part = fix.step_command(c, speed, jac, shorten=False)
    fixed = fixed + fix.effect(c, part)
    start = c.last
    yield from c.move(cmd, "perturbation", axis=j, note="reference",
                      update=trajectory_update(c, jac, speed, f0, fixed.copy()))
    if c.recovered or not c.coasts_in_view(start, 2.0):
        return False  # lost, or the next two moves at these speeds would leave the image
    f1 = c.last.omega - fixed
    cmd, part = fix.step_command(c, speed + plus, jac, shorten=False)
    fixed = fixed + fix.effect(c, part)
    start = c.last
    yield from c.move(cmd, "perturbation", axis=j)
    if c.recovered or not c.coasts_in_view(start, 1.0):
        return False
    f2 = c.last.omega - fixed
    cmd, part = fix.step_command(c, speed - plus, jac, shorten=False)
    fixed = fixed + fix.effect(c, part)

    def update(meas: Measurement) -> int:
        # where the unperturbed trajectory would have been at f2, by quadratic
        # interpolation through the three points on it (t = 0, 1, 3)
        expected = f1 + (meas.omega - fixed - f0) / 3.0
        jac[:, col] = (f2 - expected) / delta
        known[col] = True
        c.adapt(j, jac[:, col])
        return j

    yield from c.move(cmd, "perturbation", axis=j, update=update)
    return not c.recovered


def trajectory_update(c: ServoLoop, jac: np.ndarray, speed: np.ndarray, before: np.ndarray,
                      fixed: np.ndarray) -> Update:
    """The update after a reference move at ``speed``: the columns of the moving axes
    corrected by Broyden's rank-one secant along the speeds (in the perturbation sizes'
    units), so that they reproduce the change seen along the trajectory (``fixed``: the
    fixation part's predicted change, taken out). An axis that moves before its perturbation
    (the initial motion along the optical axis) gets its first estimate so. A change within
    the noise is not used."""
    scale = c.perturbation[list(c.axes)]
    v = speed.copy()

    def update(meas: Measurement) -> int | None:
        change = meas.omega - fixed - before
        if not np.any(v) or np.linalg.norm(change[c.rows]) < NOISE_MARGIN * c.noise_norm:
            return None
        jac[:] += secant_correction(change - jac @ v, v, scale)
        return -1

    return update


def update_speeds(c: ServoLoop, speed: np.ndarray, jac: np.ndarray, known: np.ndarray,
                  horizon: int) -> None:
    """The speeds (in place) that close the error over ``horizon`` moves, within the step
    limits: jointly once every axis has an estimate, else axis by axis (Gauss-Seidel) over
    those that have one, each along that axis alone at the others' speeds."""
    if known.all():
        speed[:] = c.limit(c.solve(jac) / horizon)
        return
    rows = c.rows
    for upd in [i for i in range(len(c.axes)) if known[i]]:
        lj = jac[rows, upd]
        denom = float(lj @ lj)
        if denom > 0:
            others = known.copy()
            others[upd] = False
            rest = c.last.omega[rows] + horizon * (jac[rows][:, others] @ speed[others])
            speed[upd] = -float(lj @ rest) / (horizon * denom)
            lim = c.step_limit[c.axes[upd]]
            speed[upd] = float(np.clip(speed[upd], -lim, lim))
