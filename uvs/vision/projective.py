"""Projective appearance: the homography between a landmark's target and current views, as
eight parameters ``(div, curl, def1, def2, tx, ty, px, py)``, all zero at the target.

Image coordinates are taken relative to the target view's vertex centroid ``c`` and divided by
the image width ``W``: ``x = (u_target - c) / W``, ``y = (u_current - c) / W``. The homography,
scaled so that ``H[2, 2] = 1``, is

    y = (A x + t) / (p . x + 1),    H = [[A, t], [p^T, 1]].

At the centroid (``x = 0``) the current image point is ``c + W t`` and the map's derivative is
``M = A - t p^T``: the first six parameters are the affine invariants of ``(M, W t)`` (for an
affine ``H`` exactly today's omega; near the target div, curl, def1, def2 agree to second
order, while tx, ty, the image of the target centroid rather than the mean of the current
vertices, agree to first order), and ``(px, py) = g s p``: the perspective row in
width-normalised coordinates times the landmark's spread ``s`` (the RMS distance of its target
view from its centroid, over the image width) and a gain ``g`` (the spec's ``perspective_gain``,
by default ``PERSPECTIVE_GAIN``, carried by the feature layout and the log's metadata).

Why ``s p`` and not ``p``: ``p . x`` is the relative change of scale across the landmark, so
``s p`` is dimensionless like div and def, and pixel noise disturbs it as much as it disturbs
them (``p`` alone carries ``1 / s`` times more noise: with it, broyden at 0.5 px succeeded in
66% / 20% of fig3a / fig3b starts; with ``s p``, 100% / 100%).

Why a gain of 2.5 times that: near a landmark's weak-perspective mirror viewpoint the six
affine parameters are nearly met by a move towards the mirror, and only ``px, py`` tell the two
apart. At unit gain they are small beside the others (|px, py| 0.12-0.15 against |omega|
0.47-1.31 at the fig6a positions of z = -5 that pointed away) and the least-squares step
followed the six: 6.3% / 1.6% / 0% of fig6a's movement field at z = -5 / -10 / -15 pointed away
from the target; at gain 2 1.1% / 0% / 0%, at 2.5 none (fig6b none at gains 1, 2.5 and 3;
``python benchmarks/quiver_away.py --gain G``). Their noise grows by the gain as well,
which weighting by noise (``servo.weighting``, on by default with projective appearance) takes
back off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uvs.layout import PERSPECTIVE_GAIN
from uvs.vision.affine import Affine, affine_from_invariants, affine_from_points, invariants


@dataclass(frozen=True)
class Homography:
    """``H`` (3, 3, ``H[2, 2] = 1``) in the width-normalised coordinates about ``centre``."""

    matrix: np.ndarray
    centre: np.ndarray  # (2,) target view centroid, px
    width: float
    spread: float  # RMS distance of the target view from its centroid, over the width

    def apply(self, target: np.ndarray) -> np.ndarray:
        """Current-image pixel positions of (N, 2) target-image pixel positions."""
        x = (np.asarray(target, float) - self.centre) / self.width
        h = np.column_stack([x, np.ones(len(x))]) @ self.matrix.T
        return h[:, :2] / h[:, 2:] * self.width + self.centre


def normalise(pixel_homography: np.ndarray, centre: np.ndarray, width: float) -> np.ndarray:
    """A pixel-to-pixel homography in the width-normalised coordinates about ``centre``."""
    s = np.array([[width, 0.0, centre[0]], [0.0, width, centre[1]], [0.0, 0.0, 1.0]])
    h = np.linalg.inv(s) @ pixel_homography @ s
    return h / h[2, 2]


def homography_from_points(target: np.ndarray, current: np.ndarray,
                           width: float) -> Homography:
    """Homography from (N >= 4, 2) target points to matched current points: the normalised
    DLT, exact for exact points. (A Gauss-Newton step on the reprojection error after it changed
    the residual of 0.5 px noise by 0.02% and doubled the cost: left out.)

    Written out rather than ``cv2.findHomography``: OpenCV's refinement stops at about 1e-5 px
    on exact points, a floor far above the 1e-8 in omega the servo reaches."""
    target = np.asarray(target, float)
    current = np.asarray(current, float)
    centre = target.mean(axis=0)
    x = (target - centre) / width
    y = (current - centre) / width
    scale = max(float(np.sqrt((x ** 2).sum(axis=1).mean())), 1e-12)  # x spread ~ 1 for DLT
    xs, ys = x / scale, y / scale
    n = len(x)
    rows = np.zeros((2 * n, 9))
    ones = np.ones(n)
    rows[0::2, 0:3] = np.column_stack([xs, ones])
    rows[0::2, 6:9] = -ys[:, :1] * np.column_stack([xs, ones])
    rows[1::2, 3:6] = np.column_stack([xs, ones])
    rows[1::2, 6:9] = -ys[:, 1:] * np.column_stack([xs, ones])
    h = np.linalg.svd(rows)[2][-1].reshape(3, 3)
    d = np.diag([scale, scale, 1.0])
    h = d @ h @ np.linalg.inv(d)  # back from the spread-normalised coordinates
    h = h / h[2, 2]
    return Homography(h, centre, width, float(np.sqrt((x ** 2).sum(axis=1).mean())))


def projective_invariants(hom: Homography, gain: float) -> np.ndarray:
    """(8,) ``div, curl, def1, def2, tx, ty, px, py`` of a homography, px, py at ``gain``."""
    h = hom.matrix
    a, t, p = h[:2, :2], h[:2, 2], h[2, :2]
    m = a - np.outer(t, p)
    return np.concatenate([invariants(Affine(m, t * hom.width), hom.width),
                           gain * hom.spread * p])


def homography_from_invariants(omega: np.ndarray, centre: np.ndarray, width: float,
                               spread: float, gain: float) -> Homography:
    """Inverse of :func:`projective_invariants`."""
    omega = np.asarray(omega, float)
    aff = affine_from_invariants(omega[:6], width)
    t, p = aff.translation / width, omega[6:8] / (gain * spread)
    a = aff.matrix + np.outer(t, p)
    return Homography(np.block([[a, t[:, None]], [p[None, :], np.ones((1, 1))]]),
                      np.asarray(centre, float), width, spread)


def appearance_of(target: np.ndarray, current: np.ndarray, width: float,
                  appearance: str = "affine", gain: float = PERSPECTIVE_GAIN) -> np.ndarray:
    """One landmark's omega block from matched points: the 6 affine invariants, or the 8
    projective parameters of the fitted homography (px, py at ``gain``)."""
    if appearance == "projective":
        return projective_invariants(homography_from_points(target, current, width), gain)
    return invariants(affine_from_points(target, current), width)
