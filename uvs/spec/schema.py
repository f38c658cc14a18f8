"""YAML experiment specs: validated, frozen, with errors that name the file and key path.

:func:`load_spec` returns a :class:`Spec` (the text read and parsed by :mod:`uvs.spec.file`); its
``landmarks()``, ``intrinsics()``, ``start_pose()``, ``target_pose()`` and ``servo_config()``
build the plain objects the simulator and controller use.

Every number is finite and inside a documented range (``uvs schema`` gives them as JSON Schema
``minimum`` / ``maximum``, ``uvs schema --ranges`` as a table): large enough for any experiment
a simulated camera can serve, small enough that no value can exhaust memory or time.
"""

from __future__ import annotations

import difflib
import functools
import types
import typing
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, Field, ValidationError, field_validator, model_validator

from uvs.errors import SpecError
from uvs.geometry import euler_to_matrix, look_at, transform
from uvs.layout import PERSPECTIVE_GAIN, FeatureLayout
from uvs.servo.config import (
    NoiseSettings,
    ServoConfig,
    StepSettings,
    StopSettings,
    TimingSettings,
    ViewSettings,
)
from uvs.spec.file import load_yaml, read_text
from uvs.spec.robot import RobotSpec
from uvs.spec.types import Angle, Length, Rot3, Strict, Vec3
from uvs.vision.moments import affine_from_moments, polygon_moments
from uvs.world.camera import Intrinsics, in_front
from uvs.world.landmarks import Landmark, preset_vertices

Coefficient = Annotated[float, Field(ge=-10, le=10)]
M = typing.TypeVar("M", bound=BaseModel)


class CameraSpec(Strict):
    resolution: tuple[Annotated[int, Field(ge=16, le=4096)],
                      Annotated[int, Field(ge=16, le=4096)]] = (640, 480)
    focal_length: Annotated[float, Field(gt=0, le=1e5)] = 800.0
    projection: Literal["perspective", "weak_perspective"] = "perspective"
    field_of_view: Literal["unbounded", "bounded"] = "unbounded"
    pixel_noise: Annotated[float, Field(ge=0, le=100)] = 0.0  # px, standard deviation
    blur: Annotated[float, Field(ge=0, le=20)] = 0.0  # px, Gaussian sigma
    grey_noise: Annotated[float, Field(ge=0, le=255)] = 0.0  # grey levels, standard deviation
    # contours with image noise: frames averaged to record the target view (the teach-in)
    target_frames: Annotated[int, Field(ge=1, le=10_000)] = 256
    distortion: tuple[Coefficient, Coefficient, Coefficient, Coefficient, Coefficient] = \
        (0.0, 0.0, 0.0, 0.0, 0.0)  # OpenCV k1, k2, p1, p2, k3 (the truth: never told the servo)
    pose: PoseSpec | None = None  # robot.camera: fixed: where the camera is in the world

    @model_validator(mode="after")
    def _no_fold(self) -> CameraSpec:
        from uvs.world.camera import radial_fold

        w, h = self.resolution
        r_max = 0.5 * float(np.hypot(w, h)) / self.focal_length
        fold = radial_fold(self.distortion, r_max)
        if fold is not None:
            px = fold * self.focal_length
            raise ValueError(f"distortion: the radial factor folds over {px:.0f} px from the "
                             f"centre, inside the image's half diagonal "
                             f"({r_max * self.focal_length:.0f} px)")
        return self


class LandmarkSpec(Strict):
    vertices: Annotated[list[tuple[Length, Length]], Field(max_length=1000)] | None = None
    preset: Literal["l_shape", "pie270", "irregular"] | None = None
    size: Annotated[float, Field(gt=0, le=1e3)] = 2.0
    position: Vec3 = (0.0, 0.0, 0.0)
    rotation: Rot3 = (0.0, 0.0, 0.0)
    albedo: Annotated[float, Field(ge=0, le=1)] = 1.0  # with scene.light: its reflectance
    # world: placed in the world; end: carried by the arm's end link (position and rotation
    # in its frame), watched by a fixed camera
    frame: Literal["world", "end"] = "world"
    # an image (a path relative to the spec) filling the polygon: its box in the plane spans
    # the image (features: texture aligns on it)
    texture: Annotated[str, Field(min_length=1, max_length=1024, pattern=r"^[^\x00]*$")] | \
        None = None

    @model_validator(mode="after")
    def _one_shape(self) -> LandmarkSpec:
        if (self.vertices is None) == (self.preset is None):
            raise ValueError("give exactly one of vertices or preset")
        return self

    def plane(self) -> np.ndarray:
        """``plane2world``, or ``plane2end`` for a landmark on the end link."""
        return transform(euler_to_matrix(self.rotation), np.asarray(self.position, float))

    def polygon(self) -> np.ndarray:
        if self.preset is not None:
            return preset_vertices(self.preset, self.size)
        return np.asarray(self.vertices, float)

    @field_validator("vertices")
    @classmethod
    def _polygon(cls, v: list[tuple[float, float]] | None) -> list[tuple[float, float]] | None:
        if v is None:
            return v
        if len(v) < 3:
            raise ValueError(f"a landmark needs at least 3 vertices, got {len(v)}")
        pts = np.asarray(v, float)
        centred = pts - pts.mean(axis=0)
        sv = np.linalg.svd(centred, compute_uv=False)
        if sv[-1] <= 1e-9 * max(sv[0], 1e-12):
            raise ValueError("the vertices are collinear")
        return v


Joints = Annotated[list[Length], Field(min_length=1, max_length=16)]
Tool = tuple[Length, Length, Length, Angle, Angle]


class PoseSpec(Strict):
    """A camera pose (free flyer: position + rotation or look_at) or an arm configuration
    (joints: degrees, or length units for prismatic joints; for the Scorbot also a Cartesian
    tool pose x, y, z mm, pitch, roll deg)."""

    position: Vec3 | None = None
    rotation: Rot3 | None = None
    look_at: Vec3 | None = None
    up: Vec3 = (0.0, -1.0, 0.0)
    joints: Joints | None = None
    tool: Tool | None = None

    @model_validator(mode="after")
    def _one_orientation(self) -> PoseSpec:
        if self.joints is not None or self.tool is not None:
            if self.joints is not None and self.tool is not None:
                raise ValueError("give joints or tool, not both")
            if self.position is not None or self.rotation is not None \
                    or self.look_at is not None:
                raise ValueError("an arm pose is joints or tool alone (no position)")
            return self
        if self.position is None:
            raise ValueError("give position (with rotation or look_at), joints or tool")
        if (self.rotation is None) == (self.look_at is None):
            raise ValueError("give exactly one of rotation or look_at")
        if self.look_at is not None:
            look_at(self.position, self.look_at, self.up)  # raises ValueError with the reason
        return self

    def cam2world(self) -> np.ndarray:
        assert self.position is not None
        if self.look_at is not None:
            return look_at(self.position, self.look_at, self.up)
        assert self.rotation is not None
        return transform(euler_to_matrix(self.rotation), np.asarray(self.position, float))


CameraSpec.model_rebuild()


class PerturbationSpec(Strict):
    translation: Annotated[float, Field(gt=0, le=1e3)] = 0.1
    rotation: Annotated[float, Field(gt=0, le=90)] = 0.5


class StepLimitSpec(Strict):
    translation: Annotated[float, Field(gt=0, le=1e3)] = 1.0
    rotation: Annotated[float, Field(gt=0, le=180)] = 5.0
    adaptive: bool = False
    grow: Annotated[float, Field(gt=1, le=10)] = 1.5
    shrink: Annotated[float, Field(gt=0, lt=1)] = 0.5
    change_high: Annotated[float, Field(gt=0, le=10)] = 0.1
    change_low: Annotated[float, Field(gt=0, le=10)] = 0.02
    range: Annotated[float, Field(ge=1, le=1e6)] = 10.0

    @model_validator(mode="after")
    def _order(self) -> StepLimitSpec:
        if self.change_low >= self.change_high:
            raise ValueError("change_low must be below change_high")
        return self


class DivergenceSpec(Strict):
    cycles: Annotated[int, Field(gt=0, le=100_000)] = 30
    factor: Annotated[float, Field(gt=1, le=1e6)] = 20.0


class IbvsSpec(Strict):
    """CALIBRATED BASELINE (servo.method: ibvs): what it believes. null: the truth."""

    focal_length: Annotated[float, Field(gt=0, le=1e5)] | None = None  # px
    principal_point: tuple[Length, Length] | None = None  # px
    depth: bool | Literal["target"] | Annotated[float, Field(gt=0, le=1e4)] = True
    # true: every point's true depth; target: its depth in the target view; a number: all at it
    gain: Annotated[float, Field(gt=0, le=2)] = 0.08
    adaptive: bool = False  # ViSP's adaptive gain

    @field_validator("depth")
    @classmethod
    def _depth(cls, v: Any) -> Any:
        if v is False:
            raise ValueError("depth: true (the truth), target, or a number")
        return v


class VisibilitySpec(Strict):
    """Keep every landmark ``margin`` px inside the image (uvs.servo.visibility); enabled:
    null means on with a bounded field of view, off with an unbounded one."""

    margin: Annotated[float, Field(ge=0, le=1e4)] = 10.0  # px; below half the image (checked)
    enabled: bool | None = None



def _tuple(values: list[float] | None) -> tuple[float, ...] | None:
    return None if values is None else tuple(values)

class TimingSpec(Strict):
    """When the servo sees and moves. look_then_move (the paper's): a still image after each
    move. continuous: frames at ``rate`` Hz, each delivered ``latency`` frames after its
    exposure of ``exposure`` s (the image is taken at the exposure's middle), and a velocity
    command per frame, integrated under ``robot.dynamics``."""

    mode: Literal["look_then_move", "continuous"] = "look_then_move"
    rate: Annotated[float, Field(gt=0, le=10_000)] = 30.0  # frames a second
    latency: Annotated[int, Field(ge=0, le=1000)] = 0  # frames
    exposure: Annotated[float, Field(ge=0, le=10)] = 0.0  # seconds, at most a frame period

    @model_validator(mode="after")
    def _within_a_frame(self) -> TimingSpec:
        if self.exposure > 1.0 / self.rate:
            raise ValueError(f"exposure: {self.exposure:g} s is longer than a frame period "
                             f"(1 / rate = {1.0 / self.rate:.4g} s)")
        return self


class ServoSpec(Strict):
    method: Literal["calibration", "perturbation", "broyden", "ibvs"] = "calibration"
    perturbation: PerturbationSpec = PerturbationSpec()
    step_limit: StepLimitSpec = StepLimitSpec()
    tolerance: Annotated[float, Field(gt=0, le=1)] = 1e-3  # on |omega|, of order 1 at a start
    max_moves: Annotated[int, Field(gt=0, le=1_000_000)] = 1000
    initial_motion: Literal["optical_axis", "none"] = "optical_axis"
    fixation: bool = False
    fixation_mode: Literal["measured", "computed"] = "measured"
    fixation_tolerance: Annotated[float, Field(gt=0, le=1)] = 0.003
    lost_grace: Annotated[int, Field(ge=0, le=1000)] = 0
    # a redundant arm under joint control: keep joints away from their limits in the null
    # space of the estimated Jacobian (from the arm's joint readings and limits)
    joint_limits: Literal["avoid", "off"] = "avoid"
    # broyden: estimate the target's own motion term of omega beside the Jacobian (dynamic
    # Broyden, Piepmeier, McMurray & Lipkin 2004) and step ahead of it, or ignore it
    target_motion: Literal["estimate", "ignore"] = "ignore"
    timing: TimingSpec = TimingSpec()
    # continuous: predict the present omega from a late frame and the motion commanded since
    # (on | off, YAML's booleans)
    latency_compensation: bool = True
    visibility: VisibilitySpec = VisibilitySpec()
    # rows of omega noisier than the typical row weighted down to it in every step, norm and
    # update (noise), or as measured (none); auto: noise with projective appearance (whose
    # px, py carry a gain, uvs.vision.projective), none with affine
    weighting: Literal["auto", "noise", "none"] = "auto"
    # with measured noise, each step damped by the noise of the measurement it is computed
    # from, a mean of frames counting as one, with settling's averaging steps shrinking each
    # direction by its signal-to-noise ratio (measured), or by one frame's noise whatever was
    # averaged (frame, the paper's); auto, the default, is what measured best in each timing:
    # measured look-then-move (2 px success 58 -> 94% on fig3a, 26 -> 92% projective,
    # docs/reports/damping-fig3a.md), frame in continuous timing (1 px broyden 72% with it,
    # 62% with measured, on the same 50 starts and noise)
    damping: Literal["auto", "frame", "measured"] = "auto"
    noise_samples: Annotated[int, Field(ge=1, le=1000)] = 3
    # averaging moves at the noise floor; null (the default): 16 look-then-move, 8 in
    # continuous timing, what measured best in each (docs/noise.md)
    settle_moves: Annotated[int, Field(ge=0, le=100_000)] | None = None
    frames: Annotated[int, Field(ge=1, le=10_000)] = 64
    gain: Annotated[float, Field(gt=0, le=2)] | None = None
    excitation: Annotated[float, Field(ge=0, le=10)] = 0.3
    min_perturbation: Annotated[float, Field(ge=0, le=1)] = 0.0
    divergence: DivergenceSpec = DivergenceSpec()
    ibvs: IbvsSpec = IbvsSpec()

    @model_validator(mode="after")
    def _target_motion_is_broydens(self) -> ServoSpec:
        if self.target_motion == "estimate" and self.method != "broyden":
            raise ValueError(f"target_motion: estimate is broyden's (the dynamic Broyden "
                             f"update); method {self.method} cannot estimate the target's "
                             f"motion: use ignore")
        if self.timing.mode == "continuous" and self.method == "ibvs":
            raise ValueError("timing.mode: continuous runs the uncalibrated methods (broyden, "
                             "calibration, perturbation: velocity commands per frame); method "
                             "ibvs runs look_then_move only")
        return self


class BackgroundSpec(Strict):
    level: Annotated[float, Field(ge=0, le=255)] = 0.0  # mean grey of the background plane
    texture: Annotated[float, Field(ge=0, le=1)] = 0.0  # contrast of its texture
    scale: Annotated[float, Field(gt=0, le=200)] = 8.0  # texture feature size, px at the target
    image: Annotated[str, Field(min_length=1, max_length=1024)] | None = None  # a photograph
    # (any image file cv2 reads, in grey) as the texture instead of the procedural one


class LightSpec(Strict):
    direction: Vec3 = (0.0, 0.0, -1.0)  # world direction towards a distant light
    ambient: Annotated[float, Field(ge=0, le=1)] = 0.3

    @field_validator("direction")
    @classmethod
    def _nonzero(cls, v: Vec3) -> Vec3:
        if float(np.linalg.norm(v)) < 1e-9:
            raise ValueError("the light direction must not be zero")
        return v


class ExposureSpec(Strict):
    drift: Annotated[float, Field(ge=-0.9, le=2)] = 0.0  # gain change per 100 moves, fraction
    flicker: Annotated[float, Field(ge=0, le=0.5)] = 0.0  # std of a per-frame gain, fraction


class SceneSpec(Strict):
    """What a camera sees besides the landmarks (contour features; all seeded, all off by
    default): a textured background plane behind them, Lambertian light, distractor shapes
    that are not landmarks, and exposure changes over the run."""

    background: BackgroundSpec = BackgroundSpec()
    light: LightSpec | None = None
    distractors: Annotated[int, Field(ge=0, le=20)] = 0
    exposure: ExposureSpec = ExposureSpec()

    @property
    def active(self) -> bool:
        b, e = self.background, self.exposure
        return bool(b.level or b.texture or b.image or self.light is not None
                    or self.distractors or e.drift or e.flicker)


class LogSpec(Strict):
    dir: Annotated[str, Field(min_length=1, max_length=1024, pattern=r"^[^\x00]*$")] = "logs"
    # /camera/annotations: the measured and target features drawn over every camera image
    annotations: bool = True


Speed = Annotated[float, Field(ge=-10, le=10)]
Spin = Annotated[float, Field(ge=-30, le=30)]


class TargetMotionSpec(Strict):
    """The landmarks move at constant speed in the world, per move (the paper's extension)."""

    velocity: tuple[Speed, Speed, Speed] = (0.0, 0.0, 0.0)  # length units per move
    angular_velocity: tuple[Spin, Spin, Spin] = (0.0, 0.0, 0.0)  # degrees per move, rotation
    # vector about the
    # landmarks' centroid


Distance = Annotated[float, Field(gt=0, le=1e3)]


class StartRegionSpec(Strict):
    """Where ``uvs bench`` draws start positions around the target position."""

    # joints: an arm's configurations; approach: behind the target, as seen from the landmarks
    kind: Literal["box", "shell", "approach", "joints"] = "box"
    half_size: Annotated[float, Field(gt=0, le=1e3)] = 4.0  # box: +-half_size on each axis
    radius: tuple[Distance, Distance] = (2.0, 6.0)  # shell, approach: distance range from
    # the target, smaller first
    # approach: within this angle (deg) of the line from the landmarks' centroid through the
    # target, on the target's side
    cone: Annotated[float, Field(ge=0, le=90)] = 15.0
    aim: Annotated[float, Field(ge=0, le=1e3)] = 0.5  # the camera looks at the landmarks +-
    roll: Annotated[float, Field(ge=0, le=180)] = 10.0  # and is rolled by up to +- this (deg)
    # joints: each joint within +- this of the target's (degrees; one value, or one a joint)
    joint_half_width: Annotated[float, Field(gt=0, le=360)] | \
        Annotated[list[Annotated[float, Field(ge=0, le=360)]],
                  Field(min_length=1, max_length=16)] = 10.0

    @model_validator(mode="after")
    def _ordered(self) -> StartRegionSpec:
        if self.radius[0] > self.radius[1]:
            raise ValueError(f"radius: give the smaller distance first (got "
                             f"[{self.radius[0]:g}, {self.radius[1]:g}])")
        return self


class BenchSpec(Strict):
    start_region: StartRegionSpec = StartRegionSpec()
    moving_moves: Annotated[int, Field(gt=0, le=100_000)] = 150  # moves per moving-target run
    steady_moves: Annotated[int, Field(gt=0, le=100_000)] = 50  # the last moves: steady state

    @model_validator(mode="after")
    def _steady_within(self) -> BenchSpec:
        if self.steady_moves > self.moving_moves:
            raise ValueError(f"steady_moves ({self.steady_moves}) must not exceed moving_moves "
                             f"({self.moving_moves})")
        return self


class Spec(Strict):
    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]+$", max_length=100)]
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 0
    camera: CameraSpec = CameraSpec()
    landmarks: Annotated[list[LandmarkSpec], Field(min_length=1, max_length=64)]
    robot: RobotSpec = RobotSpec()
    target: PoseSpec
    start: PoseSpec
    features: Literal["points", "contours", "texture"] = "points"
    appearance: Literal["affine", "projective"] = "affine"  # 6 or 8 parameters per landmark
    # projective: px, py = gain x spread x the homography's perspective row (uvs.vision.projective)
    perspective_gain: Annotated[float, Field(gt=0, le=100)] = PERSPECTIVE_GAIN
    servo: ServoSpec = ServoSpec()
    log: LogSpec = LogSpec()
    target_motion: TargetMotionSpec | None = None
    bench: BenchSpec = BenchSpec()
    scene: SceneSpec = SceneSpec()

    # -- builders --------------------------------------------------------------------------
    def joints(self, which: str) -> np.ndarray | None:
        """Joint values of the arm's start or target; None for the free flyer."""
        pose: PoseSpec = getattr(self, which)
        if pose.joints is not None:
            return np.asarray(pose.joints, float)
        if pose.tool is not None:
            from uvs.robots.scorbot import inverse

            return inverse(np.asarray(pose.tool, float))
        return None

    def end2world(self, which: str) -> np.ndarray | None:
        """The arm's end link at the start or target (None for the free flyer)."""
        chain = self.robot.chain()
        joints = self.joints(which)
        if chain is None or joints is None:
            return None
        return chain.forward(joints)

    def fixed_camera(self) -> np.ndarray | None:
        """``cam2world`` of a camera fixed in the world (``robot.camera: fixed``)."""
        if self.robot.camera != "fixed":
            return None
        assert self.camera.pose is not None
        return self.camera.pose.cam2world()

    def cam2world(self, which: str) -> np.ndarray:
        """Camera pose of the start or target (an arm's through its kinematics)."""
        if self.robot.camera == "fixed":
            fixed = self.fixed_camera()
            assert fixed is not None
            return fixed
        end = self.end2world(which)
        if end is not None:
            return end @ self.robot.flange2camera()
        return getattr(self, which).cam2world()

    def landmark_objects(self, which: str = "target") -> list[Landmark]:
        """The landmarks in the world; those on the end link where it is at ``which``."""
        end = self.end2world(which) if any(lm.frame == "end" for lm in self.landmarks) \
            else None
        out = []
        for lm in self.landmarks:
            plane = lm.plane()
            if lm.frame == "end":
                assert end is not None
                plane = end @ plane
            out.append(Landmark(lm.polygon(), plane,
                                None if lm.texture is None else read_texture(lm.texture)))
        return out

    def carried_planes(self) -> list[tuple[int, np.ndarray]]:
        """(index, ``plane2end``) of each landmark on the end link (eye-to-hand)."""
        return [(i, lm.plane()) for i, lm in enumerate(self.landmarks) if lm.frame == "end"]

    def layout(self) -> FeatureLayout:
        """Where each landmark's appearance parameters sit in omega."""
        return FeatureLayout.of(self.appearance, len(self.landmarks), self.perspective_gain)

    def intrinsics(self) -> Intrinsics:
        w, h = self.camera.resolution
        return Intrinsics(w, h, self.camera.focal_length, self.camera.projection,
                          tuple(self.camera.distortion))

    def servo_config(self) -> ServoConfig:
        return servo_config_of(self.servo, self.weighting, self.keeps_in_view,
                               self.robot.dynamics.max_velocity,
                               self.robot.dynamics.max_acceleration)

    @property
    def weighting(self) -> str:
        """servo.weighting with auto resolved (:func:`resolved_weighting`)."""
        return resolved_weighting(self.servo, self.appearance)

    @property
    def keeps_in_view(self) -> bool:
        """The view-keeping step: as the spec says, else on where a landmark can only be
        measured inside the image (a bounded field of view, contours, texture), and off in
        continuous timing (which has none, :mod:`uvs.spec.settings`)."""
        enabled = self.servo.visibility.enabled
        if enabled is not None:
            return enabled
        return self.servo.timing.mode == "look_then_move" and (
            self.camera.field_of_view == "bounded" or self.features != "points")

    def warnings(self) -> list[str]:
        """Problems that do not stop a run: affinely symmetric landmarks for contours."""
        out = []
        if self.features == "contours":
            for i, lm in enumerate(self.landmarks):
                m = polygon_moments(lm.polygon())
                fit = affine_from_moments(m, m)
                if not fit:
                    out.append(f"landmarks[{i}]: affinely symmetric shape: its contour moments "
                               f"cannot fix the rotation ({fit.reason.split(': ')[0]}); use an "
                               f"asymmetric polygon or a preset (l_shape, pie270, irregular)")
        return out


def resolved_weighting(servo: ServoSpec, appearance: str) -> str:
    """``servo.weighting`` with auto resolved: noise with projective appearance (whose px, py
    carry a gain), else none."""
    if servo.weighting == "auto":
        return "noise" if appearance == "projective" else "none"
    return servo.weighting


def damping_of(s: ServoSpec) -> str:
    """``servo.damping`` resolved: ``auto`` is ``measured`` look-then-move and ``frame`` in
    continuous timing (what measured best in each, docs/noise.md)."""
    if s.damping != "auto":
        return s.damping
    return "frame" if s.timing.mode == "continuous" else "measured"


def servo_config_of(s: ServoSpec, weighting: str, visibility: bool,
                max_velocity: list[float] | None = None,
                max_acceleration: list[float] | None = None) -> ServoConfig:
    """The controller's settings from a spec's ``servo`` section (``weighting`` resolved, the
    view-keeping step on or off, the robot's velocity and acceleration limits)."""
    return ServoConfig(
        method=s.method, initial_motion=s.initial_motion, fixation=s.fixation,
        fixation_mode=s.fixation_mode, fixation_tolerance=s.fixation_tolerance, gain=s.gain,
        excitation=s.excitation, joint_limits=s.joint_limits, target_motion=s.target_motion,
        steps=StepSettings(
            perturbation_translation=s.perturbation.translation,
            perturbation_rotation=s.perturbation.rotation,
            limit_translation=s.step_limit.translation, limit_rotation=s.step_limit.rotation,
            adaptive=s.step_limit.adaptive, grow=s.step_limit.grow, shrink=s.step_limit.shrink,
            change_high=s.step_limit.change_high, change_low=s.step_limit.change_low,
            limit_range=s.step_limit.range, min_perturbation=s.min_perturbation),
        noise=NoiseSettings(weighting=weighting, damping=damping_of(s), samples=s.noise_samples,
                            settle_moves=s.settle_moves, frames=s.frames),
        stopping=StopSettings(tolerance=s.tolerance, max_moves=s.max_moves,
                              divergence_cycles=s.divergence.cycles,
                              divergence_factor=s.divergence.factor, lost_grace=s.lost_grace),
        view=ViewSettings(enabled=visibility, margin=s.visibility.margin),
        timing=TimingSettings(mode=s.timing.mode, rate=s.timing.rate, latency=s.timing.latency,
                              exposure=s.timing.exposure,
                              latency_compensation=s.latency_compensation,
                              max_velocity=_tuple(max_velocity),
                              max_acceleration=_tuple(max_acceleration)))


def _key_path(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _model_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The spec model class found by walking a key path (for 'did you mean')."""
    model: Any = Spec
    for part in loc:
        if isinstance(part, int):
            continue
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            return None
        field = model.model_fields.get(part)
        if field is None:
            return None
        model = _unwrap(field.annotation)
    return model if isinstance(model, type) and issubclass(model, BaseModel) else None


def _unwrap(tp: Any) -> Any:
    while True:
        origin = typing.get_origin(tp)
        if origin is Annotated:
            tp = typing.get_args(tp)[0]
        elif origin in (list, typing.Union, types.UnionType):
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            tp = args[0]
        else:
            return tp


def _describe(err: dict[str, Any]) -> tuple[str, str]:
    loc = tuple(err["loc"])
    if err["type"] == "extra_forbidden":
        key = str(loc[-1])
        parent = _model_at(loc[:-1])
        msg = f"unknown key '{key}'"
        if parent is not None:
            close = difflib.get_close_matches(key, list(parent.model_fields), n=1, cutoff=0.6)
            if close:
                msg += f" (did you mean '{close[0]}'?)"
            msg += "; allowed: " + ", ".join(parent.model_fields)
        return _key_path(loc), msg
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if err["type"] not in ("missing", "value_error") and "input" in err:
        got = repr(err["input"])
        msg += f" (got {got if len(got) <= 60 else got[:57] + '...'})"
    return _key_path(loc), msg


def parse_spec(text: str, path: str = "<spec>") -> Spec:
    """Validate YAML text; raises :class:`SpecError` naming ``path``, the key and the problem."""
    return spec_from_mapping(load_yaml(text, path), path)


def validated(model: type[M], raw: Any, path: str, prefix: str = "") -> M:
    """``raw`` validated as ``model``; :class:`SpecError` naming ``path``, the first problem's
    key path (after ``prefix``) and how many more there are."""
    try:
        return model.model_validate(raw)
    except ValidationError as exc:
        errors = exc.errors()
        key, problem = _describe(dict(errors[0]))
        if len(errors) > 1:
            problem += f" (and {len(errors) - 1} more problem{'s' * (len(errors) > 2)})"
        key = f"{prefix}.{key}" if prefix and key else (prefix or key)
        raise SpecError(path, key, problem) from None


def spec_from_mapping(raw: Any, path: str = "<spec>") -> Spec:
    """Validate a spec given as parsed YAML (a mapping); :class:`SpecError` as parse_spec."""
    if not isinstance(raw, dict):
        raise SpecError(path, "", "the spec must be a mapping of keys (name, landmarks, ...)")
    spec = validated(Spec, raw, path)
    spec = _with_urdf(spec, path)
    spec = _with_textures(spec, path)
    _check_margin(spec, path)
    _check_visibility(spec, path)
    check_timing(spec, path)
    check_appearance(spec, path)
    if spec.scene.background.image is not None:
        import cv2

        name = spec.scene.background.image
        target = Path(name) if Path(name).is_absolute() else Path(path).parent / name
        if cv2.imread(str(target), cv2.IMREAD_GRAYSCALE) is None:
            raise SpecError(path, "scene.background.image", f"cannot read {target} as an image")
        scene = spec.scene
        spec = spec.model_copy(update={"scene": scene.model_copy(update={
            "background": scene.background.model_copy(update={
                "image": str(target.resolve())})})})
    return spec


def check_timing(spec: Any, path: str) -> None:
    """A setting the spec's timing does not honour is refused (:mod:`uvs.spec.settings`)."""
    from types import SimpleNamespace

    from uvs.spec.settings import refusal

    defaults = SimpleNamespace(servo=ServoSpec(), robot=RobotSpec(), features="points")
    wrong = refusal(spec, defaults)
    if wrong is not None:
        raise SpecError(path, *wrong)


def with_appearance(spec: Spec, appearance: str | None, path: str = "<spec>") -> Spec:
    """``spec`` with another appearance (None: unchanged), checked like a spec's own."""
    if appearance is None or appearance == spec.appearance:
        return spec
    out = spec.model_copy(update={"appearance": appearance})
    check_appearance(out, path)
    return out


def check_appearance(spec: Spec, path: str) -> None:
    """Projective appearance needs four vertices a landmark, and no scene with contours; a
    perspective gain is projective appearance's."""
    if spec.appearance != "projective" and spec.perspective_gain != PERSPECTIVE_GAIN:
        raise SpecError(path, "perspective_gain", "scales projective appearance's px, py: "
                        "affine appearance has none (remove it, or appearance: projective)")
    if spec.appearance != "projective" or spec.features == "texture":
        return
    if spec.scene.active and spec.features == "contours":
        raise SpecError(path, "scene", "the projective alignment compares grey levels, which "
                        "light and exposure change: use appearance: affine with a scene")
    for i, lm in enumerate(spec.landmarks):
        if len(lm.polygon()) < 4:
            raise SpecError(path, f"landmarks[{i}].vertices", "appearance: projective fits a "
                            f"homography, which needs at least 4 vertices (got "
                            f"{len(lm.polygon())})")


def read_texture(path: str) -> np.ndarray:
    """A texture file as grey uint8 (read once per path and process)."""
    return _read_texture(str(path)).copy()


@functools.lru_cache(maxsize=64)
def _read_texture(path: str) -> np.ndarray:
    import cv2

    image = cv2.imread(path, cv2.IMREAD_GRAYSCALE) if Path(path).is_file() else None
    if image is None:
        raise ValueError(f"cannot read {path} as an image")
    return image


def _with_textures(spec: Spec, path: str) -> Spec:
    """Each ``landmarks[i].texture`` resolved against the spec's folder and checked (it loads,
    at least 8 x 8 pixels); ``features: texture`` needs plain scenes without distortion."""
    from uvs.world.texture import MIN_SIZE

    landmarks = list(spec.landmarks)
    for i, lm in enumerate(landmarks):
        if lm.texture is None:
            continue
        target = Path(lm.texture) if Path(lm.texture).is_absolute() \
            else Path(path).parent / lm.texture
        key = f"landmarks[{i}].texture"
        try:
            image = _read_texture(str(target.resolve()))
        except ValueError:
            raise SpecError(path, key, f"cannot read {target} as an image") from None
        if min(image.shape) < MIN_SIZE:
            raise SpecError(path, key, f"{target} is {image.shape[1]} x {image.shape[0]} px: "
                            f"a texture needs at least {MIN_SIZE} x {MIN_SIZE}")
        if any(spec.camera.distortion):
            raise SpecError(path, key, "a texture is mapped by the plane's homography, which "
                            "lens distortion bends: camera.distortion must be zero")
        landmarks[i] = lm.model_copy(update={"texture": str(target.resolve())})
    if spec.features == "texture":
        if not any(lm.texture for lm in landmarks):
            raise SpecError(path, "features", "texture aligns on the landmarks' textures, and "
                            "no landmark has one (landmarks[i].texture)")
    return spec.model_copy(update={"landmarks": landmarks})


def _with_urdf(spec: Spec, path: str) -> Spec:
    """``robot.urdf`` resolved against the spec's folder and read into its chain (a URDF that
    cannot give the chain is refused naming the key)."""
    robot = spec.robot
    if robot.model != "urdf":
        return spec
    from uvs.robots.urdf import UrdfError

    assert robot.urdf is not None
    target = Path(robot.urdf) if Path(robot.urdf).is_absolute() \
        else Path(path).parent / robot.urdf
    if not target.is_file():
        raise SpecError(path, "robot.urdf", f"no such file: {target}")
    robot = robot.model_copy(update={"urdf": str(target.resolve())})
    try:
        chain = robot.chain()
    except UrdfError as exc:
        msg = str(exc)
        key = next((f"robot.{k}" for k in ("base_link", "end_link") if msg.startswith(k + ":")),
                   "robot.urdf")
        raise SpecError(path, key, msg.removeprefix(key.removeprefix("robot.") + ": ")) from None
    assert chain is not None
    wrong = robot.actuation_mismatch(robot.actuator_count() or chain.count)
    if wrong:
        raise SpecError(path, f"robot.{wrong[0]}", wrong[1])
    return spec.model_copy(update={"robot": robot})


def _check_robot_poses(spec: Spec, path: str) -> None:
    from uvs.robots.scorbot import inverse

    robot = spec.robot
    for i, lm in enumerate(spec.landmarks):
        if lm.frame == "end" and robot.camera != "fixed":
            raise SpecError(path, f"landmarks[{i}].frame", "end: a landmark on the end link is "
                            "watched by a fixed camera (robot.camera: fixed); a camera in the "
                            "hand moves with it and sees no change")
    if robot.camera == "fixed":
        if spec.camera.pose is None or spec.camera.pose.position is None:
            raise SpecError(path, "camera.pose", "robot.camera: fixed needs the camera's pose "
                            "in the world: position with rotation or look_at")
        if not any(lm.frame == "end" for lm in spec.landmarks):
            raise SpecError(path, "landmarks", "robot.camera: fixed watches the arm: put a "
                            "landmark on the end link (frame: end)")
    elif spec.camera.pose is not None:
        raise SpecError(path, "camera.pose", "for robot.camera: fixed (a moving camera's pose "
                        "is start and target)")
    chain = robot.chain()
    region = spec.bench.start_region
    if chain is None and region.kind == "joints":
        raise SpecError(path, "bench.start_region.kind", "joints: for arms (the free flyer's "
                        "starts are a box, a shell or an approach)")
    if chain is not None and "kind" in region.model_fields_set and region.kind != "joints":
        raise SpecError(path, "bench.start_region.kind", f"{region.kind}: an arm's starts are "
                        "drawn in joint space (kind: joints, joint_half_width)")
    half = region.joint_half_width
    if chain is not None and isinstance(half, list) and len(half) != chain.count:
        raise SpecError(path, "bench.start_region.joint_half_width", f"one value, or one per "
                        f"joint ({chain.count}), got {len(half)}")
    for which in ("start", "target"):
        pose: PoseSpec = getattr(spec, which)
        if chain is None and pose.position is None:
            raise SpecError(path, which, "the free flyer's pose is a position with rotation or "
                            "look_at (joints and tool are for arms)")
        if chain is None:
            continue
        if pose.joints is None and pose.tool is None:
            raise SpecError(path, which, f"an arm's pose is joints: [{chain.count} values] "
                            + ("or tool: [x, y, z mm, pitch, roll deg]"
                               if robot.model == "scorbot_er7" else ""))
        if pose.tool is not None:
            if robot.model != "scorbot_er7":
                raise SpecError(path, f"{which}.tool", "a tool pose is the Scorbot's; give "
                                "joints")
            if robot.control != "cartesian":
                raise SpecError(path, f"{which}.tool", "a tool pose needs robot.control: "
                                "cartesian (give joints for joint control)")
            if inverse(np.asarray(pose.tool, float)) is None:
                raise SpecError(path, f"{which}.tool", "out of the arm's reach")
        key = f"{which}.{'joints' if pose.joints is not None else 'tool'}"
        joints = spec.joints(which)
        assert joints is not None
        if joints.size != chain.count:
            raise SpecError(path, key, f"{chain.count} joint values for {robot.model}, got "
                            f"{joints.size}")
        lo, hi = chain.limits[:, 0], chain.limits[:, 1]
        bad = np.flatnonzero((joints < lo - 1e-9) | (joints > hi + 1e-9))
        if bad.size:
            i = int(bad[0])
            raise SpecError(path, key, f"joint {i} ({chain.names[i]}) at {joints[i]:g} is "
                            f"outside its limits [{lo[i]:g}, {hi[i]:g}]")


def _check_margin(spec: Spec, path: str) -> None:
    margin = spec.servo.visibility.margin
    half = min(spec.camera.resolution) / 2
    if margin >= half:
        raise SpecError(path, "servo.visibility.margin", f"{margin:g} px leaves no image: it "
                        f"must be below half the image's smaller side ({half:g} px)")


def _check_visibility(spec: Spec, path: str) -> None:
    _check_robot_poses(spec, path)
    sides: dict[str, np.ndarray] = {}
    for which in ("start", "target"):
        pose = spec.cam2world(which)
        side = []
        for i, lm in enumerate(spec.landmark_objects(which)):
            if not in_front(lm.world_vertices(), pose):
                raise SpecError(path, which, f"landmark {i} is (partly) behind the camera")
            side.append(lm.side(pose))  # landmarks are two-sided planes
            if side[-1] == 0:
                raise SpecError(path, which, f"landmark {i} is seen edge-on (the camera is in "
                                "its plane)")
        sides[which] = np.array(side)
    flipped = np.flatnonzero(sides["start"] != sides["target"])
    if flipped.size:
        raise SpecError(path, "target", f"landmark {int(flipped[0])} is seen from its other "
                        "side than at the start: its image is mirrored, and no motion that "
                        "keeps it in view joins the two")


def load_spec(path: str | Path) -> tuple[Spec, str]:
    """Read and validate a spec file; returns the spec and its verbatim text."""
    text = read_text(path)
    return parse_spec(text, str(path)), text
