"""CALIBRATED BASELINE as a servo method (``servo.method: ibvs``): classical IBVS driving the
simulated robot through the same measure and actuate calls as the uncalibrated methods, with
the beliefs of ``servo.ibvs`` (focal length, principal point, depths; null = the truth). It
assumes no lens distortion and an actuator frame equal to the camera frame: where the
simulator says otherwise (``camera.distortion``, ``robot.mount_rotation``,
``robot.actuation``), its beliefs are wrong, as a real calibration's would be.

It is the one controller that reads ground truth, and only what its beliefs name: the true
focal length and principal point when not given, the true depth of every vertex with
``depth: true``, and their depths in the target view with ``depth: target``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from uvs.baselines.ibvs import Gain, control_law, interaction_matrix, normalised
from uvs.records import Measurement, Move
from uvs.servo.progress import Progress

NOTE = "calibrated IBVS"


@dataclass(frozen=True)
class Beliefs:
    """What the calibrated baseline is told: intrinsics and a source of depths."""

    focal_length: float
    principal_point: np.ndarray
    depths: Callable[[], np.ndarray]  # (N,) depth of every vertex, landmark after landmark
    gain: Gain


class IbvsController(Progress):
    """Same interface as :class:`uvs.servo.Controller` for :class:`uvs.runs.run.Run`."""

    def __init__(self, measure: Callable[[], Measurement], actuate: Callable[[np.ndarray], object],
                 count: int, beliefs: Beliefs, desired_px: list[np.ndarray], tolerance: float,
                 max_moves: int, to_command: Callable[[np.ndarray], np.ndarray] | None = None):
        super().__init__()
        self._measure, self._actuate, self.count = measure, actuate, count
        # the robot's command for a camera twist: the free flyer's own axes, or an arm's
        # through its kinematics (uvs.baselines.ibvs_arm)
        self.to_command = to_command
        self.beliefs, self.tolerance, self.max_moves = beliefs, tolerance, max_moves
        b = beliefs
        self.desired = np.vstack([(p - b.principal_point) / b.focal_length for p in desired_px])

    def norm(self) -> float:
        return float(np.linalg.norm(self.last.omega)) if self.last.omega.size else float("nan")

    def _record(self, command: np.ndarray, kind: str) -> Move:
        return Move(move=self.moves, kind=kind, command=command, omega=self.last.omega,
                    step_limit=np.zeros(self.count), note=NOTE, measurement=self.last)

    def run(self) -> Iterator[Move]:
        """Measure, stop or step, as the CALIBRATED baseline always has: one measurement a
        move (so that seeded pixel noise draws the same numbers as before it was a method)."""
        b = self.beliefs
        command = np.zeros(self.count)
        meas = self._measure()
        while True:
            if not meas:
                self.end("lost", f"move {self.moves}: {meas.reason}")
                return
            self.last = meas
            norm = self.norm()
            self.seen(norm)
            yield self._record(command, "start" if self.moves == 0 else "step")
            if norm < self.tolerance:
                self.end("converged", f"|omega| = {norm:.3g} < tolerance {self.tolerance:g}")
                return
            if self.moves >= self.max_moves:
                self.end("max_moves", f"move budget of {self.max_moves} spent")
                return
            xy = (np.vstack(meas.points) - b.principal_point) / b.focal_length
            e = (xy - self.desired).ravel()
            v = control_law(interaction_matrix(xy, b.depths()), e, b.gain)
            if not np.all(np.isfinite(v)):
                self.end("diverged", f"move {self.moves}: velocity not finite")
                return
            command = np.concatenate([v[:3], np.degrees(v[3:])])
            if self.to_command is not None:
                command = self.to_command(command)
            self._actuate(command)
            self.moves += 1
            self.frames += 1  # one measurement a move
            meas = self._measure()


def beliefs_of(spec, scene, robot, target2world: np.ndarray) -> Beliefs:
    """The baseline's beliefs from ``servo.ibvs`` (null = the truth of the simulator)."""
    cfg = spec.servo.ibvs
    intr = spec.intrinsics()
    f = intr.focal_length if cfg.focal_length is None else float(cfg.focal_length)
    pp = intr.principal_point if cfg.principal_point is None \
        else np.asarray(cfg.principal_point, float)

    def vertices() -> np.ndarray:
        return np.vstack([lm.world_vertices() for lm in scene.landmarks])

    if cfg.depth is True:
        def depths() -> np.ndarray:  # CALIBRATED: the true depth of every point, every move
            return normalised(vertices(), robot.cam2world)[1]
    elif cfg.depth == "target":
        at_target = normalised(vertices(), target2world)[1]

        def depths() -> np.ndarray:
            return at_target
    else:
        constant = np.full(len(vertices()), float(cfg.depth))

        def depths() -> np.ndarray:
            return constant
    return Beliefs(f, pp, depths, Gain(cfg.gain, cfg.adaptive))
