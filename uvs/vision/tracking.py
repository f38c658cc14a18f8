"""Contour features in images that look like a camera's: each landmark is tracked from its
previous image region through textured backgrounds, shading, distractors and exposure changes.

For every landmark, in a window around where it was (the whole image on the first frame after
the target view, trying several thresholds between the target view's greys and Otsu's), the
grey-level threshold is chosen from that window's own histogram (Otsu), and the connected
regions of the landmark's polarity (brighter or darker than its surroundings, as in the target
view) are candidates, as thresholded and with what touches the landmark split off (a band
around its own grey, and necks under twice NECK px cut). Candidates are ranked by how well their
affine-invariant moment signature, size and position match the landmark's previous region; each
within the signature bound is then checked against the landmark's shape (the target outline
mapped by the moment estimate, at most MAX_MISMATCH of its area off), and the best that passes
is taken. Its moments are weighted by the local contrast, ``(I - background) / (foreground -
background)`` clipped to [0, 1], so a uniform change of light or exposure does not move them. A
landmark with no candidate that matches and has its shape, or with a rival of its shape scored
near it, is a falsy failure with its reason.

Which regions of the target image are landmarks is designated once, as a user would point at
them: the simulator gives the landmarks' pixels at the target pose (``designations``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from uvs.errors import TargetViewError
from uvs.records import Measurement
from uvs.vision.affine import Affine, fixation_point, invariants
from uvs.vision.contours import Region, affine_between, box_of, corners, frame_size, label
from uvs.vision.moments import AffineEstimate, image_moments
from uvs.vision.outline import iso_outline

MIN_AREA = 20  # px
CONTRAST_WEIGHT = 5.0  # score per unit of |log| contrast change on a whole-image search
SIZE_WEIGHT = 0.3  # score per unit of |log| area change against the target view, likewise
EDGE = 3  # px around a region that still count as its edge
BACKGROUND_SIGMA = 3.0  # px: how far the background under an edge is filled in from
MAX_SIGNATURE = 4.0  # log-signature distance above which a candidate is not the landmark
# (perspective at close range bends the affine invariants: a true match reaches 2 to 3;
# other shapes measured 5 to 12)
DESIGNATED = 0.9  # a target region's cover of the designated pixels (see _designated)
MAX_MISMATCH = 0.02  # share of the target's shape, mapped by the estimate, the region misses
MISMATCH_BAND = 2  # px either side of an outline not counted (a threshold or band moves it)
AMBIGUOUS = 1.15  # a second candidate scoring under this times the best: cannot tell them apart
CLEAR = 1.0  # a tracked match scoring under this is not looked at again with splitting
NECK = 3  # px: regions joined by a neck narrower than twice this are split
BAND_FRACTION = 0.05  # a touching region this far from the landmark's grey, as a fraction of
BAND_LEAST = 6.0  # its contrast (but at least this many grey levels), is split off
MARGIN_FRACTION = 0.75  # the search window: the previous box grown by this of its size ...
MARGIN_PX = 40  # ... and at least this


@dataclass
class Track:
    target: Region
    bright: bool  # the landmark is brighter than its surroundings in the target view
    midpoint: float  # halfway between its grey and its surroundings' in the target view
    contrast: float = 1.0  # |its grey - its surroundings'| in the target view
    previous: Region | None = None
    threshold: float = float("nan")
    inside: float = 255.0  # its grey in the target view ...
    outside: float = 0.0  # ... and its surroundings'
    outline: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # its boundary there



def median_u8(values: np.ndarray) -> float:
    """``np.median`` of mono8 values (the same number), from their histogram: ten times
    faster than sorting on a landmark's pixels."""
    return _median_of(np.bincount(values, minlength=256))


def _median_of(counts: np.ndarray) -> float:
    """The median grey of mono8 values counted by grey (``counts[g]``: how many are g)."""
    below = np.cumsum(counts.astype(np.int64))
    n = int(below[-1])
    upper = int(np.searchsorted(below, n // 2, side="right"))
    if n % 2:
        return float(upper)
    return (int(np.searchsorted(below, n // 2 - 1, side="right")) + upper) / 2.0


SQUARE = np.ones((3, 3), np.uint8)
NEAR = np.ones((2 * EDGE + 1, 2 * EDGE + 1), np.uint8)  # a region's edge band ...
AROUND = np.ones((4 * EDGE + 1, 4 * EDGE + 1), np.uint8)  # ... and its surround beyond it


def _above(image: np.ndarray, level: float) -> np.ndarray:
    """0/1 mono8 mask of ``image > level`` (mono8 ``image``, any real ``level``)."""
    return cv2.threshold(image, float(np.floor(level)), 1, cv2.THRESH_BINARY)[1]


def _below(image: np.ndarray, level: float) -> np.ndarray:
    """0/1 mono8 mask of ``image < level`` (mono8 ``image``, any real ``level``)."""
    return cv2.threshold(image, float(np.ceil(level)) - 1.0, 1, cv2.THRESH_BINARY_INV)[1]


def _median_in(values: np.ndarray, mask: np.ndarray) -> float:
    """:func:`median_u8` of the mono8 ``values`` where the 0/1 ``mask`` is set, from cv2's
    histogram of them."""
    return _median_of(cv2.calcHist([values], [0], mask, [256], [0, 256]).ravel())


def _signature_distance(a: Region, b: Region) -> float:
    return float(np.abs(np.log(a.signature + 1e-3) - np.log(b.signature + 1e-3)).sum())


def _candidates(image: np.ndarray, box: tuple[int, int, int, int], bright: bool,
                frame: tuple[int, int, int, int],
                areas: tuple[float, float] = (MIN_AREA, np.inf),
                level: float | None = None, band: tuple[float, float] | None = None,
                neck: int = 0, memo: dict | None = None
                ) -> tuple[list[Region], float]:
    """Regions of the landmark's polarity in ``box`` of ``image`` whose pixel count lies in
    ``areas``, and the threshold used: ``level``, or Otsu's on the box's histogram.

    Two ways to split off a region that touches the landmark: ``band`` keeps only the pixels
    whose grey lies in it (around the landmark's own), for a neighbour of another grey;
    ``neck`` (px) separates regions joined by a neck narrower than twice it, for a neighbour of
    the same grey, and gives the other side no weight. ``memo`` (a dict, empty at first) keeps
    the smoothed box and its Otsu threshold for the next trial on the same image and box."""
    x0, y0, x1, y1 = box
    crop = image[y0:y1, x0:x1]
    if crop.size < 16:
        return [], float("nan")
    memo = {} if memo is None else memo
    if memo.get("box") != box:
        memo.clear()
        memo["box"], memo["smooth"] = box, cv2.GaussianBlur(crop, (0, 0), 1.0)
    smooth = memo["smooth"]
    if level is None:
        if "otsu" not in memo:
            memo["otsu"] = cv2.threshold(smooth, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)[0]
        level = memo["otsu"]
    mask = _above(smooth, level) if bright else _below(smooth, level)
    if band is not None:
        mask &= _above(smooth, band[0]) & _below(smooth, band[1])
    if neck:
        mask = _split_necks(mask.view(bool), neck).view(np.uint8)
    labels, sizes = label(mask)
    h, w = crop.shape
    out = []
    fits = (sizes >= max(MIN_AREA, areas[0])) & (sizes <= areas[1])
    fits[0] = False  # the background
    for i in np.flatnonzero(fits):
        cx, cy, cw, ch = box_of(labels, int(i))
        pad = 2 * EDGE + 1
        bx0, by0 = max(cx - pad, 0), max(cy - pad, 0)
        bx1, by1 = min(cx + cw + pad, w), min(cy + ch + pad, h)
        comp = (labels[by0:by1, bx0:bx1] == i).view(np.uint8)
        mono = crop[by0:by1, bx0:bx1]
        near = cv2.dilate(comp, NEAR)
        around = cv2.dilate(comp, AROUND) - near  # 0/1: near lies inside it
        inner = cv2.erode(comp, SQUARE)
        fg = _median_in(mono, inner) if inner.any() else _median_in(mono, comp)
        bg = _median_in(mono, around) if around.any() else float(level)
        if abs(fg - bg) < 1.0:
            continue
        # the background under the edge band, filled in from the pixels just outside it
        # (normalised convolution), so that a textured background does not leak into the
        # edge's weights
        out_mask = (1 - near).astype(np.float32)
        den = cv2.GaussianBlur(out_mask, (0, 0), BACKGROUND_SIGMA)
        num = cv2.GaussianBlur(mono.astype(np.float32) * out_mask, (0, 0), BACKGROUND_SIGMA)
        # the weights: 1 inside, 0 outside the edge band, and on it the contrast against
        # that background (computed on the band's pixels only)
        weights = inner.astype(float)
        edge = (near > inner).nonzero()
        den_e, num_e = den[edge], num[edge]
        local = np.where(den_e > 1e-3, num_e / np.maximum(den_e, 1e-3), bg).astype(float)
        span = np.where(np.abs(fg - local) < 1.0, np.sign(fg - bg) or 1.0, fg - local)
        weights[edge] = np.clip((mono[edge] - local) / span, 0.0, 1.0)
        if neck:  # what was split off is not the landmark's edge
            sub = labels[by0:by1, bx0:bx1]
            weights[(sub > 0) & (sub != i)] = 0.0
        m = image_moments(weights, origin=(float(x0 + bx0), float(y0 + by0)))
        if m.area < MIN_AREA:
            continue
        touches = (x0 + cx <= frame[0] or y0 + cy <= frame[1] or x0 + cx + cw >= frame[2]
                   or y0 + cy + ch >= frame[3])
        box_i = (int(x0 + cx - EDGE), int(y0 + cy - EDGE), int(x0 + cx + cw + EDGE),
                 int(y0 + cy + ch + EDGE))
        # the component itself, for the shape check (within the region's own box)
        shape = comp[cy - by0:cy - by0 + ch, cx - bx0:cx - bx0 + cw].copy()
        out.append(Region(m, bool(touches), box_i, shape, abs(fg - bg), fg))
    return out, float(level)


def _rival(best: float, other: float) -> bool:
    """A candidate scoring ``other`` cannot be told from the best one, scoring ``best``."""
    return other < AMBIGUOUS * best + 0.05


def _clear(scored: list[tuple[float, int]]) -> bool:
    """A tracked landmark's best candidate (of ``scored``, sorted) matches closely (score
    under CLEAR) and no other comes near it."""
    return bool(scored) and scored[0][0] < CLEAR and (
        len(scored) == 1 or not _rival(scored[0][0], scored[1][0]))


def _outline(region: Region) -> np.ndarray:
    """(N, 2) image coordinates of the outer boundary of a region's component."""
    assert region.near is not None
    contours, _ = cv2.findContours(region.near, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    biggest = max(contours, key=cv2.contourArea).reshape(-1, 2).astype(float)
    return biggest + [region.box[0] + EDGE, region.box[1] + EDGE]


def _drawn(image: np.ndarray, region: Region, bright: bool) -> np.ndarray:
    """A region's outline for drawing: where ``image`` crosses the grey midway between the
    region's own and its surround's (its ``grey`` and ``contrast``)."""
    assert region.near is not None
    level = region.grey - (0.5 if bright else -0.5) * region.contrast
    return iso_outline(image, region.near, (region.box[0] + EDGE, region.box[1] + EDGE), level,
                       bright)


def shape_mismatch(outline: np.ndarray, target: Region, region: Region,
                   matrix: np.ndarray, translation: np.ndarray) -> float:
    """The share of the target's shape that ``region`` does not match: the target's
    ``outline`` mapped by the affine estimate (``matrix``, ``translation`` about the target's
    centroid) against the region's component, counting the pixels in one and not the other
    that lie more than MISMATCH_BAND px from the mapped outline, over the mapped area. Near 0
    for the landmark (whatever its size); higher for another shape, or for the landmark partly
    hidden or merged with another region."""
    assert region.near is not None
    c1 = target.moments.centroid
    mapped = (outline - c1) @ np.asarray(matrix).T + c1 + translation
    ox, oy = region.box[0] + EDGE, region.box[1] + EDGE
    h, w = region.near.shape
    lo = np.floor(np.minimum(mapped.min(axis=0), [ox, oy])).astype(int) - MISMATCH_BAND - 1
    hi = np.ceil(np.maximum(mapped.max(axis=0), [ox + w, oy + h])).astype(int) \
        + MISMATCH_BAND + 1
    if np.any(hi - lo > 8192):  # a degenerate estimate
        return 1.0
    poly = np.zeros((hi[1] - lo[1], hi[0] - lo[0]), np.uint8)
    pts = [np.rint((mapped - lo) * 16).astype(np.int32)]
    cv2.fillPoly(poly, pts, 1, cv2.LINE_8, shift=4)
    band = np.zeros_like(poly)
    cv2.polylines(band, pts, True, 1, 2 * MISMATCH_BAND + 1, cv2.LINE_8, shift=4)
    return _differing(poly, band.astype(bool), region, lo) \
        / float(max(int(np.count_nonzero(poly)), 1))


def _differing(reference: np.ndarray, band: np.ndarray, region: Region,
               lo: np.ndarray) -> int:
    """Pixels in one of ``reference`` (a 0/1 mask whose corner is image pixel ``lo``) and the
    region's component but not the other, outside ``band``."""
    assert region.near is not None
    x0, y0 = region.box[0] + EDGE - lo[0], region.box[1] + EDGE - lo[1]
    h, w = region.near.shape
    comp = np.zeros_like(reference)
    comp[y0:y0 + h, x0:x0 + w] = region.near
    return int(np.count_nonzero((reference ^ comp).astype(bool) & ~band))


def _split_necks(mask: np.ndarray, neck: int) -> np.ndarray:
    """``mask`` with regions that an erosion by ``neck`` px separates cut apart: the cores left
    by the erosion grow back within the mask, and a pixel next to another core's is left out.
    Slivers thinner than twice ``neck`` that hold no core are dropped."""
    disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * neck + 1, 2 * neck + 1))
    seeds, _ = label(cv2.erode(mask.view(np.uint8), disk))
    grown = seeds if seeds.dtype == np.uint16 else seeds.astype(np.float32)  # cv2 dilates these
    for _ in range(neck + 1):
        grown = np.where(mask & (grown == 0), cv2.dilate(grown, SQUARE), grown)
    border = (cv2.dilate(grown, SQUARE) != grown) & (grown > 0)
    return (grown > 0) & ~border


class _Lost(Exception):
    """A landmark was not found in a frame: the measurement fails with ``reason``."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


class TrackedContours:
    """Omega of each landmark from images with backgrounds, light, distractors, exposure."""

    def __init__(self, target_image: np.ndarray, designations: list[np.ndarray], width: int,
                 inset: tuple[int, int, int, int] | None = None, bounded: bool = True):
        self.width, self.bounded = width, bounded
        h, w = target_image.shape
        self.frame = inset or (0, 0, w, h)
        self.offset = np.array(self.frame[:2], float)
        self.tracks: list[Track] = []
        self.note = ""
        for i, mask in enumerate(designations):
            ys, xs = np.nonzero(mask)
            if len(xs) < MIN_AREA:
                raise TargetViewError(f"landmark {i} covers {len(xs)} px of the target image")
            inside = float(np.median(target_image[mask]))
            ring = cv2.dilate(mask.astype(np.uint8), np.ones((9, 9), np.uint8)).astype(bool) \
                & ~cv2.dilate(mask.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
            outside = float(np.median(target_image[ring])) if ring.any() else 0.0
            bright = inside >= outside
            box = self._grow((int(xs.min()), int(ys.min()), int(xs.max()) + 1,
                              int(ys.max()) + 1), target_image.shape, 0.2, 8)
            # as thresholded, and with what touches it split off (see measure)
            cands = _candidates(target_image, box, bright, self.frame)[0] \
                + _candidates(target_image, box, bright, self.frame, neck=NECK,
                              band=self._band(inside, abs(inside - outside)))[0]
            cover, best = max(((_designated(r, mask), r) for r in cands),
                              key=lambda t: t[0], default=(0.0, None))
            if best is None or cover < DESIGNATED:
                raise TargetViewError(f"landmark {i} cannot be told from its surroundings in the "
                                      f"target image (the best region covers {cover:.0%} of its "
                                      f"designated pixels, under {DESIGNATED:.0%})")
            self.tracks.append(Track(best, bright, 0.5 * (inside + outside),
                                     max(abs(inside - outside), 1.0), inside=inside,
                                     outside=outside, outline=_outline(best)))
        self.target_median = max(median_u8(target_image.ravel()), 1.0)
        self._target_image = target_image
        self._image: np.ndarray | None = None

    def window(self) -> tuple[int, int, int, int] | None:
        """The part of the next image the tracker reads (None: all of it), for a camera that
        reads out only what is used: the union of the landmarks' search windows."""
        if any(t.previous is None for t in self.tracks):
            return None
        shape = self._target_image.shape
        boxes = np.array([self._grow(t.previous.box, shape, MARGIN_FRACTION, MARGIN_PX)  # type: ignore[union-attr]
                          for t in self.tracks])
        return (int(boxes[:, 0].min()), int(boxes[:, 1].min()), int(boxes[:, 2].max()),
                int(boxes[:, 3].max()))

    @staticmethod
    def _grow(box, shape, fraction: float, least: int) -> tuple[int, int, int, int]:
        x0, y0, x1, y1 = box
        pad = int(max(fraction * max(x1 - x0, y1 - y0), least))
        return (max(x0 - pad, 0), max(y0 - pad, 0), min(x1 + pad, shape[1]),
                min(y1 + pad, shape[0]))

    def measure(self, image: np.ndarray) -> Measurement:
        """Omega of every landmark in ``image``, or a failure saying which landmark was lost
        and why (the next frame then searches the whole image)."""
        self._image = None  # no outlines to draw unless this image is measured
        current: list[Region] = []
        omega: list[np.ndarray] = []
        notes: list[str] = []
        # the change of overall brightness since the target view, for whole-image searches
        gain = max(median_u8(image.ravel()), 1.0) / self.target_median \
            if any(t.previous is None for t in self.tracks) else 1.0
        try:
            for i, track in enumerate(self.tracks):
                region, est = self._find(i, track, image, gain, notes)
                current.append(region)
                omega.append(invariants(Affine(est.matrix, est.translation), self.width))
        except _Lost as lost:
            self._lost()
            return Measurement(np.zeros(0), ok=False, reason=lost.reason)
        for track, c in zip(self.tracks, current, strict=True):
            track.previous = c
        self.note = ", ".join(notes)
        point = fixation_point([c.moments.centroid for c in current]) - self.offset
        target = fixation_point([t.target.moments.centroid for t in self.tracks]) - self.offset
        self._image = image
        return Measurement(np.concatenate(omega), fixation_point=point, fixation_target=target,
                           extents=tuple(corners(c.box, self.offset) for c in current),
                           target_extents=tuple(corners(t.target.box, self.offset)
                                                for t in self.tracks),
                           image_size=frame_size(self.frame, image.shape))

    def outlines(self) -> list[np.ndarray]:
        """(K_i, 2) outline of each landmark's region in the last image measured (none after a
        failed one), in the camera's frame (px): the iso-line midway between the region's grey
        and its surround's, for drawing."""
        if self._image is None or any(t.previous is None for t in self.tracks):
            return []
        return [_drawn(self._image, t.previous, t.bright) - self.offset  # type: ignore[arg-type]
                for t in self.tracks]

    @property
    def target_outlines(self) -> list[np.ndarray]:
        """(K_i, 2) outline of each landmark's region in the target view, in the camera's
        frame (px)."""
        return [_drawn(self._target_image, t.target, t.bright) - self.offset for t in self.tracks]

    def _find(self, i: int, track: Track, image: np.ndarray, gain: float,
              notes: list[str]) -> tuple[Region, AffineEstimate]:
        """Landmark ``i``'s region in ``image`` and its affine estimate from the target view:
        the search, then the shape check; raises :class:`_Lost` with the reason otherwise."""
        prev = track.previous
        scored, cands, level, used_band = self._search(track, image, gain)
        track.threshold = level
        notes.append(f"L{i} threshold {level:.0f}"
                     + ("" if used_band is None else
                        f" band {used_band[0]:.0f}-{used_band[1]:.0f}"))
        bound = MAX_SIGNATURE + (2.0 if prev else 0.0)
        if not scored or scored[0][0] > bound:
            raise _Lost(f"landmark {i}: no region in its window matches it (threshold "
                        f"{level:.0f}, {len(cands)} candidate(s))")
        checked = self._shape_check(track, scored, cands, bound)
        shaped = [t for t in checked if t[3] <= MAX_MISMATCH]
        if not shaped:
            score, c, est, mismatch = checked[0]
            raise _Lost(f"landmark {i}: " + (
                est.reason if not est else
                f"its region does not have its shape ({mismatch:.1%} of the target region "
                f"mapped by the estimate differs, over {MAX_MISMATCH:.0%}): hidden in part, "
                f"merged, or another shape"))
        if len(shaped) > 1 and _rival(shaped[0][0], shaped[1][0]):
            raise _Lost(f"landmark {i} cannot be told apart from another region of its shape "
                        f"(scores {shaped[0][0]:.2f} and {shaped[1][0]:.2f})")
        _score, region, est, mismatch = shaped[0]
        notes[i] += f" mismatch {mismatch:.3f}"
        if self.bounded and region.touches_border:
            raise _Lost(f"landmark {i} is partly outside the image")
        if not est:
            raise _Lost(f"landmark {i}: {est.reason}")
        return region, est

    def _search(self, track: Track, image: np.ndarray, gain: float
                ) -> tuple[list[tuple[float, int]], list[Region], float,
                           tuple[float, float] | None]:
        """The candidates for a landmark, ranked: in the window about its last region (or the
        whole image), as thresholded and with touching regions split off (by a band around
        the landmark's own grey, and at narrow necks). Returns the best trial's (score, index)
        ranking, its candidates, the threshold and the band it used."""
        prev = track.previous
        box = (0, 0, image.shape[1], image.shape[0]) if prev is None else \
            self._grow(prev.box, image.shape, MARGIN_FRACTION, MARGIN_PX)
        ref_area = (prev or track.target).moments.area
        if prev is None:  # the whole image, whose histogram is mostly background: try
            # thresholds between the target view's landmark and surround greys (scaled by
            # the change of overall brightness) and Otsu's
            band = self._band(track.inside * gain, track.contrast * gain)
            trials = [(lv, b) for lv in self._levels(track, gain) for b in (None, band)]
            areas = (ref_area / 8.0, ref_area * 8.0)
        else:
            band = self._band(prev.grey, prev.contrast)
            trials = [(None, None), (None, band)]
            areas = (ref_area / 3.0, ref_area * 3.0)
        ref = prev or track.target
        expect = None if prev is not None else track.contrast * gain
        # each trial's candidates with their scores, sorted: (score, index)
        best: tuple[list[tuple[float, int]], list[Region], float,
                    tuple[float, float] | None] | None = None
        memo: dict = {}  # the trials share the box's smoothing and Otsu threshold
        for level_try, band_try in trials:
            if prev is not None and band_try is not None and best is not None \
                    and _clear(best[0]):
                continue  # tracked, and clear as thresholded: nothing to split off
            found, used = _candidates(image, box, track.bright, self.frame, areas,
                                      level_try, band_try, 0 if band_try is None else NECK,
                                      memo)
            ranked = sorted((self._score(ref, c, prev is not None, expect), j)
                            for j, c in enumerate(found))
            top = ranked[0][0] if ranked else np.inf
            if best is None or top < (best[0][0][0] if best[0] else np.inf):
                best = (ranked, found, used, band_try)
        assert best is not None
        return best

    @staticmethod
    def _shape_check(track: Track, scored: list[tuple[float, int]], cands: list[Region],
                     bound: float) -> list[tuple[float, Region, AffineEstimate, float]]:
        """Each candidate within the signature ``bound``, in score order, with its affine
        estimate and its mismatch against the landmark's shape."""
        checked = []
        for score, j in scored:
            if score > bound:
                break
            c = cands[j]
            est = affine_between(track.target, c)
            checked.append((score, c, est, shape_mismatch(
                track.outline, track.target, c, est.matrix, est.translation)))
        return checked

    @property
    def previous(self) -> list[Region] | None:
        """The regions of the last good frame (None: the next frame searches everywhere)."""
        prev = [t.previous for t in self.tracks]
        return None if any(p is None for p in prev) else prev  # type: ignore[return-value]

    def _lost(self) -> None:
        """A failed frame: the next one searches the whole image again."""
        for track in self.tracks:
            track.previous = None

    reset = _lost  # forget the last frame (a fresh view), as every extractor can

    @staticmethod
    def _band(grey: float, contrast: float) -> tuple[float, float]:
        """The greys a landmark of ``grey`` keeps when what touches it is split off: a
        fraction of its contrast either side (at least BAND_LEAST grey levels)."""
        margin = max(BAND_FRACTION * contrast, BAND_LEAST)
        return grey - margin, grey + margin

    @staticmethod
    def _levels(track: Track, gain: float) -> list[float | None]:
        """Thresholds for a whole-image search: a quarter, half and three quarters of the way
        from the surround's grey to the landmark's (scaled by ``gain``), then Otsu's."""
        lo, hi = track.outside * gain, track.inside * gain
        return [float(np.clip(lo + f * (hi - lo), 1.0, 254.0)) for f in (0.5, 0.3, 0.7)] \
            + [None]

    @staticmethod
    def _score(ref: Region, cand: Region, tracked: bool,
               contrast: float | None = None) -> float:
        score = _signature_distance(ref, cand)
        if contrast is not None and cand.contrast > 0:  # the landmark's own grey level
            score += CONTRAST_WEIGHT * abs(float(np.log(max(cand.contrast, 1.0)
                                                        / contrast)))
            # and, weakly, its size in the target view
            score += SIZE_WEIGHT * abs(float(np.log(cand.moments.area / ref.moments.area)))
        if tracked:  # near where it was, of about the size it had
            size = np.sqrt(ref.moments.area)
            score += float(np.linalg.norm(cand.moments.centroid - ref.moments.centroid)) / size
            score += abs(float(np.log(cand.moments.area / ref.moments.area)))
        return score


def _designated(region: Region, mask: np.ndarray) -> float:
    """How well a region's component covers the designated pixels: one less the share of them
    that it misses or adds more than MISMATCH_BAND px from their boundary."""
    assert region.near is not None
    x0, y0 = region.box[0] + EDGE, region.box[1] + EDGE
    h, w = region.near.shape
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        return 0.0
    pad = MISMATCH_BAND + 1
    lo = np.maximum(np.array([min(xs.min(), x0), min(ys.min(), y0)]) - pad, 0)
    hi = np.array([max(xs.max() + 1, x0 + w), max(ys.max() + 1, y0 + h)]) + pad
    des = mask[lo[1]:hi[1], lo[0]:hi[0]].astype(np.uint8)
    disk = np.ones((2 * MISMATCH_BAND + 1, 2 * MISMATCH_BAND + 1), np.uint8)
    band = cv2.dilate(des, disk).astype(bool) & ~cv2.erode(des, disk).astype(bool)
    return 1.0 - _differing(des, band, region, lo) / float(len(xs))
