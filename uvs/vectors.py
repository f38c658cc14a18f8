"""Small-vector arithmetic of the hot loops: numpy's own operations, so numpy's bits, without
its per-call checks. Pure arithmetic on arrays; nothing here knows a pose or the world, so the
servo may use it."""

from __future__ import annotations

import math

import numpy as np


def norm(v: np.ndarray) -> float:
    """|v| of a 1-D float array: what ``np.linalg.norm`` computes for one (the square root of
    ``v @ v`` of it made contiguous: a strided dot sums in another order), the same bits,
    without its checks (0.8 us against 2.5)."""
    v = v.ravel(order="K")
    return math.sqrt(v.dot(v))


def mean_rows(a: np.ndarray) -> np.ndarray:
    """The mean of a 2-D array's rows: ``a.mean(axis=0)``'s sum and division, the same bits,
    without its checks (1.5 us against 8; a measurement takes several)."""
    return a.sum(axis=0) / len(a)
