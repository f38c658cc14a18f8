"""YAML experiment specs: validated, frozen, with errors that name the file and key path.

This is the only module that imports yaml. :func:`load_spec` returns a :class:`Spec`; its
``landmarks()``, ``intrinsics()``, ``start_pose()``, ``target_pose()`` and ``servo_config()``
build the plain objects the simulator and controller use.
"""

from __future__ import annotations

import difflib
import types
import typing
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from uvs.camera import Intrinsics, depths
from uvs.errors import SpecError
from uvs.geometry import euler_to_matrix, look_at, transform
from uvs.landmarks import Landmark, preset_vertices
from uvs.layout import FeatureLayout
from uvs.moments import affine_from_moments, polygon_moments
from uvs.servo.config import ServoConfig

Vec3 = tuple[float, float, float]
Positive = Annotated[float, Field(gt=0)]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class CameraSpec(Strict):
    resolution: tuple[Annotated[int, Field(gt=0)], Annotated[int, Field(gt=0)]] = (640, 480)
    focal_length: Positive = 800.0
    projection: Literal["perspective", "weak_perspective"] = "perspective"
    field_of_view: Literal["unbounded", "bounded"] = "unbounded"
    pixel_noise: Annotated[float, Field(ge=0)] = 0.0
    blur: Annotated[float, Field(ge=0)] = 0.0
    grey_noise: Annotated[float, Field(ge=0)] = 0.0


class LandmarkSpec(Strict):
    vertices: list[tuple[float, float]] | None = None
    preset: Literal["l_shape", "pie270", "irregular"] | None = None
    size: Positive = 2.0
    position: Vec3 = (0.0, 0.0, 0.0)
    rotation: Vec3 = (0.0, 0.0, 0.0)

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
    rotation: Vec3 = (0.0, 0.0, 90.0)  # extrinsic XYZ degrees: image y points down at zero


class RobotSpec(Strict):
    model: Literal["free_flyer", "scorbot_er7"] = "free_flyer"
    control: Literal["joint", "cartesian"] = "joint"
    camera_mount: MountSpec = MountSpec()

    def flange2camera(self) -> np.ndarray:
        m = self.camera_mount
        return transform(euler_to_matrix(m.rotation), np.asarray(m.position, float))


Vec5 = tuple[float, float, float, float, float]


class PoseSpec(Strict):
    """A camera pose (free flyer: position + rotation or look_at) or an arm configuration
    (scorbot_er7: joints in degrees, or a Cartesian tool pose x, y, z mm, pitch, roll deg)."""

    position: Vec3 | None = None
    rotation: Vec3 | None = None
    look_at: Vec3 | None = None
    up: Vec3 = (0.0, -1.0, 0.0)
    joints: Vec5 | None = None
    tool: Vec5 | None = None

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
    translation: Positive = 0.1
    rotation: Positive = 0.5


class StepLimitSpec(Strict):
    translation: Positive = 1.0
    rotation: Positive = 5.0
    adaptive: bool = False
    grow: Annotated[float, Field(gt=1)] = 1.5
    shrink: Annotated[float, Field(gt=0, lt=1)] = 0.5
    change_high: Positive = 0.1
    change_low: Positive = 0.02
    range: Annotated[float, Field(ge=1)] = 10.0

    @model_validator(mode="after")
    def _order(self) -> StepLimitSpec:
        if self.change_low >= self.change_high:
            raise ValueError("change_low must be below change_high")
        return self


class DivergenceSpec(Strict):
    cycles: Annotated[int, Field(gt=0)] = 30
    factor: Annotated[float, Field(gt=1)] = 20.0


class ServoSpec(Strict):
    method: Literal["calibration", "perturbation", "broyden"] = "calibration"
    perturbation: PerturbationSpec = PerturbationSpec()
    step_limit: StepLimitSpec = StepLimitSpec()
    tolerance: Positive = 1e-3
    max_moves: Annotated[int, Field(gt=0)] = 1000
    initial_motion: Literal["optical_axis", "none"] = "optical_axis"
    fixation: bool = False
    fixation_mode: Literal["measured", "computed"] = "measured"
    fixation_tolerance: Positive = 0.003
    lost_grace: Annotated[int, Field(ge=0)] = 0
    noise_samples: Annotated[int, Field(ge=1)] = 3
    settle_moves: Annotated[int, Field(ge=0)] = 45
    gain: Annotated[float, Field(gt=0, le=2)] | None = None
    excitation: Annotated[float, Field(ge=0)] = 0.3
    min_perturbation: Annotated[float, Field(ge=0, le=1)] = 0.0
    divergence: DivergenceSpec = DivergenceSpec()


class LogSpec(Strict):
    dir: str = "logs"


class TargetMotionSpec(Strict):
    """The landmarks move at constant speed in the world, per move (the paper's extension)."""

    velocity: Vec3 = (0.0, 0.0, 0.0)  # length units per move
    angular_velocity: Vec3 = (0.0, 0.0, 0.0)  # degrees per move, rotation vector about the
    # landmarks' centroid


class StartRegionSpec(Strict):
    """Where ``uvs bench`` draws start positions around the target position."""

    kind: Literal["box", "shell"] = "box"
    half_size: Positive = 4.0  # box: +-half_size on each axis
    radius: tuple[Positive, Positive] = (2.0, 6.0)  # shell: distance range from the target
    aim: Annotated[float, Field(ge=0)] = 0.5  # the camera looks at the landmarks +- this
    roll: Annotated[float, Field(ge=0)] = 10.0  # and is rolled by up to +- this (degrees)


class BenchSpec(Strict):
    start_region: StartRegionSpec = StartRegionSpec()
    moving_moves: Annotated[int, Field(gt=0)] = 150  # moves per run with a moving target
    steady_moves: Annotated[int, Field(gt=0)] = 50  # the last moves that make the steady state


class Spec(Strict):
    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]+$")]
    seed: Annotated[int, Field(ge=0)] = 0
    camera: CameraSpec = CameraSpec()
    landmarks: Annotated[list[LandmarkSpec], Field(min_length=1)]
    robot: RobotSpec = RobotSpec()
    target: PoseSpec
    start: PoseSpec
    features: Literal["points", "contours"] = "points"
    servo: ServoSpec = ServoSpec()
    log: LogSpec = LogSpec()
    target_motion: TargetMotionSpec | None = None
    bench: BenchSpec = BenchSpec()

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
        return FeatureLayout(len(self.landmarks))

    def intrinsics(self) -> Intrinsics:
        w, h = self.camera.resolution
        return Intrinsics(w, h, self.camera.focal_length, self.camera.projection)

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
            noise_samples=s.noise_samples, settle_moves=s.settle_moves)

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
        msg += f" (got {err['input']!r})"
    return _key_path(loc), msg


def parse_spec(text: str, path: str = "<spec>") -> Spec:
    """Validate YAML text; raises :class:`SpecError` naming ``path``, the key and the problem."""
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise SpecError(path, "", f"not valid YAML: {where}{problem}") from None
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
    return spec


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
    for which in ("start", "target"):
        pose = spec.cam2world(which)
        for i, lm in enumerate(spec.landmark_objects()):
            if np.any(depths(lm.world_vertices(), pose) <= 0):
                raise SpecError(path, which, f"landmark {i} is (partly) behind the camera")


def load_spec(path: str | Path) -> tuple[Spec, str]:
    """Read and validate a spec file; returns the spec and its verbatim text."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise SpecError(str(p), "", f"cannot read: {exc.strerror or exc}") from None
    return parse_spec(text, str(p)), text
