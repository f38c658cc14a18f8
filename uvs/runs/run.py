"""Wire a spec into a simulated run: scene, robot, blind controller, ground-truth evaluation."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from uvs.baselines.ibvs_arm import arm_command
from uvs.baselines.ibvs_servo import IbvsController, beliefs_of
from uvs.geometry import euler_to_matrix, motion, position_error, rotation_angle_deg, transform
from uvs.records import Move, Outcome
from uvs.robots.actuation import Actuation
from uvs.robots.arm import Arm
from uvs.robots.free_flyer import FreeFlyer
from uvs.runs.timed import TimedWorld
from uvs.servo import Controller
from uvs.servo.continuous import ContinuousController
from uvs.servo.registry import controller_class
from uvs.spec.robot import build_arm
from uvs.spec.schema import Spec, TargetMotionSpec
from uvs.world.landmarks import carry, centroid
from uvs.world.render import render_view
from uvs.world.scene_render import Look
from uvs.world.sim import Scene


@dataclass(frozen=True)
class RunResult:
    """Outcome of a run with its ground-truth evaluation (never shown to the controller)."""

    outcome: Outcome
    position_error: float
    orientation_error: float  # degrees
    start_distance: float
    path_length: float
    joints_at_limit: int = -1  # an arm's joints at a limit when the run ended (-1: no joints)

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
                f"moves: {o.moves}"
                + (f" ({o.frames} camera frames: several averaged at rest)"
                   if o.frames > o.moves else "") + "\n"
                + (f"robot time: {o.seconds:.3g} s\n" if o.seconds is not None else "") +
                f"final |omega|: {o.omega_norm:.3g}"
                + (f" (best {o.best_norm:.3g} at move {o.best_move})"
                   if np.isfinite(o.best_norm) else "") + "\n"
                f"position error: {self.position_error:.4g} ({self._relative()})\n"
                f"orientation error: {self.orientation_error:.3g} deg\n"
                f"path ratio: "
                + (f"{self.path_ratio:.3g}" if self.start_distance > 0 else
                   f"none (path length {self.path_length:.4g} from a start at the target "
                   f"position)"))

    def _relative(self) -> str:
        if self.start_distance > 0:
            return (f"{100 * self.position_error / self.start_distance:.3g}% of the "
                    f"start-target distance {self.start_distance:.4g}")
        return "the start is at the target position: no relative error"


@dataclass(frozen=True)
class Start:
    """What a run takes instead of its spec's (a bench start); None keeps the spec's."""

    cam2world: np.ndarray | None = None  # a free flyer's start pose
    joints: np.ndarray | None = None  # an arm's start joints
    pixel_noise: float | None = None
    stream: int | None = None  # the bench start whose noise it draws (:class:`NoiseStreams`)


AS_SPEC = Start()  # the spec's own start and noise


class Run:
    """One experiment: iterate :meth:`moves`, then read :attr:`result`.

    ``render`` adds each move's image to its record (the log needs it; a benchmark may not);
    ``start`` overrides the spec's start and noise (:class:`Start`).
    """

    def __init__(self, spec: Spec, render: bool = True, start: Start = AS_SPEC):
        self.spec = spec
        self.streams = NoiseStreams.of(spec.seed, start.stream)
        self.render = render
        self.target2world = spec.cam2world("target")
        self.target_joints = spec.joints("target")
        self.robot: FreeFlyer | Arm
        if spec.robot.arm:
            joints = spec.joints("start") if start.joints is None else start.joints
            assert joints is not None
            self.robot = build_arm(spec.robot, joints, spec.fixed_camera())
        else:
            self.robot = FreeFlyer(spec.cam2world("start") if start.cam2world is None
                                   else start.cam2world, mount_matrix(spec))
        self.actuation = actuation_of(spec, self.robot.actuators.count, self.streams.actuation)
        # eye-to-hand: the servoed pose is the end link's, which carries the landmarks
        self.carried = spec.carried_planes()
        if self.carried:
            end = spec.end2world("target")
            assert end is not None
            self.target2world = end
        self.start2world = self.pose().copy()
        self.scene = make_scene(spec, pixel_noise=start.pixel_noise,
                                features="points" if spec.servo.method == "ibvs" else None,
                                streams=self.streams)
        self._carry()
        intr = self.scene.intrinsics
        calibrated = (intr.focal_length, intr.principal_point[0], intr.principal_point[1]) \
            if spec.servo.fixation_mode == "computed" else None
        self.continuous = spec.servo.timing.mode == "continuous"
        self.world_motion = None if self.continuous else world_motion(spec, self.scene)
        self._centre = centroid(self.scene.landmarks)  # continuous: what a target turns about
        self.controller: Controller | IbvsController | ContinuousController
        if self.continuous:
            timing, dyn = spec.servo.timing, spec.robot.dynamics
            self.world = TimedWorld(
                self._advance, lambda: self.scene.measure(self.robot.cam2world),
                self.robot.actuators.count, timing.rate, timing.latency, timing.exposure,
                None if dyn.max_velocity is None else np.asarray(dyn.max_velocity, float),
                None if dyn.max_acceleration is None else np.asarray(dyn.max_acceleration,
                                                                     float))
            kind = controller_class(spec.servo.method, "continuous")
            self.controller = kind(
                measure=self.world.measure, actuate=self.world.actuate,
                actuators=self.robot.actuators, config=spec.servo_config(),
                layout=spec.layout())
        elif spec.servo.method == "ibvs":  # CALIBRATED BASELINE
            self.controller = IbvsController(
                measure=lambda: self.scene.measure(self.robot.cam2world),
                actuate=self._actuate, count=self.robot.actuators.count,
                to_command=arm_command(self.robot) if isinstance(self.robot, Arm) else None,
                beliefs=beliefs_of(spec, self.scene, self.robot, spec.cam2world("target")),
                desired_px=self.scene.target_points, tolerance=spec.servo.tolerance,
                max_moves=spec.servo.max_moves)
        else:
            self.controller = Controller(
                measure=lambda: self.scene.measure(self.robot.cam2world),
                actuate=self._actuate,
                actuators=self.robot.actuators, config=spec.servo_config(),
                calibrated_camera=calibrated, layout=spec.layout(),
                joints=self.robot.read_joints if isinstance(self.robot, Arm) else None)
        self.path_length = 0.0
        self.result: RunResult | None = None

    def target_image(self) -> np.ndarray:
        """The camera's image of the target view (what the log shows as the target)."""
        scene = self.scene
        if scene.contours is not None:
            return scene.frame(scene.target_image)
        return render_view(self.spec.landmark_objects("target"), self.spec.cam2world("target"),
                           scene.intrinsics)

    def pose(self) -> np.ndarray:
        """The servoed pose (the truth): the camera's, or eye-to-hand the end link's."""
        if self.carried:
            assert isinstance(self.robot, Arm)
            return self.robot.end2world
        return self.robot.cam2world

    def _carry(self) -> None:
        """Landmarks on the end link go where it is."""
        if not self.carried:
            return
        assert isinstance(self.robot, Arm)
        self.scene.landmarks = carry(self.scene.landmarks, self.carried, self.robot.end2world)

    def _actuate(self, command: np.ndarray) -> object:
        """The robot moves; with a moving target the landmarks (and the target pose, which is
        defined relative to them) move on by one move's worth."""
        out = self.robot.actuate(self.actuation.execute(command))
        self._carry()
        self.scene.tick()
        if self.world_motion is not None:
            self.scene.move_landmarks(self.world_motion)
            self.target2world = self.world_motion @ self.target2world
        return out

    def _advance(self, displacement: np.ndarray, seconds: float) -> None:
        """Continuous timing: the robot makes ``displacement`` in ``seconds``, and a moving
        target moves on by its motion over that time (``target_motion`` is per second)."""
        self.robot.actuate(self.actuation.execute(displacement))
        self._carry()
        self.scene.tick()
        tm = self.spec.target_motion
        if tm is not None and (np.any(tm.velocity) or np.any(tm.angular_velocity)):
            step = target_step(tm, self._centre, seconds)
            self.scene.move_landmarks(step)
            self.target2world = step @ self.target2world

    def moves(self) -> Iterator[Move]:
        last = self.pose()[:3, 3].copy()
        for move in self.controller.run():
            here = self.pose()[:3, 3]
            self.path_length += float(np.linalg.norm(here - last))
            last = here.copy()
            yield self._with_truth(move)
        self.result = self._evaluate(self.controller.outcome)

    def interrupt(self, reason: str = "interrupted by the user") -> RunResult:
        c = self.controller
        self.result = self._evaluate(c.outcome_of("interrupted", reason))
        return self.result

    def _with_truth(self, move: Move) -> Move:
        image = None
        if self.render:
            image = self.scene.last_image if self.scene.contours is not None \
                else self.scene.render(self.robot.cam2world)
        joints = self.robot.joints
        clip = getattr(self.robot, "last_clip", None)
        last = move.measurement
        assert last is not None, "every controller's record carries its measurement"
        # the regions the extractor took in this move's image, drawn only for the log
        outlines = tuple(self.scene.contours.outlines()) if self.render and \
            self.spec.log.annotations and self.scene.contours is not None else ()
        return dataclasses.replace(move, cam2world=self.robot.cam2world.copy(),
                                   target2world=None if self.carried else self.target2world,
                                   end2world=self.pose().copy() if self.carried else None,
                                   target_end2world=self.target2world if self.carried
                                   else None,
                                   joints=None if joints is None else joints.copy(),
                                   target_joints=self.target_joints, image=image,
                                   points=last.points, outlines=outlines,
                                   fixation=(last.fixation_point, last.fixation_target)
                                   if self.spec.servo.fixation and last else None,
                                   robot_note=clip.reason if clip is not None and clip.clipped
                                   and move.move > 0 else "",
                                   features_note=getattr(self.scene.contours, "note", ""))

    def _evaluate(self, outcome: Outcome | None) -> RunResult:
        assert outcome is not None
        if self.continuous:  # the robot time the run took
            outcome = dataclasses.replace(outcome, seconds=self.controller.frames
                                          / self.spec.servo.timing.rate)
        return RunResult(outcome,
                         position_error(self.pose(), self.target2world),
                         rotation_angle_deg(self.pose(), self.target2world),
                         position_error(self.start2world, self.target2world),
                         self.path_length,
                         int(self.robot.at_limit().sum()) if isinstance(self.robot, Arm) else -1)


def mount_matrix(spec: Spec) -> np.ndarray:
    """The free flyer's actuator axes in its camera frame (``robot.mount_rotation``)."""
    return euler_to_matrix(spec.robot.mount_rotation)


def actuation_of(spec: Spec, count: int,
                 stream: np.random.SeedSequence | list[int] | None = None) -> Actuation:
    """The robot's execution errors (``robot.actuation``), seeded apart from pixel noise."""
    a = spec.robot.actuation
    return Actuation(count, a.scale_error, a.noise, a.backlash,
                     rng=[spec.seed, 0xAC7] if stream is None else stream)


@dataclass(frozen=True)
class NoiseStreams:
    """Where a run draws its noise from: the pixel and grey noise (the scene's generator), the
    actuation errors, and the exposure flicker.

    ``uvs run`` draws them from the spec's seed, as it always has. A bench run draws them from
    streams of its own, spawned from the spec's seed by the start's index (numpy's
    ``SeedSequence`` spawn keys), so that different starts see independent noise while the
    methods compared at one start share it (common random numbers: paired comparisons).
    """

    pixel: np.random.SeedSequence | int
    actuation: np.random.SeedSequence | list[int]
    flicker: np.random.SeedSequence | None  # None: the scene's own seed, as uvs run has it

    @classmethod
    def of(cls, seed: int, stream: int | None = None) -> NoiseStreams:
        if stream is None:
            return cls(seed, [seed, 0xAC7], None)
        pixel, actuation, flicker = np.random.SeedSequence(seed, spawn_key=(stream,)).spawn(3)
        return cls(pixel, actuation, flicker)


def make_scene(spec: Spec, pixel_noise: float | None = None, projection: str | None = None,
               features: str | None = None, streams: NoiseStreams | None = None) -> Scene:
    """The simulated world of a spec (``pixel_noise``, ``projection``, ``features`` override
    the spec's; ``streams``: where its noise comes from, by default the spec's seed)."""
    intr = spec.intrinsics()
    if projection:
        intr = dataclasses.replace(intr, projection=projection)
    streams = streams or NoiseStreams.of(spec.seed)
    return Scene(spec.landmark_objects(), intr, spec.cam2world("target"),
                 pixel_noise=spec.camera.pixel_noise if pixel_noise is None else pixel_noise,
                 bounded=spec.camera.field_of_view == "bounded", rng=streams.pixel,
                 features=features or spec.features, blur=spec.camera.blur,
                 grey_noise=spec.camera.grey_noise, appearance=spec.appearance,
                 look=look_of(spec, streams.flicker), target_frames=spec.camera.target_frames,
                 gain=spec.perspective_gain)


def look_of(spec: Spec, flicker_seed: np.random.SeedSequence | None = None) -> Look | None:
    """The spec's ``scene`` for the simulator (None: the plain black scene of the paper)."""
    sc = spec.scene
    if not sc.active:
        return None
    light = None
    if sc.light is not None:
        d = np.asarray(sc.light.direction, float)
        light = (d / np.linalg.norm(d), sc.light.ambient)
    b = sc.background
    return Look(b.level, b.texture, b.scale, b.image, light,
                tuple(lm.albedo for lm in spec.landmarks), sc.distractors, sc.exposure.drift,
                sc.exposure.flicker, spec.seed, flicker_seed)


def world_motion(spec: Spec, scene: Scene) -> np.ndarray | None:
    """(4, 4) motion of the landmarks per move: rotation about their centroid, then shift."""
    tm = spec.target_motion
    if tm is None or not (np.any(tm.velocity) or np.any(tm.angular_velocity)):
        return None
    return target_step(tm, centroid(scene.landmarks))


def target_step(tm: TargetMotionSpec, centre: np.ndarray, amount: float = 1.0) -> np.ndarray:
    """(4, 4) rigid motion of the landmarks over ``amount`` moves (look-then-move) or seconds
    (continuous timing): rotation about ``centre``, then shift."""
    rot = motion(np.zeros(3), amount * np.asarray(tm.angular_velocity, float))
    return transform(np.eye(3), centre + amount * np.asarray(tm.velocity, float)) @ rot \
        @ transform(np.eye(3), -centre)


def run_spec(spec: Spec, render: bool = False, on_move: Callable[[Move], None] | None = None,
             start: Start = AS_SPEC) -> RunResult:
    """Run a spec to the end (no log) from ``start`` (:class:`Start`); ``on_move`` sees every
    record."""
    run = Run(spec, render=render, start=start)
    for move in run.moves():
        if on_move is not None:
            on_move(move)
    assert run.result is not None
    return run.result
