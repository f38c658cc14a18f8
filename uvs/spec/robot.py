"""The spec's ``robot`` section: which robot, how it is commanded, where its camera is, and
the simulated arm built from it (the truth: the controller sees only actuators and joints)."""

from __future__ import annotations

import functools
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from uvs.geometry import euler_to_matrix, transform
from uvs.robots.arm import Arm
from uvs.robots.chain import MAX_JOINTS, Chain, DHLink, from_dh
from uvs.robots.ready import READY
from uvs.spec.types import Angle, Length, Rot3, Strict, Vec3

ARMS = ("scorbot_er7", "ur5", "panda", "puma560", "dh", "urdf")
JOINT_COUNT = {"free_flyer": 6, "scorbot_er7": 5, "ur5": 6, "panda": 7, "puma560": 6}


class MountSpec(Strict):
    position: Vec3 = (0.0, 0.0, 60.0)  # in the end link's frame (the Scorbot's flange: mm)
    rotation: Rot3 = (0.0, 0.0, 90.0)  # extrinsic XYZ degrees: image y points down at zero


Fraction = Annotated[float, Field(ge=-0.9, le=10)]
DeadBand = Annotated[float, Field(ge=0, le=1e3)]


class ActuationSpec(Strict):
    """How the robot executes a command (the truth, never told the servo): per actuator a
    scale error, Gaussian noise proportional to the command, backlash on direction changes."""

    scale_error: list[Fraction] | None = None  # one fraction per actuator: executed (1 + e) x
    noise: Annotated[float, Field(ge=0, le=1)] = 0.0  # std, fraction of each command's size
    backlash: list[DeadBand] | None = None  # one dead band per actuator, in its units


Rate = Annotated[float, Field(gt=0, le=1e6)]


class DynamicsSpec(Strict):
    """The robot's speed and acceleration limits per actuator (its units a second, and a second
    squared; degrees for rotations and revolute joints), used with ``servo.timing: {mode:
    continuous}``; a real robot's controller is configured with them, so the servo knows them.
    null: unlimited."""

    max_velocity: Annotated[list[Rate], Field(min_length=1, max_length=32)] | None = None
    max_acceleration: Annotated[list[Rate], Field(min_length=1, max_length=32)] | None = None


class DHLinkSpec(Strict):
    """One row of a DH table (``robot.model: dh``): lengths in the scene's unit, degrees."""

    a: Length = 0.0
    alpha: Angle = 0.0
    d: Length = 0.0
    offset: Length = 0.0  # revolute: theta = q + offset (deg); prismatic: d + q + offset
    theta: Angle = 0.0  # prismatic: the fixed joint angle
    joint: Literal["revolute", "prismatic"] = "revolute"
    limits: tuple[Length, Length] = (-180.0, 180.0)  # of q: degrees, or length for prismatic
    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]+$", max_length=64)] | None = None

    @field_validator("limits")
    @classmethod
    def _ordered(cls, v: tuple[float, float]) -> tuple[float, float]:
        if v[0] > v[1]:
            raise ValueError(f"limits: low above high ({v[0]:g} > {v[1]:g})")
        return v


Name = Annotated[str, Field(min_length=1, max_length=256, pattern=r"^[^\x00]*$")]


class RobotSpec(Strict):
    model: Literal["free_flyer", "scorbot_er7", "ur5", "panda", "puma560", "dh", "urdf"] = \
        "free_flyer"
    control: Literal["joint", "cartesian"] = "joint"
    camera: Literal["hand", "fixed"] = "hand"  # fixed: at camera.pose, watching the arm
    # the camera on the end link (null: the Scorbot's 60 mm mount, for other arms the end
    # link's own frame, looking along its z axis)
    camera_mount: MountSpec | None = None
    convention: Literal["standard", "modified"] = "standard"  # model: dh
    links: Annotated[list[DHLinkSpec], Field(min_length=1, max_length=MAX_JOINTS)] | None = None
    urdf: Name | None = None  # model: urdf: the file, relative to the spec
    base_link: Name | None = None
    end_link: Name | None = None
    mount_rotation: Rot3 = (0.0, 0.0, 0.0)  # free flyer: actuator frame -> camera frame (deg)
    actuation: ActuationSpec = ActuationSpec()
    dynamics: DynamicsSpec = DynamicsSpec()

    @model_validator(mode="after")
    def _consistent(self) -> RobotSpec:
        if (self.model == "dh") != (self.links is not None):
            raise ValueError("links: a DH table is given with model: dh, and model: dh needs "
                             "one")
        urdf_keys = {"urdf": self.urdf, "base_link": self.base_link, "end_link": self.end_link}
        for key, value in urdf_keys.items():
            if (self.model == "urdf") != (value is not None):
                raise ValueError(f"{key}: model: urdf needs urdf, base_link and end_link "
                                 f"(and only it takes them)")
        if self.model == "free_flyer" and self.camera == "fixed":
            raise ValueError("camera: fixed is for arms (the free flyer is the camera)")
        if self.model == "free_flyer" and self.camera_mount is not None:
            raise ValueError("camera_mount: for arms (the free flyer's is mount_rotation)")
        if self.model != "free_flyer" and any(self.mount_rotation):
            raise ValueError("mount_rotation: for the free flyer (the arm's camera is placed "
                             "by camera_mount)")
        count = self.actuator_count()
        wrong = None if count is None else self.actuation_mismatch(count)
        if wrong:
            raise ValueError(f"{wrong[0]}: {wrong[1]}")
        return self

    def actuation_mismatch(self, count: int) -> tuple[str, str] | None:
        """(key, problem) where ``robot.actuation`` or ``robot.dynamics`` does not give one
        value per actuator (the key below ``robot.``)."""
        for group in ("actuation", "dynamics"):
            for key in ("scale_error", "backlash") if group == "actuation" \
                    else ("max_velocity", "max_acceleration"):
                values = getattr(getattr(self, group), key)
                if values is not None and len(values) != count:
                    return f"{group}.{key}", (f"one value per actuator ({count} for "
                                              f"{self.model}), got {len(values)}")
        return None

    def actuator_count(self) -> int | None:
        """Actuators the controller drives (None: a URDF's, known once it is read)."""
        if self.control == "cartesian" and self.model != "free_flyer":
            return 5 if self.model == "scorbot_er7" else 6
        if self.model == "dh":
            assert self.links is not None
            return len(self.links)
        return JOINT_COUNT.get(self.model)

    @property
    def arm(self) -> bool:
        return self.model != "free_flyer"

    def flange2camera(self) -> np.ndarray:
        """The camera on the end link (``end2camera``)."""
        m = self.camera_mount
        if m is None:
            if self.model != "scorbot_er7":
                return np.eye(4)
            m = MountSpec()
        return transform(euler_to_matrix(m.rotation), np.asarray(m.position, float))

    def chain(self) -> Chain | None:
        """The arm's kinematic chain (None for the free flyer); a URDF's path must have been
        resolved (:func:`uvs.spec.schema.spec_from_mapping` does)."""
        if not self.arm:
            return None
        return _chain(self.model_dump_json(include={"model", "convention", "links", "urdf",
                                                    "base_link", "end_link"}))


@functools.lru_cache(maxsize=32)
def _chain(key: str) -> Chain:
    robot = RobotSpec.model_validate_json(key)
    if robot.model == "scorbot_er7":
        from uvs.robots.scorbot import CHAIN

        return CHAIN
    if robot.model in READY:
        return READY[robot.model]()
    if robot.model == "dh":
        assert robot.links is not None
        return from_dh([DHLink(lk.a, lk.alpha, lk.d, lk.offset, lk.joint, lk.limits, lk.theta,
                               lk.name or f"joint{i + 1}") for i, lk in enumerate(robot.links)],
                       robot.convention)
    from uvs.robots.urdf import from_urdf

    assert robot.urdf and robot.base_link and robot.end_link
    return from_urdf(robot.urdf, robot.base_link, robot.end_link)


def build_arm(robot: RobotSpec, joints: np.ndarray,
              fixed_cam2world: np.ndarray | None = None) -> Arm:
    """The simulated arm of a spec at ``joints``."""
    if robot.model == "scorbot_er7" and robot.camera == "hand":
        from uvs.robots.scorbot import scorbot

        return scorbot(joints, robot.control, robot.flange2camera())
    chain = robot.chain()
    assert chain is not None
    cartesian = None
    if robot.model == "scorbot_er7":
        from uvs.robots.scorbot import Tool

        cartesian = Tool()
    return Arm(chain, joints, robot.control, robot.flange2camera(), camera=robot.camera,
               fixed_cam2world=fixed_cam2world, cartesian=cartesian)
