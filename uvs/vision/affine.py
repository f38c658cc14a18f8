"""Affine maps between target and current landmark views, and their differential invariants.

``omega = (div, curl, def1, def2, tx, ty)`` per landmark, with
``M - I = 1/2 [[div + def1, def2 - curl], [def2 + curl, div - def1]]`` (all zero at the target)
and ``(tx, ty)`` the centroid displacement divided by the image width.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvs.layout import AFFINE as LABELS  # noqa: F401 - the names of one block
from uvs.vectors import mean_rows


@dataclass(frozen=True)
class Affine:
    """``current = matrix @ (target - target_centroid) + current_centroid``, in pixels."""

    matrix: np.ndarray  # (2, 2)
    translation: np.ndarray  # (2,) centroid displacement, px


def fixation_point(centroids: Sequence[np.ndarray]) -> np.ndarray:
    """(2,) the fixation point: the mean of the landmarks' (2,) image centroids."""
    return mean_rows(np.asarray(centroids, float))


def affine_from_points(target: np.ndarray, current: np.ndarray) -> Affine:
    """Least-squares affine map from (N, 2) target points to matched (N, 2) current points."""
    target = np.asarray(target, float)
    current = np.asarray(current, float)
    ct, cc = mean_rows(target), mean_rows(current)
    a, b = target - ct, current - cc
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    return Affine(matrix=sol.T, translation=cc - ct)


def invariants(affine: Affine, width: float) -> np.ndarray:
    """(6,) differential invariants of an affine map; translation over the image width."""
    m = affine.matrix
    return np.array([
        m[0, 0] + m[1, 1] - 2.0,
        m[1, 0] - m[0, 1],
        m[0, 0] - m[1, 1],
        m[0, 1] + m[1, 0],
        affine.translation[0] / width,
        affine.translation[1] / width,
    ])


def affine_from_invariants(omega: np.ndarray, width: float) -> Affine:
    """Inverse of :func:`invariants`."""
    div, curl, def1, def2, tx, ty = np.asarray(omega, float)
    m = np.eye(2) + 0.5 * np.array([[div + def1, def2 - curl], [def2 + curl, div - def1]])
    return Affine(matrix=m, translation=np.array([tx, ty]) * width)


