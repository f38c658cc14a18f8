"""Wire a spec into a simulated run: scene, robot, blind controller, ground-truth evaluation."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from uvs.geometry import position_error, rotation_angle_deg
from uvs.records import Move, Outcome
from uvs.robots.free_flyer import FreeFlyer
from uvs.robots.scorbot import ScorbotER7
from uvs.servo import Controller
from uvs.sim import Scene
from uvs.spec import Spec


@dataclass(frozen=True)
class RunResult:
    """Outcome of a run with its ground-truth evaluation (never shown to the controller)."""

    outcome: Outcome
    position_error: float
    orientation_error: float  # degrees
    start_distance: float
    path_length: float

    @property
    def path_ratio(self) -> float:
        return self.path_length / self.start_distance if self.start_distance > 0 else np.inf

    def success(self, position_tol: float = 0.01, orientation_tol: float = 1.0) -> bool:
        """Within ``position_tol`` of the start-target distance and ``orientation_tol`` deg."""
        return (self.position_error <= position_tol * self.start_distance
                and self.orientation_error < orientation_tol)

    def summary(self) -> str:
        o = self.outcome
        return (f"status: {o.status} ({o.reason})\n"
                f"moves: {o.moves}\n"
                f"final |omega|: {o.omega_norm:.3g}\n"
                f"position error: {self.position_error:.4g} "
                f"({100 * self.position_error / max(self.start_distance, 1e-12):.3g}% of the "
                f"start-target distance {self.start_distance:.4g})\n"
                f"orientation error: {self.orientation_error:.3g} deg\n"
                f"path ratio: {self.path_ratio:.3g}")


class Run:
    """One experiment: iterate :meth:`moves`, then read :attr:`result`.

    ``render`` adds each move's image to its record (the log needs it; a benchmark may not).
    """

    def __init__(self, spec: Spec, render: bool = True,
                 start2world: np.ndarray | None = None, pixel_noise: float | None = None,
                 start_joints: np.ndarray | None = None):
        self.spec = spec
        self.render = render
        self.target2world = spec.cam2world("target")
        self.target_joints = spec.joints("target")
        self.robot: FreeFlyer | ScorbotER7
        if spec.robot.model == "scorbot_er7":
            joints = spec.joints("start") if start_joints is None else start_joints
            assert joints is not None
            self.robot = ScorbotER7(joints, spec.robot.control, spec.robot.flange2camera())
        else:
            self.robot = FreeFlyer(spec.cam2world("start") if start2world is None
                                   else start2world)
        self.start2world = self.robot.cam2world.copy()
        noise = spec.camera.pixel_noise if pixel_noise is None else pixel_noise
        self.scene = Scene(spec.landmark_objects(), spec.intrinsics(), self.target2world,
                           pixel_noise=noise, bounded=spec.camera.field_of_view == "bounded",
                           rng=spec.seed, features=spec.features, blur=spec.camera.blur,
                           grey_noise=spec.camera.grey_noise)
        intr = self.scene.intrinsics
        calibrated = (intr.focal_length, *intr.principal_point) \
            if spec.servo.fixation_mode == "computed" else None
        self.controller = Controller(
            measure=lambda: self.scene.measure(self.robot.cam2world),
            actuate=self.robot.actuate,
            actuators=self.robot.actuators, config=spec.servo_config(),
            calibrated_camera=calibrated)
        self.path_length = 0.0
        self.result: RunResult | None = None

    def moves(self) -> Iterator[Move]:
        last = self.robot.cam2world[:3, 3].copy()
        for move in self.controller.run():
            here = self.robot.cam2world[:3, 3]
            self.path_length += float(np.linalg.norm(here - last))
            last = here.copy()
            yield self._with_truth(move)
        self.result = self._evaluate(self.controller.outcome)

    def interrupt(self, reason: str = "interrupted by the user") -> RunResult:
        c = self.controller
        self.result = self._evaluate(Outcome("interrupted", reason, c.moves, c.norm()))
        return self.result

    def _with_truth(self, move: Move) -> Move:
        image = None
        if self.render:
            image = self.scene.last_image if self.scene.contours is not None \
                else self.scene.render(self.robot.cam2world)
        joints = self.robot.joints
        clip = getattr(self.robot, "last_clip", None)
        return dataclasses.replace(move, cam2world=self.robot.cam2world.copy(),
                                   target2world=self.target2world,
                                   joints=None if joints is None else joints.copy(),
                                   target_joints=self.target_joints, image=image,
                                   points=self.controller.last.points,
                                   robot_note=clip.reason if clip is not None and clip.clipped
                                   and move.move > 0 else "")

    def _evaluate(self, outcome: Outcome | None) -> RunResult:
        assert outcome is not None
        return RunResult(outcome,
                         position_error(self.robot.cam2world, self.target2world),
                         rotation_angle_deg(self.robot.cam2world, self.target2world),
                         position_error(self.start2world, self.target2world),
                         self.path_length)


def run_spec(spec: Spec, render: bool = False, on_move: Callable[[Move], None] | None = None,
             **kwargs) -> RunResult:
    """Run a spec to the end (no log); ``on_move`` sees every record."""
    run = Run(spec, render=render, **kwargs)
    for move in run.moves():
        if on_move is not None:
            on_move(move)
    assert run.result is not None
    return run.result
