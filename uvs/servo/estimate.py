"""The two laws by which the servo estimates a Jacobian from its own moves: a column by finite
differences of one deliberate move, and Broyden's rank-one secant update after any move."""

from __future__ import annotations

import numpy as np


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
