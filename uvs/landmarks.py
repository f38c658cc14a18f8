"""Planar polygon landmarks: vertices in their own plane, placed by a ``plane2world`` pose."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uvs.geometry import apply


@dataclass(frozen=True)
class Landmark:
    """A planar polygon: (N, 2) vertices in its plane and the (4, 4) ``plane2world`` pose."""

    vertices: np.ndarray
    plane2world: np.ndarray

    def world_vertices(self) -> np.ndarray:
        """(N, 3) vertices in the world frame."""
        v = np.column_stack([self.vertices, np.zeros(len(self.vertices))])
        return apply(self.plane2world, v)

    @property
    def normal(self) -> np.ndarray:
        return self.plane2world[:3, 2].copy()


def polygon_area(vertices: np.ndarray) -> float:
    """Signed area of a (N, 2) polygon (shoelace)."""
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
