"""The two laws by which the servo estimates a Jacobian from its own moves: a column by finite
differences of one deliberate move, and Broyden's rank-one secant update after any move."""

from __future__ import annotations

import numpy as np

from uvs.servo.noise import NOISE_MARGIN
from uvs.vectors import norm

REJECT_RATIO = 5.0  # a secant update whose residual is this many times its change: not made


def difference_column(after: np.ndarray, before: np.ndarray, delta: float) -> np.ndarray:
    """The Jacobian column of an axis moved by ``delta``: ``(after - before) / delta``."""
    return (after - before) / delta


def secant_correction(residual: np.ndarray, step: np.ndarray,
                      scale: np.ndarray | float = 1.0) -> np.ndarray:
    """Broyden's rank-one correction to a Jacobian ``J`` after a move ``step`` whose observed
    change differs from the predicted ``J step`` by ``residual``.

    The least change to ``J`` (in axis units ``step / scale``) that makes it reproduce the
    observed change: ``J + correction`` maps ``step`` onto it exactly.
    """
    unit = step / scale
    return np.outer(residual, unit / scale) / float(unit @ unit)


def dynamic_secant(residual: np.ndarray, step: np.ndarray, scale: np.ndarray,
                   time: float) -> tuple[np.ndarray, np.ndarray]:
    """The dynamic Broyden correction (Piepmeier, McMurray & Lipkin 2004) to ``J`` and to the
    target's own motion term ``b`` (omega's change per unit of time), after a move ``step``
    made in ``time`` whose observed change differs from the predicted ``J step + b time`` by
    ``residual``: the least change to the augmented ``[J, b]`` (against ``[step / scale,
    time]``) that reproduces the observed change. A unit of time weighs as one scale unit of
    motion, so a small move's residual goes mostly to ``b``."""
    unit = step / scale
    weight = float(unit @ unit) + time ** 2
    return np.outer(residual, unit / scale) / weight, residual * (time / weight)


class Secant:
    """Broyden's update after a motion, with its guards, for both timings: in axis units
    normalised by ``scale`` (the perturbation sizes). A motion too small to carry information,
    or whose predicted effect would be lost in the measurement noise, is not used; one whose
    residual is more than ``REJECT_RATIO`` times the observed change (or, tracking, the target's
    own motion over the same time) is rejected and counted in :attr:`rejected`.

    ``drift``, where the target's own motion is estimated, is its term of omega per unit of
    time (one move look-then-move, one second in time), updated in place with the Jacobian by
    the dynamic update; a unit of time weighs as one perturbation size of motion."""

    def __init__(self, scale: np.ndarray, drift: np.ndarray | None = None):
        self.scale, self.drift = scale, drift
        self.rejected = 0  # rejections in a row

    @staticmethod
    def stands_out(jac: np.ndarray, step: np.ndarray, rows: np.ndarray,
                   noise_norm: float) -> bool:
        """Whether the effect ``jac`` predicts of ``step`` on ``rows`` stands NOISE_MARGIN
        times out of one measurement's noise (else an update from it would be the noise's)."""
        return not norm((jac @ step)[rows]) < NOISE_MARGIN * noise_norm

    def update(self, jac: np.ndarray, change: np.ndarray, step: np.ndarray, rows: np.ndarray,
               noise_norm: float, elapsed: float = 1.0) -> int | None:
        """Correct ``jac`` (in place) after ``step`` changed omega by ``change`` in ``elapsed``
        units of time, judged on ``rows``; -1 where it was corrected, else None."""
        drift = self.drift
        if drift is None:
            unit = step / self.scale
            if float(unit @ unit) < 1e-6:
                return None
            if not self.stands_out(jac, step, rows, noise_norm):
                return None  # the motion's effect would be lost in the measurement noise
            residual = change - jac @ step
            size = norm(change[rows])
        else:
            residual = change - jac @ step - drift * elapsed
            size = max(norm(change[rows]),
                       norm(drift[rows]) * elapsed)
        if norm(residual[rows]) > REJECT_RATIO * size:
            self.rejected += 1
            return None
        self.rejected = 0
        if drift is None:
            jac += secant_correction(residual, step, self.scale)
        else:
            d_jac, d_drift = dynamic_secant(residual, step, self.scale, elapsed)
            jac += d_jac
            drift += d_drift
        return -1
