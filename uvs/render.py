"""Analytic image synthesis: exact projected polygons, anti-aliased, into a mono8 image."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from uvs.camera import Intrinsics, project_camera, to_camera
from uvs.landmarks import Landmark

NEAR = 1e-6  # near clipping plane, as a fraction of the landmark's largest depth
SHIFT = 4  # sub-pixel bits for cv2.fillPoly
FOREGROUND = 255


def clip_polygon(poly: np.ndarray, normal: np.ndarray, offset: float) -> np.ndarray:
    """Sutherland-Hodgman: keep the part of a (N, D) polygon where ``poly @ normal >= offset``."""
    if len(poly) == 0:
        return poly
    out = []
    side = poly @ normal - offset
    for i in range(len(poly)):
        j = (i + 1) % len(poly)
        a, b, sa, sb = poly[i], poly[j], side[i], side[j]
        if sa >= 0:
            out.append(a)
        if (sa >= 0) != (sb >= 0):
            t = sa / (sa - sb)
            out.append(a + t * (b - a))
    return np.array(out).reshape(-1, poly.shape[1])


def image_polygon(landmark: Landmark, cam2world: np.ndarray,
                  intrinsics: Intrinsics) -> np.ndarray:
    """(K, 2) pixel polygon of the visible part of a landmark (empty when all is behind)."""
    pc = to_camera(landmark.world_vertices(), cam2world)
    ref = pc[:, 2].mean() if intrinsics.projection == "weak_perspective" else None
    if ref is not None and ref <= 0:
        return np.zeros((0, 2))
    near = NEAR * max(float(np.abs(pc[:, 2]).max()), 1e-12)
    clipped = clip_polygon(pc, np.array([0.0, 0.0, 1.0]), near)
    if len(clipped) < 3:
        return np.zeros((0, 2))
    uv = project_camera(clipped, intrinsics, ref)
    # Clip to a generous box around the image so that fixed-point coordinates cannot overflow.
    margin = 4.0 * max(intrinsics.width, intrinsics.height)
    lo, hi = -margin, margin + max(intrinsics.width, intrinsics.height)
    for axis in (0, 1):
        for sign, bound in ((1.0, lo), (-1.0, -hi)):
            n = np.zeros(2)
            n[axis] = sign
            uv = clip_polygon(uv, n, bound)
    return uv if len(uv) >= 3 else np.zeros((0, 2))


def render(landmarks: Sequence[Landmark], cam2world: np.ndarray,
           intrinsics: Intrinsics) -> np.ndarray:
    """Render landmarks as white polygons on black: (height, width) uint8.

    Pixel (r, c) covers [c - 0.5, c + 0.5] x [r - 0.5, r + 0.5] in image coordinates, so a
    vertex at (u, v) lies at column u, row v. Each pixel's grey level is the polygon's coverage
    of it, from a SUPERSAMPLE x SUPERSAMPLE grid of samples inside the polygon's bounding box
    (cv2's own anti-aliased fill bloats polygons by about half a pixel).
    """
    image = np.zeros((intrinsics.height, intrinsics.width), np.uint8)
    for landmark in landmarks:
        uv = image_polygon(landmark, cam2world, intrinsics)
        if len(uv) == 0:
            continue
        _fill_coverage(image, uv)
    return image


SUPERSAMPLE = 4


def _fill_coverage(image: np.ndarray, uv: np.ndarray) -> None:
    h, w = image.shape
    c0 = max(int(np.floor(uv[:, 0].min() + 0.5)), 0)
    c1 = min(int(np.floor(uv[:, 0].max() + 0.5)) + 1, w)
    r0 = max(int(np.floor(uv[:, 1].min() + 0.5)), 0)
    r1 = min(int(np.floor(uv[:, 1].max() + 0.5)) + 1, h)
    if c1 <= c0 or r1 <= r0:
        return
    s = SUPERSAMPLE
    sub = np.zeros(((r1 - r0) * s, (c1 - c0) * s), np.uint8)
    # sample (k, l) of the grid sits at image ((l + 0.5) / s - 0.5 + c0, (k + 0.5) / s - 0.5 + r0)
    local = (uv - [c0 - 0.5, r0 - 0.5]) * s - 0.5
    fixed = np.round(local * (1 << SHIFT)).astype(np.int32)
    cv2.fillPoly(sub, [fixed], FOREGROUND, lineType=cv2.LINE_4, shift=SHIFT)
    level = cv2.resize(sub, (c1 - c0, r1 - r0), interpolation=cv2.INTER_AREA)
    region = image[r0:r1, c0:c1]
    np.maximum(region, level, out=region)
