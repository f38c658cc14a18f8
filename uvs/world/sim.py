"""The simulated world: landmarks, camera and robot, and the measurement the controller gets.

Ground truth lives here, for rendering and evaluation; the controller only ever receives the
:class:`~uvs.records.Measurement` that :meth:`Scene.measure` returns.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from uvs.errors import TargetViewError
from uvs.records import Measurement
from uvs.vision.affine import fixation_point
from uvs.vision.contours import ContourFeatures
from uvs.vision.extractor import contour_extractor
from uvs.vision.projective import appearance_of
from uvs.vision.tracking import TrackedContours
from uvs.world.camera import Intrinsics, in_front, in_image, project
from uvs.world.landmarks import Landmark
from uvs.world.render import degrade, render, render_view
from uvs.world.scene_render import Camera, Look


def canvas_of(intrinsics: Intrinsics, bounded: bool, features: str) -> tuple[int, Intrinsics]:
    """The pad and the intrinsics of the canvas images are made on: with contours and an
    unbounded field of view, padded by half the image width on each side (so a landmark
    partly outside the frame is still measured whole); else the camera's own."""
    pad = 0 if bounded or features != "contours" else intrinsics.width // 2
    w, h = intrinsics.width, intrinsics.height
    return pad, Intrinsics(w + 2 * pad, h + 2 * pad, intrinsics.focal_length,
                           intrinsics.projection, intrinsics.distortion)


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
                 target_frames: int = 1):
        self.landmarks = list(landmarks)
        self.intrinsics = intrinsics
        self.pixel_noise = pixel_noise
        self.bounded = bounded
        self.rng = np.random.default_rng(rng)
        self.features, self.blur, self.grey_noise = features, blur, grey_noise
        self.appearance = appearance
        self.last_image: np.ndarray | None = None
        target_points = self.image_points(target2world, noise=False)
        if target_points is None:
            raise TargetViewError("a landmark is not visible from the target pose")
        self.target_points: list[np.ndarray] = target_points
        self.fixation_target = fixation_point([p.mean(axis=0) for p in self.target_points])
        self.contours: ContourFeatures | TrackedContours | None = None
        w, h = intrinsics.width, intrinsics.height
        self.pad, self.canvas = canvas_of(intrinsics, bounded, features)
        self.camera = Camera(look, self.landmarks, target2world, self.canvas) \
            if look is not None and features == "contours" else None
        if features == "contours":
            self.target_image = self.target_view(target2world, target_frames, look)
            inset = (self.pad, self.pad, self.pad + w, self.pad + h)
            # a realistic scene: landmarks designated in the target view, tracked by windows
            marks = None if self.camera is None else \
                self.camera.designations(self.landmarks, target2world, self.canvas)
            self.contours = contour_extractor(self.target_image, len(self.landmarks), w, inset,
                                              marks, appearance)

    def target_view(self, target2world: np.ndarray, frames: int,
                    look: Look | None) -> np.ndarray:
        """The target image as a user would teach it: with image noise (vertex jitter, grey
        noise, exposure flicker) the mean of ``frames`` frames at the target, so that the
        servo does not aim at one frame's noise; noise-free, one frame."""
        noisy = self.pixel_noise > 0 or self.grey_noise > 0 or \
            (look is not None and look.flicker > 0)
        if frames <= 1 or not noisy:
            return self.camera_image(target2world)
        total = np.zeros((self.canvas.height, self.canvas.width))
        for _ in range(frames):
            total += self.camera_image(target2world)
        return np.rint(total / frames).astype(np.uint8)

    def camera_image(self, cam2world: np.ndarray) -> np.ndarray:
        """What the camera records (on the padded canvas): vertex jitter, blur, grey noise;
        with a scene also the background, light, distractors and exposure."""
        if self.camera is not None:
            img = self.camera.frame(self.landmarks, cam2world, self.canvas, self.pixel_noise,
                                    self.rng)
        else:
            img = render(self.landmarks, cam2world, self.canvas, self.pixel_noise, self.rng)
        return degrade(img, self.blur, self.grey_noise, self.rng)

    def frame(self, canvas_image: np.ndarray) -> np.ndarray:
        """The camera's own frame cut from the padded canvas."""
        p, w, h = self.pad, self.intrinsics.width, self.intrinsics.height
        return canvas_image[p:p + h, p:p + w] if p else canvas_image
    def image_points(self, cam2world: np.ndarray, noise: bool = True) -> list[np.ndarray] | None:
        """(N_i, 2) pixel positions of each landmark's vertices; None if one is not visible."""
        out = []
        for lm in self.landmarks:
            world = lm.world_vertices()
            if not in_front(world, cam2world):
                return None
            uv = project(world, cam2world, self.intrinsics)
            if noise and self.pixel_noise > 0:
                uv = uv + self.rng.normal(0.0, self.pixel_noise, uv.shape)
            out.append(uv)
        return out

    def measure(self, cam2world: np.ndarray) -> Measurement:
        """Omega of every landmark, from matched vertices or from contours in the image."""
        if self.contours is not None:
            if not all(in_front(lm.world_vertices(), cam2world) for lm in self.landmarks):
                self.last_image = self.frame(render(self.landmarks, cam2world, self.canvas))
                return Measurement(np.zeros(0), ok=False,
                                   reason="a landmark is behind the camera")
            img = self.camera_image(cam2world)
            self.last_image = self.frame(img)  # the camera's frame (logged); not the canvas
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
        omega = np.concatenate([appearance_of(t, p, w, self.appearance)
                                for t, p in zip(self.target_points, pts, strict=True)])
        point = fixation_point([p.mean(axis=0) for p in pts])
        return Measurement(omega, fixation_point=point, fixation_target=self.fixation_target,
                           points=tuple(pts), extents=tuple(pts),
                           target_extents=tuple(self.target_points),
                           image_size=(w, self.intrinsics.height))

    def tick(self) -> None:
        """The robot made a move (the exposure of a scene drifts with moves)."""
        if self.camera is not None:
            self.camera.tick()

    def move_landmarks(self, motion: np.ndarray) -> None:
        """Apply a rigid world motion (4, 4) to every landmark (moving targets)."""
        self.landmarks = [Landmark(lm.vertices, motion @ lm.plane2world)
                          for lm in self.landmarks]

    def render(self, cam2world: np.ndarray) -> np.ndarray:
        """The noise-free image in the camera's frame, for viewing: the log's image with point
        features (whose omega comes from the matched vertices, not from this image)."""
        return render_view(self.landmarks, cam2world, self.intrinsics)
