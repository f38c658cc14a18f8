"""A serial kinematic chain: forward kinematics and the geometric Jacobian, for the simulator.

One representation serves every arm (the Scorbot, the ready arms, a DH table of the spec, a
URDF): each joint is a fixed ``placement`` (its frame at zero, in the frame of the joint before
it, or of the base for the first), then a motion about (revolute) or along (prismatic) a unit
``axis`` of that frame by the joint variable; ``tool`` places the end link in the last joint's
moved frame. Joint variables are in degrees (revolute) and length units (prismatic), as in the
specs; the Jacobian is per radian and per length unit.

Nothing here reaches the controller: it knows its joint readings and limits, not the chain.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

KINDS = ("revolute", "prismatic")
MAX_JOINTS = 16


def rotation_about(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """(3, 3) rotation by ``angle_rad`` about a unit ``axis`` (Rodrigues)."""
    x, y, z = axis
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    v = 1.0 - c
    return np.array([[c + x * x * v, x * y * v - z * s, x * z * v + y * s],
                     [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
                     [z * x * v - y * s, z * y * v + x * s, c + z * z * v]])


@dataclass(frozen=True)
class Joint:
    name: str
    kind: str  # revolute | prismatic
    placement: np.ndarray  # (4, 4) this joint's frame at zero, in the previous joint's frame
    axis: np.ndarray  # (3,) unit vector in this joint's frame
    limits: tuple[float, float]  # degrees (revolute) or length units (prismatic)



@dataclass(frozen=True)
class Chain:
    """``joints`` from the base outwards and the end link's ``tool`` placement."""

    joints: tuple[Joint, ...]
    tool: np.ndarray = field(default_factory=lambda: np.eye(4))

    @property
    def count(self) -> int:
        return len(self.joints)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def limits(self) -> np.ndarray:
        """(n, 2) joint limits, low then high."""
        return np.array([j.limits for j in self.joints], float).reshape(-1, 2)

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple(j.kind for j in self.joints)

    @cached_property
    def _engine(self) -> _Engine:
        return _Engine(self)

    def _values(self, q: ArrayLike) -> np.ndarray:
        values = np.asarray(q, float)
        if values.shape != (self.count,):
            raise ValueError(f"{self.count} joint values expected, got {values.shape}")
        return values * self.rates()

    def frames(self, q: ArrayLike) -> list[np.ndarray]:
        """``frame2base`` of each joint (placed, before its own motion), then of the end link."""
        return self._engine.frames(self._values(q))

    def forward(self, q: ArrayLike) -> np.ndarray:
        """``end2base``: the end link's pose at joint values ``q``."""
        return self._engine.forward(self._values(q))

    def jacobian(self, q: ArrayLike, point: np.ndarray | None = None) -> np.ndarray:
        """(6, n) geometric Jacobian in the base frame: d(velocity of ``point``, angular
        velocity) / d(joint rate), ``point`` (base frame) by default the end link's origin.
        Revolute column ``[a x (p - o), a]``, prismatic ``[a, 0]``, with ``a`` the joint's
        axis and ``o`` its origin in the base frame."""
        return self.pose_and_jacobian(q, point)[1]

    def pose_and_jacobian(self, q: ArrayLike, point: np.ndarray | None = None) \
            -> tuple[np.ndarray, np.ndarray]:
        """``end2base`` and :meth:`jacobian` from one pass along the chain."""
        end, jac = self._engine.pose_and_jacobian(self._values(q))
        if point is not None:  # the velocity of another point: v + w x (point - end origin)
            jac[:3] += np.cross(jac[3:].T, np.asarray(point, float) - end[:3, 3]).T
        return end, jac

    def rates(self) -> np.ndarray:
        """Per joint, the factor from the spec's unit to the Jacobian's (deg -> rad); read
        only (built once: every kinematics call scales by it)."""
        return self._rates

    @cached_property
    def _rates(self) -> np.ndarray:
        rates = np.array([np.pi / 180 if j.kind == "revolute" else 1.0 for j in self.joints])
        rates.setflags(write=False)
        return rates


class _Engine:
    """The chain as a Pinocchio model: its forward kinematics and frame Jacobian (2-3 us a
    call on a UR5 against 200-500 us for the same chain in numpy, benchmarks/
    kinematics_cost.py). Built from the chain's own placements and axes."""

    AXES: dict[tuple[float, ...], str] = {(1.0, 0.0, 0.0): "X", (0.0, 1.0, 0.0): "Y",
                                          (0.0, 0.0, 1.0): "Z"}

    def __init__(self, chain: Chain):
        import pinocchio as pin

        self.pin = pin
        model = pin.Model()
        parent = 0
        self.parents = []
        for joint in chain.joints:
            aligned = self.AXES.get(tuple(float(v) for v in joint.axis))
            prefix = "R" if joint.kind == "revolute" else "P"
            if aligned is not None:
                jm = getattr(pin, f"JointModel{prefix}{aligned}")()
            elif joint.kind == "revolute":
                jm = pin.JointModelRevoluteUnaligned(np.asarray(joint.axis, float))
            else:
                jm = pin.JointModelPrismaticUnaligned(np.asarray(joint.axis, float))
            self.parents.append(parent)
            parent = model.addJoint(parent, jm, _se3(pin, joint.placement), joint.name)
        self.end = model.addFrame(pin.Frame("end", parent, _se3(pin, chain.tool),
                                            pin.FrameType.OP_FRAME))
        self.placements = [j.placement for j in chain.joints]
        self.model, self.data = model, model.createData()

    def forward(self, q: np.ndarray) -> np.ndarray:
        pin = self.pin
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self.end).homogeneous.copy()

    def frames(self, q: np.ndarray) -> list[np.ndarray]:
        end = self.forward(q)
        oMi = self.data.oMi
        return [oMi[p].homogeneous @ m for p, m in zip(self.parents, self.placements,
                                                       strict=True)] + [end]

    def pose_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pin = self.pin
        jac = pin.computeFrameJacobian(self.model, self.data, q, self.end,
                                       pin.LOCAL_WORLD_ALIGNED)
        return self.data.oMf[self.end].homogeneous.copy(), np.array(jac)


def _se3(pin, matrix: np.ndarray):
    return pin.SE3(np.asarray(matrix[:3, :3], float), np.asarray(matrix[:3, 3], float))


def _rx(deg: float) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = rotation_about(np.array([1.0, 0.0, 0.0]), np.radians(deg))
    return out


def _rz(deg: float) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = rotation_about(np.array([0.0, 0.0, 1.0]), np.radians(deg))
    return out


def _shift(x: float = 0.0, z: float = 0.0) -> np.ndarray:
    out = np.eye(4)
    out[0, 3], out[2, 3] = x, z
    return out


@dataclass(frozen=True)
class DHLink:
    """One row of a Denavit-Hartenberg table: lengths in the spec's units, angles in degrees.
    For a revolute joint theta = q + offset; for a prismatic one d_total = q + offset and
    ``theta`` is the fixed angle."""

    a: float
    alpha: float
    d: float
    offset: float = 0.0
    kind: str = "revolute"
    limits: tuple[float, float] = (-180.0, 180.0)
    theta: float = 0.0
    name: str = ""


def from_dh(links: Sequence[DHLink], convention: str = "standard",
            tool: np.ndarray | None = None) -> Chain:
    """The chain of a DH table.

    standard (Denavit-Hartenberg): link i is Rz(theta) Tz(d) Tx(a) Rx(alpha), the joint
    moving theta (revolute) or d (prismatic); modified (Craig): Rx(alpha) Tx(a) Rz(theta) Tz(d).
    ``tool``: the end link in the last link's frame.
    """
    if convention not in ("standard", "modified"):
        raise ValueError(f"convention: standard or modified, got {convention!r}")
    joints = []
    pending = np.eye(4)  # the fixed part left over from the link before (standard DH)
    for i, link in enumerate(links):
        name = link.name or f"joint{i + 1}"
        if link.kind not in KINDS:
            raise ValueError(f"links[{i}].joint: revolute or prismatic, got {link.kind!r}")
        if link.kind == "revolute":
            fixed_theta, fixed_d = link.offset, link.d
        else:
            fixed_theta, fixed_d = link.theta, link.d + link.offset
        if convention == "standard":
            # Rz(q) commutes with Rz(offset) Tz(d); Tz(q) with Rz(theta) Tz(d)
            placement = pending
            pending = _rz(fixed_theta) @ _shift(z=fixed_d) @ _shift(x=link.a) @ _rx(link.alpha)
        else:
            placement = _rx(link.alpha) @ _shift(x=link.a) @ _rz(fixed_theta) \
                @ _shift(z=fixed_d)
        joints.append(Joint(name, link.kind, placement, np.array([0.0, 0.0, 1.0]),
                            (float(link.limits[0]), float(link.limits[1]))))
    end = pending if convention == "standard" else np.eye(4)
    return Chain(tuple(joints), end @ (np.eye(4) if tool is None else tool))
