"""The outline of a landmark's image region as a polygon, for drawing over the image (omega
comes from the region's moments, never from this polygon)."""

from __future__ import annotations

import cv2
import numpy as np

UPSAMPLE = 2  # the iso-line is traced on the image interpolated to half a pixel
SIMPLIFY_PX = 0.5  # Douglas-Peucker tolerance of the polygon, px
SMOOTH_PX = 0.8  # Gaussian sigma of the smoothing before the iso-line is traced, px


def iso_outline(image: np.ndarray, component: np.ndarray, origin: tuple[int, int],
                level: float, bright: bool) -> np.ndarray:
    """(K, 2) pixel positions (pixel centres at integers) of the outer boundary of a region
    where the image crosses grey ``level``: the iso-line of the smoothed, bilinearly
    interpolated image (traced at 1 / UPSAMPLE px) about the 0/1 ``component`` mask, whose
    top-left pixel is at ``origin``; simplified to within SIMPLIFY_PX. Empty (0, 2) if
    nothing is found.

    A region's thresholded pixels lie up to a pixel inside its edge; the iso-line at the level
    midway between the landmark's grey and its surround's is where the edge is. The image is
    smoothed a little first so that sensor noise does not fray the line (a straight edge's
    midway crossing stays where it is under a symmetric blur).
    """
    h, w = component.shape
    x0, y0 = max(origin[0] - 4, 0), max(origin[1] - 4, 0)
    x1, y1 = min(origin[0] + w + 4, image.shape[1]), min(origin[1] + h + 4, image.shape[0])
    if x1 <= x0 or y1 <= y0:
        return np.zeros((0, 2))
    crop = cv2.GaussianBlur(image[y0:y1, x0:x1].astype(np.float32), (0, 0), SMOOTH_PX)
    up = cv2.resize(crop, None, fx=UPSAMPLE, fy=UPSAMPLE, interpolation=cv2.INTER_LINEAR)
    inside = (up >= level) if bright else (up <= level)
    # only about this component: its mask grown by two pixels, at the same resolution
    near = np.zeros((y1 - y0, x1 - x0), np.uint8)
    cy, cx = origin[1] - y0, origin[0] - x0
    near[max(cy, 0):cy + h, max(cx, 0):cx + w] = component[max(-cy, 0):y1 - y0 - cy,
                                                           max(-cx, 0):x1 - x0 - cx]
    near = cv2.dilate(near, np.ones((5, 5), np.uint8))
    near = cv2.resize(near, None, fx=UPSAMPLE, fy=UPSAMPLE, interpolation=cv2.INTER_NEAREST)
    mask = (inside & (near > 0)).astype(np.uint8)
    found, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not found:
        return np.zeros((0, 2))
    biggest = max(found, key=cv2.contourArea)
    simple = cv2.approxPolyDP(biggest, SIMPLIFY_PX * UPSAMPLE, True).reshape(-1, 2)
    # an upsampled pixel u has its centre at (u + 0.5) / UPSAMPLE - 0.5 of the image's pixels
    return (simple.astype(float) + 0.5) / UPSAMPLE - 0.5 + np.array([x0, y0], float)
