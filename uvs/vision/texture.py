"""Textured landmarks by direct image alignment: each landmark is a patch of the target image,
designated by a mask, and its affine map (a homography with projective appearance) to the
current image is estimated on the grey levels themselves, with no threshold and no
correspondence.

The alignment is OpenCV's enhanced correlation coefficient (``cv2.findTransformECCWithMask``,
Evangelidis & Psarakis 2008): Gauss-Newton on the zero-mean normalised correlation between the
template and the warped image, so a change of brightness and contrast does not move it. It runs
coarse to fine over an image pyramid (``LEVELS``); warm-started from the previous frame's map
(on the finest level alone)
On the first frame, after a lost one, and where the previous frame's map does not lead to a
match (a large move), the map starts from a coarse global estimate: ORB
keypoints of the patch matched in the whole image, a RANSAC fit of the map to them (the identity
where too few match). The map's differential invariants are omega, as for every other feature:
``current = A (x - c) + c + t`` about the patch's centroid ``c``.

An honest failure, a falsy measurement with its reason: a correlation under ``MIN_CORRELATION``
after alignment, the alignment not converging, or the patch leaving the image.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from uvs.errors import TargetViewError
from uvs.layout import PERSPECTIVE_GAIN
from uvs.records import Measurement
from uvs.vision.affine import Affine, fixation_point, invariants
from uvs.vision.projective import Homography, normalise, projective_invariants

LEVELS = 3  # pyramid levels (each half the size of the one before)
MIN_CORRELATION = 0.8  # the aligned patch's correlation with the template, at the finest level
ITERATIONS = 60  # Gauss-Newton iterations per level at most ...
EPSILON = 1e-7  # ... or until an iteration gains less correlation than this
SMOOTHING = 1  # odd Gaussian kernel size ECC smooths with (1: none, the image as it is)
MIN_PIXELS = 64  # a designation smaller than this cannot be aligned reliably
EDGE = 2  # px of a designation's rim left out of the alignment
MIN_MATCHES = 8  # keypoint matches a global start needs (else it starts from the identity)


@dataclass
class Patch:
    """One landmark's template: its box in the target image, its mask in that box."""

    box: tuple[int, int, int, int]  # x0, y0, x1, y1 in the target image
    template: np.ndarray  # float32 grey of the box
    mask: np.ndarray  # uint8, 1 on the landmark's inside (EDGE px in from its outline)
    centroid: np.ndarray  # (2,) of the mask, target image px
    outline: np.ndarray  # (K, 2) of the mask, target image px
    spread: float  # RMS distance of the mask's pixels from the centroid, over the width


def _patch(image: np.ndarray, mask: np.ndarray, width: int, index: int) -> Patch:
    ys, xs = np.nonzero(mask)
    if len(xs) < MIN_PIXELS:
        raise TargetViewError(f"landmark {index}: its designation has {len(xs)} pixels, fewer "
                              f"than the {MIN_PIXELS} direct alignment needs")
    box = (int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1)
    x0, y0, x1, y1 = box
    template = image[y0:y1, x0:x1].astype(np.float32)
    sub = mask[y0:y1, x0:x1].astype(np.uint8)
    inner = cv2.erode(sub, np.ones((5, 5), np.uint8), borderType=cv2.BORDER_CONSTANT,
                      borderValue=0) > 0  # the inside, not the outline
    if not inner.any() or float(template[inner].std()) < 1.0:
        raise TargetViewError(f"landmark {index}: its patch has no texture (grey-level std "
                              f"under 1): nothing to align")
    centroid = np.array([xs.mean(), ys.mean()])
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_SIMPLE)
    outline = max(contours, key=cv2.contourArea).reshape(-1, 2).astype(float)
    spread = float(np.sqrt(((xs - centroid[0]) ** 2 + (ys - centroid[1]) ** 2).mean())) / width
    # aligned on the inside only: the outline's pixels mix the patch with what surrounds it,
    # which moves with the patch in another way
    aligned = cv2.erode(sub, np.ones((2 * EDGE + 1, 2 * EDGE + 1), np.uint8),
                        borderType=cv2.BORDER_CONSTANT, borderValue=0)
    if aligned.sum() < MIN_PIXELS:
        aligned = sub
    return Patch(box, template, aligned, centroid, outline, spread)


class _Pyramid:
    """An image's pyramid, its coarser levels made when first asked for."""

    def __init__(self, image: np.ndarray):
        self.levels = [image]

    def __getitem__(self, level: int) -> np.ndarray:
        while len(self.levels) <= level:
            self.levels.append(cv2.pyrDown(self.levels[-1]))
        return self.levels[level]


def _pyramid(image: np.ndarray, levels: int) -> list[np.ndarray]:
    out = [image]
    for _ in range(levels - 1):
        out.append(cv2.pyrDown(out[-1]))
    return out


class TextureFeatures:
    """omega of textured landmarks by direct alignment (see the module's docstring).

    ``masks`` designate each landmark in ``target_image`` (grey uint8); ``width`` is the image
    width omega's translations are measured in; ``appearance`` affine (6 parameters) or
    projective (8: the homography, px, py at ``gain``). The warp found on a frame starts the
    next.
    """

    def __init__(self, target_image: np.ndarray, masks: list[np.ndarray], width: int,
                 appearance: str = "affine", min_correlation: float = MIN_CORRELATION,
                 levels: int = LEVELS, gain: float = PERSPECTIVE_GAIN):
        self.width, self.appearance, self.gain = width, appearance, gain
        self.min_correlation, self.levels = min_correlation, levels
        self.masks = [np.asarray(m, bool) for m in masks]
        self.patches = [_patch(target_image, m, width, i) for i, m in enumerate(self.masks)]
        self.motion = cv2.MOTION_HOMOGRAPHY if appearance == "projective" else cv2.MOTION_AFFINE
        # per patch: the warp from its box's coordinates into the current image (3 x 3)
        self.warps = [self._identity(p) for p in self.patches]
        self.started = [False] * len(self.patches)  # a map found on the previous frame
        self.correlations = [1.0] * len(self.patches)
        self.note = ""
        self._ones = np.ones((0, 0), np.uint8)  # views of it: every input pixel valid
        self._templates = [_pyramid(p.template, levels) for p in self.patches]
        self._masks = [[(cv2.resize(p.mask, (t.shape[1], t.shape[0]),
                                    interpolation=cv2.INTER_NEAREST) > 0).astype(np.uint8)
                        for t in pyr] for p, pyr in zip(self.patches, self._templates,
                                                        strict=True)]

    @staticmethod
    def _identity(p: Patch) -> np.ndarray:
        w = np.eye(3)
        w[:2, 2] = p.box[:2]
        return w

    def reset(self) -> None:
        """Forget the previous frame's warps (the next frame starts from a global search)."""
        self.warps = [self._identity(p) for p in self.patches]
        self.started = [False] * len(self.patches)

    def _global(self, i: int, image: np.ndarray) -> np.ndarray:
        """A coarse map of patch ``i`` into ``image`` from matched ORB keypoints (RANSAC), or
        the identity's where too few match."""
        p = self.patches[i]
        orb = cv2.ORB_create(1500)  # type: ignore[attr-defined]
        template = np.clip(p.template, 0, 255).astype(np.uint8)
        kt, dt = orb.detectAndCompute(template, p.mask)
        ki, di = orb.detectAndCompute(np.clip(image, 0, 255).astype(np.uint8), None)
        if dt is None or di is None or len(kt) < MIN_MATCHES or len(ki) < MIN_MATCHES:
            return self._identity(p)
        pairs = cv2.BFMatcher(cv2.NORM_HAMMING).knnMatch(dt, di, k=2)
        good = [m for m, *n in pairs if n and m.distance < 0.8 * n[0].distance]
        if len(good) < MIN_MATCHES:
            return self._identity(p)
        src = np.array([kt[m.queryIdx].pt for m in good], np.float32)
        dst = np.array([ki[m.trainIdx].pt for m in good], np.float32)
        if self.motion == cv2.MOTION_HOMOGRAPHY:
            found, inliers = cv2.findHomography(src, dst, cv2.RANSAC, 3.0)
        else:
            found, inliers = cv2.estimateAffine2D(src, dst, ransacReprojThreshold=3.0)
        if found is None or inliers is None or int(inliers.sum()) < MIN_MATCHES:
            return self._identity(p)
        warp = np.eye(3)
        warp[:found.shape[0]] = found
        return warp / warp[2, 2]

    def _align(self, i: int, pyramid: _Pyramid) -> tuple[np.ndarray, float, str]:
        """The warp of patch ``i`` into the image and its correlation, or a reason: from the
        previous frame's warp, and where that does not reach a correlation of
        ``min_correlation`` (a large move), from a global start."""
        if self.started[i]:  # a nearby map: the finest level is enough, unless it fails
            warp, rho, reason = self._refine(i, pyramid, self.warps[i].copy(), 1)
            if not reason and rho >= self.min_correlation:
                return warp, rho, reason
        return self._refine(i, pyramid, self._global(i, pyramid[0]), self.levels)

    def _refine(self, i: int, pyramid: _Pyramid, warp: np.ndarray, levels: int
                ) -> tuple[np.ndarray, float, str]:
        """ECC from ``warp``, coarse to fine over the ``levels`` finest levels."""
        rho = 0.0
        criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, ITERATIONS, EPSILON)
        for level in range(levels - 1, -1, -1):
            scale = np.diag([2.0 ** -level, 2.0 ** -level, 1.0])
            w = scale @ warp @ np.linalg.inv(scale)
            w = w / w[2, 2]
            template = self._templates[i][level]
            # the image read only around where the patch is expected (ECC takes the gradient
            # of all of its input)
            crop = _around(w, template.shape, pyramid[level].shape)
            if crop is None:
                return warp, 0.0, "its patch is outside the image"
            x0, y0, x1, y1 = crop
            image = np.ascontiguousarray(pyramid[level][y0:y1, x0:x1])
            shift = np.array([[1.0, 0.0, -x0], [0.0, 1.0, -y0], [0.0, 0.0, 1.0]])
            w = shift @ w
            guess = (w if self.motion == cv2.MOTION_HOMOGRAPHY else w[:2]).astype(np.float32)
            try:
                rho, found = cv2.findTransformECCWithMask(
                    template, image, self._masks[i][level], self._valid(image.shape), guess,
                    self.motion, criteria, SMOOTHING)
            except cv2.error as exc:
                text = str(exc).split("error: ")[-1].strip()
                return warp, 0.0, f"alignment failed at pyramid level {level} ({text[:300]})"
            full = np.eye(3)
            full[:found.shape[0]] = found
            warp = np.linalg.inv(scale) @ np.linalg.inv(shift) @ full @ scale
            warp = warp / warp[2, 2]
        return warp, float(rho), ""

    def _valid(self, shape: tuple[int, ...]) -> np.ndarray:
        """The input image's validity mask: every pixel (a view of one array of ones, grown
        to the largest crop asked for; a cache per crop shape grew with every new crop)."""
        h, w = shape[:2]
        if self._ones.shape[0] < h or self._ones.shape[1] < w:
            self._ones = np.ones((max(h, self._ones.shape[0]), max(w, self._ones.shape[1])),
                                 np.uint8)
        return self._ones[:h, :w]

    def measure(self, image: np.ndarray) -> Measurement:
        h, w = image.shape[:2]
        pyramid = _Pyramid(image.astype(np.float32))
        blocks, centroids, targets, extents, target_extents, notes = [], [], [], [], [], []
        for i, p in enumerate(self.patches):
            warp, rho, reason = self._align(i, pyramid)
            corners = _apply(warp, np.array(_box_corners(p.box), float) - p.box[:2])
            if not reason and rho < self.min_correlation:
                reason = (f"correlation {rho:.3f} under {self.min_correlation:g} after "
                          f"alignment")
            if not reason and (corners.min() < 0 or np.any(corners.max(axis=0) > (w, h))):
                reason = "its patch is partly outside the image"
            if reason:
                self.note = f"L{i} {reason}"
                self.started[i] = False  # the next frame searches again
                return Measurement(np.zeros(0), ok=False, reason=f"landmark {i}: {reason}")
            self.warps[i], self.correlations[i], self.started[i] = warp, rho, True
            blocks.append(self._omega(p, warp))
            c = _apply(warp, (p.centroid - p.box[:2])[None])[0]
            centroids.append(c)
            targets.append(p.centroid)
            extents.append(corners)
            target_extents.append(np.array(_box_corners(p.box), float))
            notes.append(f"L{i} correlation {rho:.4f}")
        self.note = ", ".join(notes)
        return Measurement(np.concatenate(blocks), fixation_point=fixation_point(centroids),
                           fixation_target=fixation_point(targets), extents=tuple(extents),
                           target_extents=tuple(target_extents), image_size=(w, h))

    def _omega(self, p: Patch, warp: np.ndarray) -> np.ndarray:
        """omega of one patch from its warp (box coordinates -> image), about its centroid."""
        shift = np.eye(3)
        shift[:2, 2] = -np.asarray(p.box[:2], float)
        pixel = warp @ shift  # target image px -> current image px
        pixel = pixel / pixel[2, 2]
        if self.appearance == "projective":
            hom = Homography(normalise(pixel, p.centroid, self.width), p.centroid,
                             float(self.width), p.spread)
            return projective_invariants(hom, self.gain)
        a = pixel[:2, :2]
        translation = a @ p.centroid + pixel[:2, 2] - p.centroid
        return invariants(Affine(a, translation), self.width)

    def outlines(self) -> list[np.ndarray]:
        """Each patch's outline where it was last aligned, px."""
        return [_apply(self.warps[i] @ _shift(p), p.outline) for i, p in enumerate(self.patches)]

    @property
    def target_outlines(self) -> list[np.ndarray]:
        return [p.outline for p in self.patches]

    def window(self) -> None:
        return None  # the whole frame is read


def _around(warp: np.ndarray, template: tuple[int, ...], image: tuple[int, ...]
            ) -> tuple[int, int, int, int] | None:
    """The part of the image the template's box lands in under ``warp``, grown by a quarter
    of its size and 8 px for the motion still to find; None when it misses the image."""
    h, w = template[:2]
    box = _apply(warp, np.array([[0, 0], [w, 0], [w, h], [0, h]], float))
    lo, hi = box.min(axis=0), box.max(axis=0)
    grow = 0.25 * (hi - lo) + 8
    x0, y0 = np.floor(lo - grow).astype(int)
    x1, y1 = np.ceil(hi + grow).astype(int)
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, image[1]), min(y1, image[0])
    if x1 - x0 < 8 or y1 - y0 < 8:
        return None
    return int(x0), int(y0), int(x1), int(y1)


def _shift(p: Patch) -> np.ndarray:
    s = np.eye(3)
    s[:2, 2] = -np.asarray(p.box[:2], float)
    return s


def _box_corners(box: tuple[int, int, int, int]) -> list[tuple[int, int]]:
    x0, y0, x1, y1 = box
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def _apply(h: np.ndarray, points: np.ndarray) -> np.ndarray:
    pts = np.column_stack([np.asarray(points, float), np.ones(len(points))]) @ h.T
    return pts[:, :2] / pts[:, 2:]


__all__ = ["MIN_CORRELATION", "TextureFeatures"]
