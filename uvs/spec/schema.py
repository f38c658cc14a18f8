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
import types
import typing
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from uvs.errors import SpecError
from uvs.geometry import euler_to_matrix, look_at, transform
from uvs.layout import FeatureLayout
from uvs.servo.config import ServoConfig
from uvs.spec.file import load_yaml, read_text
from uvs.vision.moments import affine_from_moments, polygon_moments
from uvs.world.camera import Intrinsics, in_front
from uvs.world.landmarks import Landmark, preset_vertices

# World lengths (positions, vertices, directions) and angles: bounded so that no product of
# them overflows; a scene a thousand times larger than the paper's fits easily.
Length = Annotated[float, Field(ge=-1e4, le=1e4)]
Angle = Annotated[float, Field(ge=-360, le=360)]
Vec3 = tuple[Length, Length, Length]
Rot3 = tuple[Angle, Angle, Angle]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


Coefficient = Annotated[float, Field(ge=-10, le=10)]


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

    @model_validator(mode="after")
    def _one_shape(self) -> LandmarkSpec:
        if (self.vertices is None) == (self.preset is None):
            raise ValueError("give exactly one of vertices or preset")
        return self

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


class MountSpec(Strict):
    position: Vec3 = (0.0, 0.0, 60.0)  # mm, in the tool flange frame
    rotation: Rot3 = (0.0, 0.0, 90.0)  # extrinsic XYZ degrees: image y points down at zero


Fraction = Annotated[float, Field(ge=-0.9, le=10)]
DeadBand = Annotated[float, Field(ge=0, le=1e3)]


class ActuationSpec(Strict):
    """How the robot executes a command (the truth, never told the servo): per actuator a
    scale error, Gaussian noise proportional to the command, backlash on direction changes."""

    scale_error: list[Fraction] | None = None  # one fraction per actuator: executed (1 + e) x
    noise: Annotated[float, Field(ge=0, le=1)] = 0.0  # std, fraction of each command's size
    backlash: list[DeadBand] | None = None  # one dead band per actuator, in its units


class RobotSpec(Strict):
    model: Literal["free_flyer", "scorbot_er7"] = "free_flyer"
    control: Literal["joint", "cartesian"] = "joint"
    camera_mount: MountSpec = MountSpec()
    mount_rotation: Rot3 = (0.0, 0.0, 0.0)  # free flyer: actuator frame -> camera frame (deg)
    actuation: ActuationSpec = ActuationSpec()

    @model_validator(mode="after")
    def _per_actuator(self) -> RobotSpec:
        count = 6 if self.model == "free_flyer" else 5
        for key in ("scale_error", "backlash"):
            values = getattr(self.actuation, key)
            if values is not None and len(values) != count:
                raise ValueError(f"actuation.{key}: one value per actuator ({count} for "
                                 f"{self.model}), got {len(values)}")
        if self.model != "free_flyer" and any(self.mount_rotation):
            raise ValueError("mount_rotation: for the free flyer (the arm's camera is placed "
                             "by camera_mount)")
        return self

    def flange2camera(self) -> np.ndarray:
        m = self.camera_mount
        return transform(euler_to_matrix(m.rotation), np.asarray(m.position, float))


Vec5 = tuple[Angle, Angle, Angle, Angle, Angle]
Tool = tuple[Length, Length, Length, Angle, Angle]


class PoseSpec(Strict):
    """A camera pose (free flyer: position + rotation or look_at) or an arm configuration
    (scorbot_er7: joints in degrees, or a Cartesian tool pose x, y, z mm, pitch, roll deg)."""

    position: Vec3 | None = None
    rotation: Rot3 | None = None
    look_at: Vec3 | None = None
    up: Vec3 = (0.0, -1.0, 0.0)
    joints: Vec5 | None = None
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
    noise_samples: Annotated[int, Field(ge=1, le=1000)] = 3
    settle_moves: Annotated[int, Field(ge=0, le=100_000)] = 8
    frames: Annotated[int, Field(ge=1, le=10_000)] = 64
    gain: Annotated[float, Field(gt=0, le=2)] | None = None
    excitation: Annotated[float, Field(ge=0, le=10)] = 0.3
    min_perturbation: Annotated[float, Field(ge=0, le=1)] = 0.0
    divergence: DivergenceSpec = DivergenceSpec()
    ibvs: IbvsSpec = IbvsSpec()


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

    kind: Literal["box", "shell"] = "box"
    half_size: Annotated[float, Field(gt=0, le=1e3)] = 4.0  # box: +-half_size on each axis
    radius: tuple[Distance, Distance] = (2.0, 6.0)  # shell: distance range from
    # the target, smaller first
    aim: Annotated[float, Field(ge=0, le=1e3)] = 0.5  # the camera looks at the landmarks +-
    roll: Annotated[float, Field(ge=0, le=180)] = 10.0  # and is rolled by up to +- this (deg)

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
    features: Literal["points", "contours"] = "points"
    appearance: Literal["affine", "projective"] = "affine"  # 6 or 8 parameters per landmark
    servo: ServoSpec = ServoSpec()
    log: LogSpec = LogSpec()
    target_motion: TargetMotionSpec | None = None
    bench: BenchSpec = BenchSpec()
    scene: SceneSpec = SceneSpec()

    # -- builders --------------------------------------------------------------------------
    def joints(self, which: str) -> np.ndarray | None:
        """Joint angles (deg) of the arm's start or target; None for the free flyer."""
        from uvs.robots.scorbot import inverse

        pose: PoseSpec = getattr(self, which)
        if pose.joints is not None:
            return np.asarray(pose.joints, float)
        if pose.tool is not None:
            return inverse(np.asarray(pose.tool, float))
        return None

    def cam2world(self, which: str) -> np.ndarray:
        """Camera pose of the start or target (the arm's through its kinematics)."""
        if self.robot.model == "scorbot_er7":
            from uvs.robots.scorbot import forward

            joints = self.joints(which)
            assert joints is not None
            return forward(joints) @ self.robot.flange2camera()
        return getattr(self, which).cam2world()

    def landmark_objects(self) -> list[Landmark]:
        return [Landmark(lm.polygon(),
                         transform(euler_to_matrix(lm.rotation), np.asarray(lm.position, float)))
                for lm in self.landmarks]

    def layout(self) -> FeatureLayout:
        """Where each landmark's appearance parameters sit in omega."""
        return FeatureLayout.of(self.appearance, len(self.landmarks))

    def intrinsics(self) -> Intrinsics:
        w, h = self.camera.resolution
        return Intrinsics(w, h, self.camera.focal_length, self.camera.projection,
                          tuple(self.camera.distortion))

    def servo_config(self) -> ServoConfig:
        s = self.servo
        return ServoConfig(
            method=s.method,
            perturbation_translation=s.perturbation.translation,
            perturbation_rotation=s.perturbation.rotation,
            step_translation=s.step_limit.translation, step_rotation=s.step_limit.rotation,
            adaptive=s.step_limit.adaptive, grow=s.step_limit.grow, shrink=s.step_limit.shrink,
            change_high=s.step_limit.change_high, change_low=s.step_limit.change_low,
            limit_range=s.step_limit.range, tolerance=s.tolerance, max_moves=s.max_moves,
            initial_motion=s.initial_motion, fixation=s.fixation, fixation_mode=s.fixation_mode,
            fixation_tolerance=s.fixation_tolerance, gain=s.gain, excitation=s.excitation,
            min_perturbation=s.min_perturbation, divergence_cycles=s.divergence.cycles,
            divergence_factor=s.divergence.factor, lost_grace=s.lost_grace,
            noise_samples=s.noise_samples, settle_moves=s.settle_moves, frames=s.frames)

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


def spec_from_mapping(raw: Any, path: str = "<spec>") -> Spec:
    """Validate a spec given as parsed YAML (a mapping); :class:`SpecError` as parse_spec."""
    if not isinstance(raw, dict):
        raise SpecError(path, "", "the spec must be a mapping of keys (name, landmarks, ...)")
    try:
        spec = Spec.model_validate(raw)
    except ValidationError as exc:
        errors = exc.errors()
        key, problem = _describe(dict(errors[0]))
        if len(errors) > 1:
            problem += f" (and {len(errors) - 1} more problem{'s' * (len(errors) > 2)})"
        raise SpecError(path, key, problem) from None
    _check_visibility(spec, path)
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
    if spec.servo.method == "ibvs" and spec.robot.model != "free_flyer":
        raise SpecError(path, "servo.method", "ibvs, the calibrated baseline, drives the free "
                        "flyer only (it would need the arm's kinematic Jacobian)")
    return spec


def with_appearance(spec: Spec, appearance: str | None, path: str = "<spec>") -> Spec:
    """``spec`` with another appearance (None: unchanged), checked like a spec's own."""
    if appearance is None or appearance == spec.appearance:
        return spec
    out = spec.model_copy(update={"appearance": appearance})
    check_appearance(out, path)
    return out


def check_appearance(spec: Spec, path: str) -> None:
    """Projective appearance needs four vertices a landmark, and no scene with contours."""
    if spec.appearance != "projective":
        return
    if spec.scene.active and spec.features == "contours":
        raise SpecError(path, "scene", "the projective alignment compares grey levels, which "
                        "light and exposure change: use appearance: affine with a scene")
    for i, lm in enumerate(spec.landmarks):
        if len(lm.polygon()) < 4:
            raise SpecError(path, f"landmarks[{i}].vertices", "appearance: projective fits a "
                            f"homography, which needs at least 4 vertices (got "
                            f"{len(lm.polygon())})")


def _check_robot_poses(spec: Spec, path: str) -> None:
    from uvs.robots.scorbot import JOINT_LIMITS, inverse

    arm = spec.robot.model == "scorbot_er7"
    for which in ("start", "target"):
        pose: PoseSpec = getattr(spec, which)
        if not arm and pose.position is None:
            raise SpecError(path, which, "the free flyer's pose is a position with rotation or "
                            "look_at (joints and tool are for scorbot_er7)")
        if arm and pose.joints is None and pose.tool is None:
            raise SpecError(path, which, "scorbot_er7 poses are joints: [5 angles, deg] or "
                            "tool: [x, y, z mm, pitch, roll deg]")
        if arm and pose.tool is not None:
            if spec.robot.control != "cartesian":
                raise SpecError(path, f"{which}.tool", "a tool pose needs robot.control: "
                                "cartesian (give joints for joint control)")
            if inverse(np.asarray(pose.tool, float)) is None:
                raise SpecError(path, f"{which}.tool", "out of the arm's reach")
        joints = spec.joints(which) if arm else None
        if joints is not None:
            lo, hi = JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1]
            bad = np.flatnonzero((joints < lo - 1e-9) | (joints > hi + 1e-9))
            if bad.size:
                i = int(bad[0])
                raise SpecError(path, f"{which}.{'joints' if pose.joints else 'tool'}",
                                f"joint {i} at {joints[i]:.1f} deg is outside its limits "
                                f"[{lo[i]:g}, {hi[i]:g}]")


def _check_visibility(spec: Spec, path: str) -> None:
    _check_robot_poses(spec, path)
    sides: dict[str, np.ndarray] = {}
    for which in ("start", "target"):
        pose = spec.cam2world(which)
        side = []
        for i, lm in enumerate(spec.landmark_objects()):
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
