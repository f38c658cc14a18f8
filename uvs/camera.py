"""Pinhole camera: intrinsics, perspective and weak-perspective projection."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uvs.geometry import apply, invert


@dataclass(frozen=True)
class Intrinsics:
    """Image size (px), focal length (px) and projection model; principal point at the centre."""

    width: int
    height: int
    focal_length: float
    projection: str = "perspective"  # perspective | weak_perspective

    @property
    def principal_point(self) -> np.ndarray:
        return np.array([self.width / 2.0, self.height / 2.0])


def to_camera(points_world: np.ndarray, cam2world: np.ndarray) -> np.ndarray:
    """(N, 3) world points in the camera frame."""
    return apply(invert(cam2world), np.asarray(points_world, float))


def project(points_world: np.ndarray, cam2world: np.ndarray, intrinsics: Intrinsics,
            reference_depth: float | None = None) -> np.ndarray:
    """Project (N, 3) world points to (N, 2) pixel coordinates.

    Under ``weak_perspective`` every point is divided by one reference depth: ``reference_depth``
    if given, otherwise the depth of the points' centroid (one landmark is one rigid group).
    Points at or behind the camera give non-finite results under perspective; callers check
    visibility with :func:`depths` first.
    """
    pc = to_camera(points_world, cam2world)
    return project_camera(pc, intrinsics, reference_depth)


def project_camera(pc: np.ndarray, intrinsics: Intrinsics,
                   reference_depth: float | None = None) -> np.ndarray:
    """Project (N, 3) camera-frame points to (N, 2) pixels."""
    if intrinsics.projection == "weak_perspective":
        z = np.full(len(pc), pc[:, 2].mean() if reference_depth is None else reference_depth)
    else:
        z = pc[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = intrinsics.focal_length * pc[:, :2] / z[:, None]
    return uv + intrinsics.principal_point


def depths(points_world: np.ndarray, cam2world: np.ndarray) -> np.ndarray:
    """(N,) depth of each world point along the optical axis."""
    return to_camera(points_world, cam2world)[:, 2]
