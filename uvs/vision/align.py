"""A landmark's homography between two images without point correspondences: the moment-based
affine estimate, refined by aligning the target view of the region onto the current view.

The refinement is Gauss-Newton image alignment with the efficient second-order Jacobian
(ESM, Benhimane & Malis 2004) over the pixels near the region's edge, the only pixels that
carry information about its shape: the target's gradients and steepest-descent images are
computed once per landmark, and each iteration samples the current image and its gradients at
the warped edge pixels (``cv2.remap``) and solves an 8 x 8 system.

Written out rather than ``cv2.findTransformECC`` (``MOTION_HOMOGRAPHY``, measured with
``benchmarks/contour_accuracy.py --projective``): ECC works on every pixel of a crop around the
region, about 0.8 ms an iteration for a region of radius 80 px, and needed 8 to 11 ms a
landmark to converge; the goal is 3 ms.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

ITERATIONS = 40
STOP_PX = 1e-3  # an update that moves no edge pixel by more than this ends the iteration
INTERPOLATION = cv2.INTER_LINEAR
EDGE = 1e-3  # grey-level gradient (0..255 per px) below which a pixel carries no shape
RELATIVE_EDGE = 0.1  # and below this fraction of the steepest edge (grey noise, not shape)
BAND = 6  # px: ``near`` (the region grown by 3 px) eroded by this is its interior, left out


@dataclass(frozen=True)
class Alignment:
    """``matrix``: the pixel homography target -> current (``H[2, 2] = 1``), or a failure."""

    matrix: np.ndarray | None
    reason: str = ""

    def __bool__(self) -> bool:
        return self.matrix is not None


def _apply(h: np.ndarray, xy: np.ndarray) -> np.ndarray:
    p = xy @ h[:2, :2].T + h[:2, 2]
    return p / (xy @ h[2, :2] + h[2, 2])[:, None]


def _warp(dp: np.ndarray) -> np.ndarray:
    """The homography of parameters ``dp`` about the band's centre (identity at zero)."""
    return np.array([[1.0 + dp[0], dp[1], dp[2]], [dp[3], 1.0 + dp[4], dp[5]],
                     [dp[6], dp[7], 1.0]])


class TargetRegion:
    """One landmark's target view, ready for alignment: the pixels of its edge band (the
    component's ``near`` mask from extraction) with their grey levels and gradients."""

    def __init__(self, image: np.ndarray, box: tuple[int, int, int, int],
                 near: np.ndarray | None):
        x0, y0, x1, y1 = box
        img = image.astype(np.float32)
        lo_x, lo_y = max(x0 - 1, 0), max(y0 - 1, 0)
        patch = img[lo_y:min(y1 + 1, img.shape[0]), lo_x:min(x1 + 1, img.shape[1])]
        gy, gx = np.gradient(patch.astype(float))
        inner = (slice(y0 - lo_y, y0 - lo_y + (y1 - y0)), slice(x0 - lo_x, x0 - lo_x + (x1 - x0)))
        gx, gy, grey = gx[inner], gy[inner], patch[inner].astype(float)
        mag = np.hypot(gx, gy)
        keep = mag > max(EDGE, RELATIVE_EDGE * float(mag.max(initial=0.0)))
        if near is not None:  # the edge band: near the component, not deep inside it
            inside = cv2.erode(near, np.ones((2 * BAND + 1, 2 * BAND + 1), np.uint8),
                               borderType=cv2.BORDER_CONSTANT, borderValue=0)
            keep &= near.astype(bool) & ~inside.astype(bool)
        rows, cols = np.nonzero(keep)
        xy = np.column_stack([cols + x0, rows + y0]).astype(float)
        # coordinates about the band's centre, scaled to ~1: a well-conditioned 8 x 8 system
        self.centre = xy.mean(axis=0) if len(xy) else np.zeros(2)
        self.scale = max(float(np.sqrt(((xy - self.centre) ** 2).sum(axis=1).mean())), 1.0) \
            if len(xy) else 1.0
        u = (xy - self.centre) / self.scale
        self.pixels, self.u = xy, u
        self.num = np.column_stack([u, np.ones(len(u))])
        self.grey = grey[rows, cols]
        gu = np.column_stack([gx[rows, cols], gy[rows, cols]]) * self.scale  # d grey / d u
        x, y = u[:, 0], u[:, 1]
        ix, iy = gu[:, 0], gu[:, 1]
        # steepest descent images of the 8 homography parameters at the identity
        self.sd = np.column_stack([ix * x, ix * y, ix, iy * x, iy * y, iy,
                                   -(ix * x + iy * y) * x, -(ix * x + iy * y) * y])
        self.ok = len(xy) >= 16 and np.linalg.cond(self.sd.T @ self.sd) < 1e12
        c = np.array([[self.scale, 0.0, self.centre[0]], [0.0, self.scale, self.centre[1]],
                      [0.0, 0.0, 1.0]])
        self.to_pixels, self.from_pixels = c, np.linalg.inv(c)

    def align(self, image: np.ndarray, initial: np.ndarray) -> Alignment:
        """Refine ``initial`` (pixel homography target -> current) on ``image``.

        Efficient second-order minimisation (Benhimane & Malis 2004): the Jacobian is the mean
        of the target's and the warped current image's, which converges in a few iterations
        even where the two views differ in scale, where the target's alone converges slowly.
        """
        if not self.ok:
            return Alignment(None, "the target region has too little edge to align")
        h = initial / initial[2, 2]
        box = self._current_box(h, image.shape)
        if box is None:
            return Alignment(None, "the region left the image")
        x0, y0, x1, y1 = box
        crop = image[y0:y1, x0:x1].astype(np.float32)
        grads = np.gradient(crop)  # (d/dy, d/dx)
        stack = np.dstack([crop, grads[1], grads[0]]).astype(np.float32)
        offset = np.array([x0, y0], float)
        u, num = self.u, self.num
        x, y = u[:, 0], u[:, 1]
        for _ in range(ITERATIONS):
            g = h @ self.to_pixels  # band coordinates -> current pixels
            den = num @ g[2]
            px = num @ g[0] / den
            py = num @ g[1] / den
            if not (np.all(np.isfinite(px)) and np.all(np.isfinite(py))):
                return Alignment(None, "the homography alignment diverged")
            mx = (px - offset[0]).astype(np.float32)[:, None]
            my = (py - offset[1]).astype(np.float32)[:, None]
            sample = cv2.remap(stack, mx, my, INTERPOLATION, borderMode=cv2.BORDER_CONSTANT,
                               borderValue=0.0)[:, 0, :].astype(float)
            grey, gxi, gyi = sample[:, 0], sample[:, 1], sample[:, 2]
            # gradient of the warped current image in band coordinates (chain rule through H;
            # the step is composed on the right, about the band's centre)
            iu = (gxi * (g[0, 0] - px * g[2, 0]) + gyi * (g[1, 0] - py * g[2, 0])) / den
            iv = (gxi * (g[0, 1] - px * g[2, 1]) + gyi * (g[1, 1] - py * g[2, 1])) / den
            r = iu * x + iv * y
            sd_cur = np.column_stack([iu * x, iu * y, iu, iv * x, iv * y, iv, -r * x, -r * y])
            jac = 0.5 * (self.sd + sd_cur)
            try:
                dp = np.linalg.solve(jac.T @ jac, -(jac.T @ (grey - self.grey)))
            except np.linalg.LinAlgError:
                return Alignment(None, "the homography alignment is singular")
            step = self.to_pixels @ _warp(dp) @ self.from_pixels
            h = h @ step
            h = h / h[2, 2]
            moved = np.abs(_apply(step, self.pixels[::8]) - self.pixels[::8]).max()
            if moved < STOP_PX:
                break
        if not np.all(np.isfinite(h)):
            return Alignment(None, "the homography alignment diverged")
        return Alignment(h)

    def _current_box(self, h: np.ndarray, shape: tuple[int, ...]
                     ) -> tuple[int, int, int, int] | None:
        """Where the band lands in the current image under ``h``, with room to move."""
        pts = _apply(h, self.pixels[::4])
        if not np.all(np.isfinite(pts)):
            return None
        lo = np.floor(pts.min(axis=0)) - 8
        hi = np.ceil(pts.max(axis=0)) + 9
        x0, y0 = int(max(lo[0], 0)), int(max(lo[1], 0))
        x1, y1 = int(min(hi[0], shape[1])), int(min(hi[1], shape[0]))
        if x1 - x0 < 4 or y1 - y0 < 4:
            return None
        return x0, y0, x1, y1
