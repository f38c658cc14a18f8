"""Textured landmarks in the simulator: the texture mapped onto the landmark's plane by the
exact homography of the plane (the four corners of its box projected), minified over a
pyramid and a Gaussian prefilter of the remaining scale so that it does not alias, sampled
bilinearly, and composited by the polygon's exact coverage."""

from __future__ import annotations

import cv2
import numpy as np

from uvs.world.camera import Intrinsics, project_camera, to_camera
from uvs.world.landmarks import Landmark

MIN_SIZE = 8  # px a side: a smaller texture is refused


def texture_corners(landmark: Landmark) -> np.ndarray:
    """(4, 3) world corners of the texture's box: top-left, top-right, bottom-right,
    bottom-left of the image (its first row at the polygon's largest y in the plane)."""
    lo, hi = landmark.vertices.min(axis=0), landmark.vertices.max(axis=0)
    plane = np.array([[lo[0], hi[1]], [hi[0], hi[1]], [hi[0], lo[1]], [lo[0], lo[1]]])
    homog = np.column_stack([plane, np.zeros(4), np.ones(4)])
    return (landmark.plane2world @ homog.T).T[:, :3]


def texture_homography(landmark: Landmark, cam2world: np.ndarray, intrinsics: Intrinsics,
                       texture: np.ndarray) -> np.ndarray | None:
    """(3, 3) texture px -> image px, or None when the box is not wholly in front."""
    pc = to_camera(texture_corners(landmark), cam2world)
    if pc[:, 2].min() <= 0:
        return None
    ref = pc[:, 2].mean() if intrinsics.projection == "weak_perspective" else None
    uv = project_camera(pc, intrinsics, ref)
    h, w = texture.shape
    src = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [w - 0.5, h - 0.5], [-0.5, h - 0.5]])
    return cv2.getPerspectiveTransform(src.astype(np.float32), uv.astype(np.float32))


def textured(landmark: Landmark, cam2world: np.ndarray, intrinsics: Intrinsics,
             box: tuple[int, int, int, int]) -> np.ndarray | None:
    """The texture as the camera sees it over ``box`` (r0, c0, rows, cols) of the image,
    float32 grey levels; None when it cannot be mapped."""
    texture = landmark.texture
    assert texture is not None
    hom = texture_homography(landmark, cam2world, intrinsics, texture)
    if hom is None:
        return None
    # minify: halve the texture while one of its pixels spans under half an image pixel (a
    # pixel of the halved level sits at 2 i + 0.5 of the level before: cv2.pyrDown)
    level: np.ndarray = texture.astype(np.float32)
    corners = _apply(hom, np.array([[-0.5, -0.5], [level.shape[1] - 0.5, -0.5],
                                    [level.shape[1] - 0.5, level.shape[0] - 0.5],
                                    [-0.5, level.shape[0] - 0.5]]))
    scale = np.sqrt(abs(_area(corners)) / level.size)
    down = np.array([[2.0, 0.0, 0.5], [0.0, 2.0, 0.5], [0.0, 0.0, 1.0]])
    while scale < 0.5 and min(level.shape) >= 2 * MIN_SIZE:
        level = cv2.pyrDown(level)
        hom = hom @ down
        scale *= 2.0
    if scale < 1.0:  # the rest of the minification prefiltered (a Gaussian of that width)
        level = cv2.GaussianBlur(level, (0, 0), 0.5 * np.sqrt(1.0 / scale ** 2 - 1.0) + 1e-3)
    r0, c0, rows, cols = box
    to_box = np.array([[1.0, 0.0, -c0], [0.0, 1.0, -r0], [0.0, 0.0, 1.0]]) @ hom
    return cv2.warpPerspective(level, to_box, (cols, rows), flags=cv2.INTER_LINEAR,
                               borderMode=cv2.BORDER_REPLICATE)


def _apply(hom: np.ndarray, points: np.ndarray) -> np.ndarray:
    p = np.column_stack([points, np.ones(len(points))]) @ hom.T
    return p[:, :2] / p[:, 2:]


def _area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
