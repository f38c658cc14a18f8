"""``perturbation``: the paper's perturbed continuous motion (section 3.2)."""

from __future__ import annotations

from collections.abc import Generator, Iterator

import numpy as np

from uvs.records import Measurement, Move
from uvs.servo.fixation import Fixation
from uvs.servo.loop import ServoLoop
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
    if abs(div) < c.config.tolerance:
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

    Speeds are updated per axis (Gauss-Seidel): the speed of an axis is the least-squares
    solution, along that axis alone, of "the appearance predicted after one cycle (H moves) at
    the other axes' speeds is the target". Spreading the move over the H moves until the axis
    is re-estimated is what keeps it from overshooting (a speed set to the whole required move
    and repeated on every move overshoots by H times). After each axis' three moves every axis
    with an estimate is swept once more with the latest omega: updating only the estimated
    axis left a lag that made the camera oscillate about the target (measured on fig3a when
    the sweep was added, about five times fewer moves with it; the bench's current figures
    are in the README). Perturbations shrink with the remaining error so that the camera can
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
            delta = sign * perturbation_size(c, j, jac[:, col] if known[col] else None, FRACTION)
            if not (yield from probe(c, fix, speed, jac, known, col, delta)):
                speed *= 0.5  # the trajectory lost sight of a landmark: slow down, start over
                continue
            gauss_seidel(c, speed, jac, known, horizon)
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
    yield from c.move(cmd, "perturbation", axis=j, note="reference")
    if c.recovered:
        return False
    f1 = c.last.omega - fixed
    cmd, part = fix.step_command(c, speed + plus, jac, shorten=False)
    fixed = fixed + fix.effect(c, part)
    yield from c.move(cmd, "perturbation", axis=j)
    if c.recovered:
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


def gauss_seidel(c: ServoLoop, speed: np.ndarray, jac: np.ndarray, known: np.ndarray,
                 horizon: int) -> None:
    """One Gauss-Seidel sweep of the speeds (in place) over every axis with an estimate: each
    the least-squares speed, along that axis alone, that brings the appearance predicted after
    ``horizon`` moves at the other axes' speeds to the target, within its step limit."""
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
