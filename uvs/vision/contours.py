"""Landmark regions in images: extraction, tracking, and omega from their moments.

No point correspondences and no ground truth: regions are found by thresholding, matched to the
target view's regions by affine-invariant moment signatures on the first frame and tracked by
centroid and area afterwards; each affine map comes from :mod:`uvs.moments`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np

from uvs.errors import TargetViewError
from uvs.layout import PERSPECTIVE_GAIN
from uvs.records import Measurement
from uvs.vision.affine import Affine, fixation_point, invariants
from uvs.vision.align import TargetRegion
from uvs.vision.moments import (
    AffineEstimate,
    Moments,
    affine_from_moments,
    complex_moments,
    image_moments,
    whitening,
)
from uvs.vision.outline import iso_outline
from uvs.vision.projective import Homography, normalise, projective_invariants

THRESHOLD = 128
MARGIN = 3  # px around a component that still count as its (anti-aliased, blurred) edge
MIN_AREA = 20  # px: smaller components are noise
WINDOW = 0.5  # a tracked frame is looked at around the last regions, by this of their size ...
WINDOW_PX = 24  # ... and at least this many px (the whole image when a region reaches past)


@dataclass(frozen=True)
class Region:
    moments: Moments
    touches_border: bool
    box: tuple[int, int, int, int] = (0, 0, 0, 0)  # x0, y0, x1, y1 of ``near``, px
    near: np.ndarray | None = None  # the component and its MARGIN border, as a 0/1 mask
    contrast: float = 0.0  # |foreground - background| grey, where the tracker measured it
    grey: float = float("nan")  # the foreground's median grey, where the tracker measured it
    component: np.ndarray | None = None  # the thresholded component itself (0/1, at ``box``)

    @cached_property
    def white(self) -> np.ndarray:
        """(2, 2) whitening transform of the region (:func:`~uvs.vision.moments.whitening`)."""
        return whitening(self.moments)

    @cached_property
    def whitened(self) -> np.ndarray:
        """(7,) complex moments c_pq of the whitened region."""
        return complex_moments(self.moments, self.white)

    @property
    def signature(self) -> np.ndarray:
        """|c_pq| of the whitened region: affine invariant."""
        return np.abs(self.whitened)


def affine_between(target: Region, current: Region) -> AffineEstimate:
    """:func:`~uvs.vision.moments.affine_from_moments` from the ``target`` region to the
    ``current`` one, with the whitenings and complex moments each region keeps."""
    return affine_from_moments(target.moments, current.moments,
                               target_whitened=target.whitened, current_whitened=current.whitened,
                               whitenings=(target.white, current.white))


def corners(box: tuple[int, int, int, int], offset: np.ndarray) -> np.ndarray:
    """(4, 2) corners of a region's box (x0, y0, x1, y1, exclusive ends) in the camera's frame:
    the extent the servo keeps in view."""
    x0, y0, x1, y1 = box
    return np.array([[x0, y0], [x1 - 1, y0], [x1 - 1, y1 - 1], [x0, y1 - 1]], float) - offset


def frame_size(inset: tuple[int, int, int, int] | None,
               shape: tuple[int, ...]) -> tuple[int, int]:
    """(width, height) of the camera's frame: the inset of a padded canvas, or the image."""
    if inset is None:
        return int(shape[1]), int(shape[0])
    return inset[2] - inset[0], inset[3] - inset[1]


def label(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The 8-connected components of a 0/1 mono8 mask: its labels (0 the background), as
    ``cv2.connectedComponentsWithStats`` gives them, and every label's area (int32, as cv2
    counts them), without cv2's statistics pass (four times the labelling's cost here): the
    labels as uint16 where they fit, counted by cv2's histogram; the components' boxes come
    from :func:`box_of` where they are needed."""
    h, w = mask.shape
    fits = ((h + 1) // 2) * ((w + 1) // 2) < 65535  # every label a mask can have is uint16
    n, labels = cv2.connectedComponents(mask, connectivity=8,
                                        ltype=cv2.CV_16U if fits else cv2.CV_32S)
    if n >= 65535:
        return labels, np.bincount(labels.ravel(), minlength=n).astype(np.int32)
    labels = labels.astype(np.uint16, copy=False)  # as uint16 after all: cv2 counts them
    return labels, cv2.calcHist([labels], [0], None, [n], [0, n]).ravel().astype(np.int32)


def box_of(labels: np.ndarray, i: int) -> tuple[int, int, int, int]:
    """(x, y, width, height) of component ``i`` of ``labels`` (as cv2's statistics give it)."""
    x, y, w, h = cv2.boundingRect((labels == i).view(np.uint8))
    return x, y, w, h


def extract_regions(image: np.ndarray, count: int,
                    inset: tuple[int, int, int, int] | None = None) -> list[Region]:
    """The ``count`` largest bright regions of a mono8 image (fewer if fewer are found).

    ``inset`` (x0, y0, x1, y1) is the camera's real frame inside a padded canvas: a region
    reaching outside it touches the border.
    """
    return _regions(image, count, inset, None) or []


def regions_in(image: np.ndarray, count: int, inset: tuple[int, int, int, int] | None,
               window: tuple[int, int, int, int]) -> list[Region] | None:
    """:func:`extract_regions` looking only in ``window`` (x0, y0, x1, y1), or None when it
    holds no bright pixel or one within a region's margin of its edge (a region may reach
    past it: look at the whole image). The regions are those of the whole image whenever the
    rest of it is dark."""
    return _regions(image, count, inset, window)


def _regions(image: np.ndarray, count: int, inset: tuple[int, int, int, int] | None,
             window: tuple[int, int, int, int] | None) -> list[Region] | None:
    h, w = image.shape
    wx, wy = (0, 0) if window is None else window[:2]
    crop = image if window is None else image[wy:window[3], wx:window[2]]
    mask = cv2.threshold(crop, THRESHOLD - 1, 1, cv2.THRESH_BINARY)[1]  # >= THRESHOLD
    x, y, bw, bh = cv2.boundingRect(mask)
    if bw == 0 or bh == 0:
        return [] if window is None else None
    if window is not None:
        edge = MARGIN + 1  # a region's box reaches this far past its pixels
        mh, mw = mask.shape
        if ((x < edge and wx > 0) or (y < edge and wy > 0)
                or (x + bw > mw - edge and window[2] < w)
                or (y + bh > mh - edge and window[3] < h)):
            return None
        x, y = x + wx, y + wy
    sub = mask[y - wy:y - wy + bh, x - wx:x - wx + bw]
    labels, areas = label(sub)
    order = [int(i) for i in np.argsort(-areas[1:]) + 1 if areas[i] >= MIN_AREA][:count]
    frame = inset or (0, 0, w, h)
    kernel = np.ones((2 * MARGIN + 1, 2 * MARGIN + 1), np.uint8)
    out = []
    for i in order:
        cx, cy, cw, ch = box_of(labels, i)
        x0, y0 = max(x + cx - MARGIN, 0), max(y + cy - MARGIN, 0)
        x1, y1 = min(x + cx + cw + MARGIN, w), min(y + cy + ch + MARGIN, h)
        local = np.zeros((y1 - y0, x1 - x0), np.uint8)
        ly0, lx0 = y0 - y, x0 - x
        lab = labels[max(ly0, 0):ly0 + (y1 - y0), max(lx0, 0):lx0 + (x1 - x0)]
        local[max(-ly0, 0):max(-ly0, 0) + lab.shape[0],
              max(-lx0, 0):max(-lx0, 0) + lab.shape[1]] = lab == i
        near = cv2.dilate(local, kernel)
        weights = image[y0:y1, x0:x1].astype(float) * near / 255.0
        m = image_moments(weights, origin=(float(x0), float(y0)))
        touches = (x + cx <= frame[0] or y + cy <= frame[1] or x + cx + cw >= frame[2]
                   or y + cy + ch >= frame[3])
        out.append(Region(m, bool(touches), (int(x0), int(y0), int(x1), int(y1)), near,
                          component=local))
    return out


def _match_signatures(a: list[Region], b: list[Region]) -> np.ndarray:
    """Assignment of regions b to regions a by affine-invariant signatures."""
    sa = np.log(np.array([r.signature for r in a]) + 1e-3)
    sb = np.log(np.array([r.signature for r in b]) + 1e-3)
    return _assign(np.abs(sa[:, None, :] - sb[None, :, :]).sum(axis=2))


def _match_tracks(previous: list[Region], current: list[Region]) -> np.ndarray:
    """Assignment by centroid distance (in units of the region's size) and log-area change."""
    cost = np.zeros((len(previous), len(current)))
    for i, p in enumerate(previous):
        size = np.sqrt(p.moments.area)
        for j, c in enumerate(current):
            d = np.linalg.norm(c.moments.centroid - p.moments.centroid) / size
            cost[i, j] = d + abs(np.log(c.moments.area / p.moments.area))
    return _assign(cost)


def _assign(cost: np.ndarray) -> np.ndarray:
    """Each row's column in the least-cost assignment (scipy's ``linear_sum_assignment``):
    one landmark's is its one region, without the solver or scipy's import (0.5-0.6 s of a
    process)."""
    if cost.shape == (1, 1) and np.isfinite(cost[0, 0]):
        return np.zeros(1, np.intp)
    from scipy.optimize import linear_sum_assignment

    rows, cols = linear_sum_assignment(cost)
    return cols[np.argsort(rows)]


class ContourFeatures:
    """Omega of each landmark from images: the target view is recorded from a target image."""

    def __init__(self, target_image: np.ndarray, count: int, width: int,
                 inset: tuple[int, int, int, int] | None = None, bounded: bool = True,
                 appearance: str = "affine", gain: float = PERSPECTIVE_GAIN):
        self.count, self.width, self.inset, self.bounded = count, width, inset, bounded
        self.appearance, self.gain = appearance, gain
        regions = extract_regions(target_image, count, inset)
        if len(regions) < count:
            raise TargetViewError(f"the target image shows {len(regions)} landmark region(s), "
                             f"expected {count}")
        self.target = regions  # landmark i is the i-th largest region of the target view
        self.aligners = [TargetRegion(target_image, r.box, r.near) for r in regions] \
            if appearance == "projective" else []
        self.previous: list[Region] | None = None
        self.offset = np.array(inset[:2], float) if inset else np.zeros(2)
        self._target_image = target_image
        self._image: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the last frame's regions: the next frame is matched by signature."""
        self.previous = None

    def measure(self, image: np.ndarray) -> Measurement:
        self._image = None  # no outlines to draw unless this image is measured
        window = self._window(image.shape)
        regions = None if window is None else regions_in(image, self.count, self.inset, window)
        if regions is None or len(regions) < self.count:
            regions = extract_regions(image, self.count, self.inset)
        if len(regions) < self.count:
            return Measurement(np.zeros(0), ok=False,
                               reason=f"found {len(regions)} landmark region(s) of {self.count}")
        if self.previous is None:
            order = _match_signatures(self.target, regions)
        else:
            order = _match_tracks(self.previous, regions)
        current = [regions[j] for j in order]
        omega = []
        for i, (t, c) in enumerate(zip(self.target, current, strict=True)):
            if self.bounded and c.touches_border:
                return Measurement(np.zeros(0), ok=False,
                                   reason=f"landmark {i} is partly outside the image")
            est = affine_between(t, c)
            if not est:
                return Measurement(np.zeros(0), ok=False, reason=f"landmark {i}: {est.reason}")
            if not self.aligners:
                omega.append(invariants(Affine(est.matrix, est.translation), self.width))
                continue
            ct, cc = t.moments.centroid, c.moments.centroid
            initial = np.eye(3)
            initial[:2, :2], initial[:2, 2] = est.matrix, cc - est.matrix @ ct
            fit = self.aligners[i].align(image, initial)
            if not fit:
                return Measurement(np.zeros(0), ok=False, reason=f"landmark {i}: {fit.reason}")
            assert fit.matrix is not None
            spread = float(np.sqrt((t.moments.mu[2, 0] + t.moments.mu[0, 2])
                                   / t.moments.area)) / self.width
            omega.append(projective_invariants(Homography(
                normalise(fit.matrix, ct, self.width), ct, self.width, spread), self.gain))
        self.previous = current
        point = fixation_point([c.moments.centroid for c in current]) - self.offset
        target = fixation_point([t.moments.centroid for t in self.target]) - self.offset
        self._image = image
        return Measurement(np.concatenate(omega), fixation_point=point, fixation_target=target,
                           extents=tuple(corners(c.box, self.offset) for c in current),
                           target_extents=tuple(corners(t.box, self.offset)
                                                for t in self.target),
                           image_size=frame_size(self.inset, image.shape))

    def _window(self, shape: tuple[int, ...]) -> tuple[int, int, int, int] | None:
        """Where the landmarks' regions can be in the next image: around the last ones, by
        WINDOW of their size and at least WINDOW_PX."""
        if self.previous is None:
            return None
        h, w = shape[:2]
        boxes = np.array([r.box for r in self.previous])
        size = float(np.max(boxes[:, 2:] - boxes[:, :2]))
        grow = int(max(WINDOW * size, WINDOW_PX))
        return (max(int(boxes[:, 0].min()) - grow, 0), max(int(boxes[:, 1].min()) - grow, 0),
                min(int(boxes[:, 2].max()) + grow, w), min(int(boxes[:, 3].max()) + grow, h))

    def window(self) -> tuple[int, int, int, int] | None:
        """The part of the next image the extractor is sure to read only: none (all of it).
        Its thresholding looks in a window (:meth:`_window`), but falls back to the whole
        image when a region reaches the window's edge, and a camera drawing noise only in the
        window would then hand it noise-free pixels."""
        return None

    def outlines(self) -> list[np.ndarray]:
        """(K_i, 2) outline of each landmark's region in the last image measured (none after a
        failed one), in the camera's frame (px): for drawing."""
        if self.previous is None or self._image is None:
            return []
        return [self._drawn(self._image, r) for r in self.previous]

    @property
    def target_outlines(self) -> list[np.ndarray]:
        """(K_i, 2) outline of each landmark in the target view, in the camera's frame (px)."""
        return [self._drawn(self._target_image, r) for r in self.target]

    def _drawn(self, image: np.ndarray, region: Region) -> np.ndarray:
        assert region.component is not None
        return iso_outline(image, region.component, region.box[:2], THRESHOLD - 0.5,
                           True) - self.offset
