"""The simulated world: landmarks, camera and robot, and the measurement the controller gets.

Ground truth lives here, for rendering and evaluation; the controller only ever receives the
:class:`~uvs.records.Measurement` that :meth:`Scene.measure` returns.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from uvs.errors import TargetViewError
from uvs.layout import PERSPECTIVE_GAIN
from uvs.records import Measurement
from uvs.vectors import mean_rows
from uvs.vision.affine import fixation_point
from uvs.vision.contours import ContourFeatures
from uvs.vision.extractor import contour_extractor, designated_extractor
from uvs.vision.projective import appearance_of
from uvs.vision.texture import TextureFeatures
from uvs.vision.tracking import MARGIN_FRACTION, MARGIN_PX, TrackedContours
from uvs.world.camera import Intrinsics, in_front, in_image, project_camera, to_camera
from uvs.world.frames import Box, Clean, Frames
from uvs.world.landmarks import Landmark
from uvs.world.render import coverage, degrade, image_polygon, render, render_view
from uvs.world.scene_render import Camera, Exposure, Look

# a scene is composed this far around a landmark, in its image size, and at least REACH_PX:
# the tracker's window, and a margin for the blur
REACH = MARGIN_FRACTION + 0.1
REACH_PX = MARGIN_PX + 8


def _beyond_exposure(look: Look) -> bool:
    """A scene with a background, light or distractors, not only a changing exposure."""
    return bool(look.level or look.contrast or look.image or look.light is not None
                or look.distractors)


def canvas_of(intrinsics: Intrinsics, bounded: bool, features: str) -> tuple[int, Intrinsics]:
    """The pad and the intrinsics of the canvas images are made on: with contours and an
    unbounded field of view, padded by half the image width on each side (so a landmark
    partly outside the frame is still measured whole); else the camera's own."""
    pad = 0 if bounded or features != "contours" else intrinsics.width // 2
    w, h = intrinsics.width, intrinsics.height
    return pad, Intrinsics(w + 2 * pad, h + 2 * pad, intrinsics.focal_length,
                           intrinsics.projection, intrinsics.distortion)


def texture_designations(landmarks: Sequence[Landmark], target2world: np.ndarray,
                         canvas: Intrinsics) -> list[np.ndarray]:
    """Each landmark's pixels at the target pose (at least half covered): the patches that
    direct alignment is taught with."""
    out = []
    for lm in landmarks:
        mask = np.zeros((canvas.height, canvas.width), bool)
        uv = image_polygon(lm, target2world, canvas)
        if len(uv):
            cov, r0, c0 = coverage(uv, canvas.height, canvas.width)
            mask[r0:r0 + cov.shape[0], c0:c0 + cov.shape[1]] = cov >= 0.5
        out.append(mask)
    return out


def designations(look: Look, landmarks: Sequence[Landmark], target2world: np.ndarray,
                 canvas: Intrinsics) -> list[np.ndarray]:
    """Each landmark's pixels in the target view of a realistic scene (where a user would
    point at it): what the tracker is taught with."""
    return Camera(look, landmarks, target2world, canvas).designations(landmarks, target2world,
                                                                      canvas)


class Scene:
    """Landmarks seen by a camera; measures omega against a target view recorded at start-up."""

    def __init__(self, landmarks: Sequence[Landmark], intrinsics: Intrinsics,
                 target2world: np.ndarray, pixel_noise: float = 0.0,
                 bounded: bool = False,
                 rng: np.random.Generator | np.random.SeedSequence | int | None = None,
                 features: str = "points", blur: float = 0.0, grey_noise: float = 0.0,
                 appearance: str = "affine", look: Look | None = None,
                 target_frames: int = 1, gain: float = PERSPECTIVE_GAIN):
        self.landmarks = list(landmarks)
        self.intrinsics = intrinsics
        self.pixel_noise = pixel_noise
        self.bounded = bounded
        self.rng = np.random.default_rng(rng)
        self.features, self.blur, self.grey_noise = features, blur, grey_noise
        self.appearance, self.gain = appearance, gain  # gain: projective's px, py
        target_points = self.image_points(target2world, noise=False)
        if target_points is None:
            raise TargetViewError("a landmark is not visible from the target pose")
        self.target_points: list[np.ndarray] = target_points
        self.fixation_target = fixation_point([p.mean(axis=0) for p in self.target_points])
        self.contours: ContourFeatures | TrackedContours | TextureFeatures | None = None
        w, h = intrinsics.width, intrinsics.height
        self.pad, self.canvas = canvas_of(intrinsics, bounded, features)
        # a scene's camera: for contours, and for textures beyond the exposure alone
        self.camera = Camera(look, self.landmarks, target2world, self.canvas) \
            if look is not None and (features == "contours" or (
                features == "texture" and _beyond_exposure(look))) else None
        # textured landmarks in a plain scene: only the exposure changes (scene.exposure)
        self.exposure = self.camera.exposure if self.camera is not None else \
            Exposure(look) if look is not None and features == "texture" else None
        self.frames = Frames((self.canvas.height, self.canvas.width), self._clean, self._key,
                             self.exposure.gain if self.exposure is not None else lambda: 1.0,
                             grey_noise, pixel_noise, self.rng, self.rng.spawn(1)[0])
        self._last_image: np.ndarray | None = None
        if features == "contours":
            self.target_image = self.target_view(target2world, target_frames, look)
            inset = (self.pad, self.pad, self.pad + w, self.pad + h)
            # a realistic scene: landmarks designated in the target view, tracked by windows
            marks = None if self.camera is None else \
                self.camera.designations(self.landmarks, target2world, self.canvas)
            self.contours = contour_extractor(self.target_image, len(self.landmarks), w, inset,
                                              marks, appearance, gain)
        elif features == "texture":  # each landmark's pixels at the target designate its patch
            self.target_image = self.target_view(target2world, target_frames, look)
            self.contours = designated_extractor(
                self.target_image, texture_designations(self.landmarks, target2world,
                                                        self.canvas), "texture", appearance,
                gain)

    def target_view(self, target2world: np.ndarray, frames: int,
                    look: Look | None) -> np.ndarray:
        """The target image as a user would teach it: with image noise (vertex jitter, grey
        noise, exposure flicker) the mean of ``frames`` frames at the target, so that the
        servo does not aim at one frame's noise; noise-free, one frame."""
        noisy = self.pixel_noise > 0 or self.grey_noise > 0 or \
            (look is not None and look.flicker > 0)
        if frames <= 1 or not noisy:
            return self.camera_image(target2world)
        return self.frames.mean(target2world, frames)

    def camera_image(self, cam2world: np.ndarray) -> np.ndarray:
        """What the camera records (on the padded canvas): vertex jitter, blur, grey noise;
        with a scene also the background, light, distractors and exposure."""
        img = self.frames.frame(cam2world)
        self.frames.complete()
        return img.copy()  # the frames' canvas is the next frame's

    def _key(self, cam2world: np.ndarray) -> bytes:
        """What a clean image depends on: the pose and where the landmarks are."""
        return cam2world.tobytes() + b"".join(lm.plane2world.tobytes() for lm in self.landmarks)

    def _clean(self, cam2world: np.ndarray, jitter: float,
               rng: np.random.Generator | None) -> Clean:
        """The clean image of a pose: plain, the render blurred (mono8, the whole canvas);
        with a scene, the float composition of the region the camera and the features need,
        blurred."""
        ch, cw = self.canvas.height, self.canvas.width
        if self.camera is None:
            img = render(self.landmarks, cam2world, self.canvas, jitter, rng)
            return Clean(degrade(img, self.blur), (0, 0, cw, ch), 0.0, True)
        region = self._region(cam2world)
        img, fill = self.camera.clean(self.landmarks, cam2world, self.canvas, region, jitter,
                                      rng)
        if self.blur > 0:
            img = cv2.GaussianBlur(img, (0, 0), self.blur)
        return Clean(img, region, fill, False)

    def _region(self, cam2world: np.ndarray) -> Box:
        """The part of the canvas a scene is composed on: the camera's frame, and around each
        landmark as far as the tracker's window reaches (the rest of the padded canvas, which
        the camera does not see, is the backdrop's plain grey)."""
        ch, cw = self.canvas.height, self.canvas.width
        p, w, h = self.pad, self.intrinsics.width, self.intrinsics.height
        x0, y0, x1, y1 = p, p, p + w, p + h
        if not p:
            return 0, 0, cw, ch
        for lm in self.landmarks:
            uv = image_polygon(lm, cam2world, self.canvas)
            if len(uv) == 0:
                continue
            lo, hi = uv.min(axis=0), uv.max(axis=0)
            grow = max(REACH * float((hi - lo).max()), REACH_PX)
            x0, y0 = min(x0, int(lo[0] - grow)), min(y0, int(lo[1] - grow))
            x1, y1 = max(x1, int(hi[0] + grow) + 1), max(y1, int(hi[1] + grow) + 1)
        return max(x0, 0), max(y0, 0), min(x1, cw), min(y1, ch)

    @property
    def last_image(self) -> np.ndarray | None:
        """The camera's frame (not the canvas) of the last measurement: what the log shows;
        a copy, since the frames' canvas is the next frame's."""
        if self._last_image is not None:
            self.frames.complete()
            return self.frame(self._last_image).copy()
        return None

    def frame(self, canvas_image: np.ndarray) -> np.ndarray:
        """The camera's own frame cut from the padded canvas."""
        p, w, h = self.pad, self.intrinsics.width, self.intrinsics.height
        return canvas_image[p:p + h, p:p + w] if p else canvas_image
    def image_points(self, cam2world: np.ndarray, noise: bool = True) -> list[np.ndarray] | None:
        """(N_i, 2) pixel positions of each landmark's vertices; None if one is not visible."""
        out = []
        for lm in self.landmarks:
            camera = to_camera(lm.world_vertices(), cam2world)  # once for depth and pixels
            if not (camera[:, 2] > 0).all():
                return None
            uv = project_camera(camera, self.intrinsics)
            if noise and self.pixel_noise > 0:
                uv = uv + self.rng.normal(0.0, self.pixel_noise, uv.shape)
            out.append(uv)
        return out

    def measure(self, cam2world: np.ndarray) -> Measurement:
        """Omega of every landmark, from matched vertices or from contours in the image."""
        if self.contours is not None:
            if not all(in_front(lm.world_vertices(), cam2world) for lm in self.landmarks):
                self.frames.drop()
                self._last_image = render(self.landmarks, cam2world, self.canvas)
                return Measurement(np.zeros(0), ok=False,
                                   reason="a landmark is behind the camera")
            # grey noise only where the features read (the rest when the frame is looked at)
            img = self.frames.frame(cam2world, self.contours.window())
            self._last_image = img
            return self.contours.measure(img)
        pts = self.image_points(cam2world)
        if pts is None:
            return Measurement(np.zeros(0), ok=False, reason="a landmark is behind the camera")
        w = self.intrinsics.width
        if self.bounded:  # the camera sees the points as measured, noise and all
            for i, p in enumerate(pts):
                if not in_image(p, self.intrinsics):
                    return Measurement(np.zeros(0), ok=False,
                                       reason=f"landmark {i} is partly outside the image")
        omega = np.concatenate([appearance_of(t, p, w, self.appearance, self.gain)
                                for t, p in zip(self.target_points, pts, strict=True)])
        point = fixation_point([mean_rows(p) for p in pts])
        return Measurement(omega, fixation_point=point, fixation_target=self.fixation_target,
                           points=tuple(pts), extents=tuple(pts),
                           target_extents=tuple(self.target_points),
                           image_size=(w, self.intrinsics.height))

    def tick(self) -> None:
        """The robot made a move (the exposure of a scene drifts with moves)."""
        if self.exposure is not None:
            self.exposure.tick()

    def move_landmarks(self, motion: np.ndarray) -> None:
        """Apply a rigid world motion (4, 4) to every landmark (moving targets)."""
        self.landmarks = [Landmark(lm.vertices, motion @ lm.plane2world)
                          for lm in self.landmarks]

    def render(self, cam2world: np.ndarray) -> np.ndarray:
        """The noise-free image in the camera's frame, for viewing: the log's image with point
        features (whose omega comes from the matched vertices, not from this image)."""
        return render_view(self.landmarks, cam2world, self.intrinsics)
