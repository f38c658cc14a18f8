"""Planar polygon landmarks: vertices in their own plane, placed by a ``plane2world`` pose."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from uvs.geometry import apply


@dataclass(frozen=True, eq=False)
class Landmark:
    """A planar polygon: (N, 2) vertices in its plane and the (4, 4) ``plane2world`` pose.

    ``texture`` (grey uint8, optional) fills the polygon: the image spans the polygon's
    bounding box in its plane, its first row at the box's largest y (see
    :func:`uvs.world.texture.texture_corners`)."""

    vertices: np.ndarray
    plane2world: np.ndarray
    texture: np.ndarray | None = None

    def world_vertices(self) -> np.ndarray:
        """(N, 3) vertices in the world frame (computed once; the landmark is frozen)."""
        return self._world.copy()

    @cached_property
    def _world(self) -> np.ndarray:
        v = np.column_stack([self.vertices, np.zeros(len(self.vertices))])
        return apply(self.plane2world, v)

    @property
    def normal(self) -> np.ndarray:
        return self.plane2world[:3, 2].copy()

    def side(self, cam2world: np.ndarray) -> int:
        """Which side of its (two-sided) plane the camera is on: +1, -1, or 0 edge-on."""
        offset = float((cam2world[:3, 3] - self.plane2world[:3, 3]) @ self.plane2world[:3, 2])
        scale = max(1.0, float(np.linalg.norm(cam2world[:3, 3])))
        return 0 if abs(offset) <= 1e-9 * scale else (1 if offset > 0 else -1)


def centroid(landmarks) -> np.ndarray:
    """(3,) mean of the landmarks' vertex centroids in the world (each landmark counts once)."""
    return np.mean([lm.world_vertices().mean(axis=0) for lm in landmarks], axis=0)


def polygon_area(vertices: np.ndarray) -> float:
    """Signed area of a (N, 2) polygon (shoelace)."""
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _pie(sweep_deg: float = 270.0, segments: int = 36) -> np.ndarray:
    angles = np.radians(np.linspace(0.0, sweep_deg, segments + 1))
    return np.vstack([[0.0, 0.0], np.column_stack([np.cos(angles), np.sin(angles)])])


# Shapes with no affine symmetry, so that their contour moments fix the affine map.
PRESETS: dict[str, np.ndarray] = {
    "l_shape": np.array([[0, 0], [3, 0], [3, 1], [1, 1], [1, 2.5], [0, 2.5]], float),
    "pie270": _pie(),
    "irregular": np.array([[0, 0], [5.5, -0.8], [7, 2.5], [4, 3], [4.5, 5.5], [1, 6],
                           [-1, 3]], float),
}


def preset_vertices(name: str, size: float) -> np.ndarray:
    """(N, 2) vertices of a preset, centred on its area centroid, largest dimension ``size``."""
    v = PRESETS[name]
    x, y = v[:, 0], v[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = cross.sum() / 2.0
    cx = ((x + np.roll(x, -1)) * cross).sum() / (6.0 * area)
    cy = ((y + np.roll(y, -1)) * cross).sum() / (6.0 * area)
    v = v - [cx, cy]
    return v * (size / float(np.ptp(v, axis=0).max()))


def carry(landmarks: list[Landmark], carried: list[tuple[int, np.ndarray]],
          end2world: np.ndarray) -> list[Landmark]:
    """``landmarks`` with those on an arm's end link (index, ``plane2end``) placed where the
    end link is (eye-to-hand)."""
    out = list(landmarks)
    for i, plane2end in carried:
        out[i] = Landmark(out[i].vertices, end2world @ plane2end)
    return out
