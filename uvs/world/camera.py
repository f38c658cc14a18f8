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
    distortion: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)  # OpenCV k1, k2, p1, p2, k3

    @property
    def distorted(self) -> bool:
        return any(self.distortion)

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
        if not intrinsics.distorted:
            return intrinsics.focal_length * pc[:, :2] / z[:, None] + intrinsics.principal_point
        xy = distort(pc[:, :2] / z[:, None], intrinsics.distortion)
    return intrinsics.focal_length * xy + intrinsics.principal_point


def distort(xy: np.ndarray, coefficients: tuple[float, ...]) -> np.ndarray:
    """OpenCV's radial-tangential model on (N, 2) normalised image coordinates."""
    k1, k2, p1, p2, k3 = coefficients
    x, y = xy[:, 0], xy[:, 1]
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    return np.column_stack([x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
                            y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y])


def radial_fold(coefficients: tuple[float, ...], r_max: float) -> float | None:
    """The smallest normalised radius in (0, r_max] where the radial distortion stops
    increasing with the radius (the image folds over), or None."""
    k1, k2, _p1, _p2, k3 = coefficients
    r = np.linspace(0.0, r_max, 2001)[1:]
    r2 = r * r
    slope = 1.0 + 3 * k1 * r2 + 5 * k2 * r2 ** 2 + 7 * k3 * r2 ** 3
    bad = np.flatnonzero(slope <= 0)
    return float(r[bad[0]]) if bad.size else None


def depths(points_world: np.ndarray, cam2world: np.ndarray) -> np.ndarray:
    """(N,) depth of each world point along the optical axis."""
    return to_camera(points_world, cam2world)[:, 2]


def in_front(points_world: np.ndarray, cam2world: np.ndarray) -> bool:
    """Every point strictly in front of the camera (positive depth)."""
    return bool((depths(points_world, cam2world) > 0).all())


def in_image(uv: np.ndarray, intrinsics: Intrinsics) -> bool:
    """Every (N, 2) pixel position inside the image: pixel centres are at integers, so the
    image spans -0.5 .. width - 0.5 and -0.5 .. height - 0.5."""
    high = np.array([intrinsics.width - 0.5, intrinsics.height - 0.5])
    return not bool(np.any((uv < -0.5) | (uv > high)))
