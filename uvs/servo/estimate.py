"""The two laws by which the servo estimates a Jacobian from its own moves: a column by finite
differences of one deliberate move, and Broyden's rank-one secant update after any move."""

from __future__ import annotations

import numpy as np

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
