"""Monte-Carlo comparison of servo methods from the same seeded start poses (pure computation)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uvs.camera import depths
from uvs.geometry import look_at
from uvs.run import run_spec
from uvs.spec import Spec


def random_starts(spec: Spec, count: int, box: float = 4.0, aim: float = 0.5,
                  roll: float = 10.0, rng: int | None = 0) -> list[np.ndarray]:
    """``count`` start poses ``cam2world`` around the spec's target position.

    Positions uniform within +-``box`` on each axis of the target's; the camera looks at the
    landmarks' centroid displaced by up to +-``aim`` per axis, rolled by up to +-``roll`` degrees;
    poses with a landmark behind the camera are redrawn.
    """
    gen = np.random.default_rng(rng)
    centre = np.mean([lm.world_vertices().mean(axis=0) for lm in spec.landmark_objects()], axis=0)
    target = np.asarray(spec.target.position, float)
    out: list[np.ndarray] = []
    while len(out) < count:
        pos = target + gen.uniform(-box, box, 3)
        aim_at = centre + gen.uniform(-aim, aim, 3)
        if np.linalg.norm(aim_at - pos) < 1e-6:
            continue
        pose = look_at(pos, aim_at)
        angle = np.radians(gen.uniform(-roll, roll))
        c, s = np.cos(angle), np.sin(angle)
        pose[:3, :3] = pose[:3, :3] @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        if all(np.all(depths(lm.world_vertices(), pose) > 0) for lm in spec.landmark_objects()):
            out.append(pose)
    return out


@dataclass(frozen=True)
class Trial:
    method: str
    noise: float
    start: int
    status: str
    success: bool
    moves: int
    path_ratio: float
    position_error: float
    orientation_error: float


def with_method(spec: Spec, method: str, **servo) -> Spec:
    """A copy of ``spec`` with another servo method (and other servo keys)."""
    return spec.model_copy(update={"servo": spec.servo.model_copy(
        update={"method": method, **servo})})


def trial(spec: Spec, method: str, index: int, start: np.ndarray, noise: float = 0.0,
          position_tol: float = 0.01) -> Trial:
    result = run_spec(with_method(spec, method), start2world=start, pixel_noise=noise)
    return Trial(method, noise, index, result.outcome.status,
                 result.success(position_tol), result.outcome.moves, result.path_ratio,
                 result.position_error, result.orientation_error)


def summarise(trials: list[Trial]) -> dict[str, float]:
    ok = [t for t in trials if t.success]
    return {
        "runs": len(trials),
        "success": len(ok) / max(len(trials), 1),
        "median_moves": float(np.median([t.moves for t in trials])),
        "p90_moves": float(np.percentile([t.moves for t in trials], 90)),
        "median_path_ratio": float(np.median([t.path_ratio for t in trials])),
        "median_position_error": float(np.median([t.position_error for t in trials])),
        "median_orientation_error": float(np.median([t.orientation_error for t in trials])),
        "diverged_or_lost": sum(t.status in ("diverged", "lost") for t in trials)
        / max(len(trials), 1),
    }
