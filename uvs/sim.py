"""The simulated world: landmarks, camera and robot, and the measurement the controller gets.

Ground truth lives here, for rendering and evaluation; the controller only ever receives the
:class:`~uvs.records.Measurement` that :meth:`Scene.measure` returns.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from uvs.camera import Intrinsics, depths, project
from uvs.features import affine_from_points, invariants
from uvs.landmarks import Landmark
from uvs.records import Measurement
from uvs.render import render


class Scene:
    """Landmarks seen by a camera; measures omega against a target view recorded at start-up."""

    def __init__(self, landmarks: Sequence[Landmark], intrinsics: Intrinsics,
                 target2world: np.ndarray, pixel_noise: float = 0.0,
                 bounded: bool = False, rng: np.random.Generator | int | None = None):
        self.landmarks = list(landmarks)
        self.intrinsics = intrinsics
        self.pixel_noise = pixel_noise
        self.bounded = bounded
        self.rng = np.random.default_rng(rng)
        target_points = self.image_points(target2world, noise=False)
        if target_points is None:
            raise ValueError("a landmark is not visible from the target pose")
        self.target_points: list[np.ndarray] = target_points
        self.fixation_target = np.mean([p.mean(axis=0) for p in self.target_points], axis=0)

    def image_points(self, cam2world: np.ndarray, noise: bool = True) -> list[np.ndarray] | None:
        """(N_i, 2) pixel positions of each landmark's vertices; None if one is not visible."""
        out = []
        for lm in self.landmarks:
            world = lm.world_vertices()
            if np.any(depths(world, cam2world) <= 0):
                return None
            uv = project(world, cam2world, self.intrinsics)
            if noise and self.pixel_noise > 0:
                uv = uv + self.rng.normal(0.0, self.pixel_noise, uv.shape)
            out.append(uv)
        return out

    def measure(self, cam2world: np.ndarray) -> Measurement:
        """Omega of every landmark, from matched vertices (``features: points``)."""
        pts = self.image_points(cam2world)
        if pts is None:
            return Measurement(np.zeros(0), ok=False, reason="a landmark is behind the camera")
        w, h = self.intrinsics.width, self.intrinsics.height
        if self.bounded:
            for i, p in enumerate(pts):
                if np.any((p < -0.5) | (p > np.array([w - 0.5, h - 0.5]))):
                    return Measurement(np.zeros(0), ok=False,
                                       reason=f"landmark {i} is partly outside the image")
        omega = np.concatenate([invariants(affine_from_points(t, p), w)
                                for t, p in zip(self.target_points, pts, strict=True)])
        point = np.mean([p.mean(axis=0) for p in pts], axis=0)
        return Measurement(omega, fixation_point=point, fixation_target=self.fixation_target,
                           points=tuple(pts))

    def render(self, cam2world: np.ndarray) -> np.ndarray:
        return render(self.landmarks, cam2world, self.intrinsics)
