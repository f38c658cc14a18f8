"""The camera's frames of a scene, made as cheaply as the measurement allows.

A camera at rest sees the same clean image frame after frame; only its noise (and exposure
flicker) changes. So the clean image of a pose is made once and kept while the pose and the
landmarks stay where they are, and each frame draws only its own grey noise, in float32
(OpenCV's normal draw, seeded from numpy's ``Generator`` each frame), on the pixels the
features will read (the extractor's window: a camera's region-of-interest readout). The
rest of the frame is filled in, from a stream of its own that no measurement depends on, only
when the frame is looked at (the log's image). Frames are made on one canvas, reused: a frame
holds until the next one is made (copy it to keep it).

Two kinds of clean image:

- plain (landmarks on black): the exact-coverage render, blurred, as mono8; bit for bit what
  :func:`~uvs.world.render.degrade` made before noise;
- a scene's (:class:`~uvs.world.scene_render.Camera`): the float composition of the region
  the camera and the features need, blurred in float; each frame scales it by its exposure
  gain, adds its noise, then rounds to mono8.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from uvs.world.render import grey

Box = tuple[int, int, int, int]  # x0, y0, x1, y1 on the canvas, exclusive ends


@dataclass
class Clean:
    """A pose's clean image: ``image`` on ``region`` of the canvas (the whole canvas for a
    plain scene), ``fill`` the grey everywhere else, ``exact`` for a mono8 image that frames
    add their noise to as is (plain), else float32 scaled by each frame's gain first."""

    image: np.ndarray
    region: Box
    fill: float
    exact: bool


def intersect(a: Box, b: Box) -> Box | None:
    x0, y0, x1, y1 = max(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), min(a[3], b[3])
    return (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else None


class Frames:
    """Frames at one canvas size from ``make_clean(cam2world, jitter, rng)``.

    ``key(cam2world)`` says what the clean image depends on (the pose and where the landmarks
    are); a frame whose key matches the last one's, without vertex jitter, reuses its clean
    image. ``gain()`` is the frame's exposure (1 for a plain scene).
    """

    def __init__(self, shape: tuple[int, int], make_clean: Callable[..., Clean],
                 key: Callable[[np.ndarray], bytes], gain: Callable[[], float],
                 grey_noise: float, jitter: float, rng: np.random.Generator,
                 view_rng: np.random.Generator):
        self.shape = shape
        self.make_clean, self.key, self.gain = make_clean, key, gain
        self.grey_noise, self.jitter = grey_noise, jitter
        self.rng, self.view_rng = rng, view_rng
        self._key: bytes | None = None
        self._clean: Clean | None = None
        self._pending: tuple[np.ndarray, Clean, float, Box | None] | None = None
        self.made = 0  # clean images made (the rest of the frames reused one)
        # a frame's canvas and its noise, reused frame after frame: a fresh megabyte canvas
        # costs more in page faults than the whole noise draw
        self._canvas: np.ndarray | None = None
        self._scratch: np.ndarray | None = None

    def clean(self, cam2world: np.ndarray) -> Clean:
        if self.jitter > 0:  # every frame's vertices move: nothing to reuse
            self.made += 1
            return self.make_clean(cam2world, self.jitter, self.rng)
        key = self.key(cam2world)
        if key != self._key or self._clean is None:
            self._clean, self._key = self.make_clean(cam2world, 0.0, None), key
            self.made += 1
        return self._clean

    def frame(self, cam2world: np.ndarray, window: Box | None = None) -> np.ndarray:
        """One mono8 frame of the canvas whose pixels in ``window`` (None: all) are final; the
        others are final once :meth:`complete` has run. The array is the next frame's too:
        copy it to keep it."""
        clean = self.clean(cam2world)
        gain = self.gain()
        if clean.exact and self.grey_noise <= 0 and gain == 1.0:
            self._pending = None
            return clean.image  # shared: a frame is never written to
        read = clean.region if window is None else intersect(window, clean.region)
        if self._canvas is None:
            self._canvas = np.empty(self.shape, np.uint8)
        # the pixels beyond ``read`` are filled in by complete(), if the frame is looked at;
        # those of the window beyond the clean region are the plain fill now
        out = self._base(clean, gain, self._canvas, later=read != clean.region)
        if window is not None and read != window:
            x0, y0 = max(window[0], 0), max(window[1], 0)
            out[y0:max(window[3], y0), x0:max(window[2], x0)] = self._fill(clean, gain)
        if read is not None:
            self._noisy(out, clean, gain, read, self.rng)
        self._pending = None if read == clean.region else (out, clean, gain, read)
        return out

    def complete(self) -> None:
        """The last frame's pixels outside its window made final (noise from the view's own
        stream): the frame as a viewer sees it."""
        if self._pending is None:
            return
        out, clean, gain, read = self._pending
        self._pending = None
        kept = None if read is None else out[read[1]:read[3], read[0]:read[2]].copy()
        if not clean.exact:
            out[...] = self._fill(clean, gain)
        self._noisy(out, clean, gain, clean.region, self.view_rng)
        if read is not None:
            out[read[1]:read[3], read[0]:read[2]] = kept

    def drop(self) -> None:
        """The last frame will not be looked at."""
        self._pending = None

    def mean(self, cam2world: np.ndarray, frames: int) -> np.ndarray:
        """The mean of ``frames`` frames at rest, rounded to mono8: the clean image at the
        frames' mean gain with one draw of noise of std grey_noise / sqrt(frames) (the mean of
        independent Gaussian noise; exact but for rounding and clipping at 0 and 255). With
        vertex jitter every frame is rendered and the frames are averaged."""
        if self.jitter > 0:
            total = np.zeros(self.shape)
            for _ in range(frames):
                total += self.frame(cam2world)
            return np.rint(total / frames).astype(np.uint8)
        clean = self.clean(cam2world)
        gain = float(np.mean([self.gain() for _ in range(frames)]))
        out = self._base(clean, gain, np.empty(self.shape, np.uint8))
        self._noisy(out, clean, gain, clean.region, self.rng, self.grey_noise / np.sqrt(frames))
        return out

    def _base(self, clean: Clean, gain: float, out: np.ndarray,
              later: bool = False) -> np.ndarray:
        """``out`` before its noise: the clean image of a plain scene, else the fill grey
        beyond the clean region (left as it was where ``later`` pixels are left to
        :meth:`complete`: a canvas the camera mostly does not read)."""
        if clean.exact:
            np.copyto(out, clean.image)
        elif not later:
            out.fill(self._fill(clean, gain))
        return out

    @staticmethod
    def _fill(clean: Clean, gain: float) -> np.uint8:
        return np.uint8(np.clip(np.rint(clean.fill * gain), 0, 255))

    def _noisy(self, out: np.ndarray, clean: Clean, gain: float, box: Box,
               rng: np.random.Generator, std: float | None = None) -> None:
        """``out`` on ``box`` (inside the clean region): the clean image times the gain plus
        grey noise of ``std`` (default grey_noise), rounded and clipped to mono8."""
        x0, y0, x1, y1 = box
        rx, ry = clean.region[:2]
        src = clean.image[y0 - ry:y1 - ry, x0 - rx:x1 - rx]
        std = self.grey_noise if std is None else std
        h, w = src.shape
        if self._scratch is None or self._scratch.shape[0] < h or self._scratch.shape[1] < w:
            self._scratch = np.empty(self.shape, np.float32)
        level = self._scratch[:h, :w]
        if std > 0:
            grey(src.shape, std, rng, out=level)
        else:
            level.fill(0.0)
        # src times the gain plus the noise, rounded to the nearest (half to even) and
        # saturated to mono8, in one pass
        cv2.addWeighted(src, gain, level, 1.0, 0.0,
                        dst=out[y0:y1, x0:x1], dtype=cv2.CV_8U)
