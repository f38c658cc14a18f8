"""A simulated serial arm on a :class:`~uvs.robots.chain.Chain`: joint or Cartesian moves,
joint limits that no command can pass, the camera in the hand or fixed in the world.

The simulated robot controller (the paper's "dedicated robot controller") takes joint moves or,
under Cartesian control, end-link moves that it turns into joint moves with its own inverse
kinematics. A command that would take a joint past its limit, or out of reach, is clipped and
reported; the servo sees only an axis that moved less than asked. Nothing here reaches the
controller but the :class:`~uvs.records.Actuators` description and the joint readings.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from uvs.records import Actuators
from uvs.robots.chain import Chain


@dataclass
class Clip:
    """What the robot controller did to the last command."""

    clipped: bool = False
    reason: str = ""


class Cartesian(Protocol):
    """A robot controller's Cartesian frame: its axes and its inverse kinematics."""

    names: tuple[str, ...]
    kinds: tuple[str, ...]

    def solve(self, arm: Arm, command: np.ndarray) -> tuple[np.ndarray, str]:
        """Joint values for ``command`` from the arm's current joints, and a note if the
        command could be carried out only in part."""
        ...

    def command_for(self, arm: Arm, joints: np.ndarray) -> np.ndarray:
        """The command that takes the end link from where it is to where ``joints`` put it."""
        ...


class EndPose:
    """Cartesian moves of the end link in the base frame: (x, y, z) in length units, then a
    rotation vector (degrees) about the end link's origin; solved by Gauss-Newton on the
    chain's Jacobian from the current joints (for a redundant arm: the nearest solution)."""

    names: tuple[str, ...] = ("x", "y", "z", "rx", "ry", "rz")
    kinds: tuple[str, ...] = ("translation",) * 3 + ("rotation",) * 3
    ITERATIONS = 40

    def solve(self, arm: Arm, command: np.ndarray) -> tuple[np.ndarray, str]:
        from scipy.spatial.transform import Rotation  # Cartesian control only

        chain, lo, hi = arm.chain, arm.limits[:, 0], arm.limits[:, 1]
        here = chain.forward(arm.joints)
        want_p = here[:3, 3] + command[:3]
        want_r = Rotation.from_rotvec(np.radians(command[3:])).as_matrix() @ here[:3, :3]
        reach = max(float(np.abs(want_p).max()), 1.0)
        q = arm.joints.copy()
        rates = chain.rates()
        err = np.inf
        for _ in range(self.ITERATIONS):
            now, jac = chain.pose_and_jacobian(q)
            e = np.concatenate([want_p - now[:3, 3],
                                Rotation.from_matrix(want_r @ now[:3, :3].T).as_rotvec()])
            err = float(np.linalg.norm(e[:3]) / reach + np.linalg.norm(e[3:]))
            if err < 1e-12:
                break
            step = np.linalg.lstsq(jac, e, rcond=None)[0] / rates
            q = np.clip(q + step, lo, hi)
        note = "" if err < 1e-9 else \
            f"out of reach or at a limit: the end link stops {err:.2g} from the command"
        return q, note

    def command_for(self, arm: Arm, joints: np.ndarray) -> np.ndarray:
        from scipy.spatial.transform import Rotation

        here, there = arm.chain.forward(arm.joints), arm.chain.forward(joints)
        turn = Rotation.from_matrix(there[:3, :3] @ here[:3, :3].T).as_rotvec()
        return np.concatenate([there[:3, 3] - here[:3, 3], np.degrees(turn)])


class Arm:
    """The simulated arm: ``actuate`` takes joint moves (deg, length units) or Cartesian moves.

    ``camera``: ``hand`` (at ``end2camera`` on the end link) or ``fixed`` (at
    ``fixed_cam2world``, watching landmarks that may ride on the end link).
    """

    def __init__(self, chain: Chain, joints: np.ndarray, control: str = "joint",
                 end2camera: np.ndarray | None = None, base2world: np.ndarray | None = None,
                 camera: str = "hand", fixed_cam2world: np.ndarray | None = None,
                 cartesian: Cartesian | None = None,
                 fixation_axes: tuple[int, ...] | None = None):
        self.chain = chain
        self.limits = chain.limits
        self.control = control
        self.end2camera = np.eye(4) if end2camera is None else end2camera
        self.base2world = np.eye(4) if base2world is None else base2world
        self.camera = camera
        self.fixed_cam2world = fixed_cam2world
        self.cartesian: Cartesian = cartesian or EndPose()
        self.last_clip = Clip()
        self.joints = np.asarray(joints, float).copy()
        self._update()
        if control == "joint":
            names = chain.names
            kinds = tuple("translation" if k == "prismatic" else "rotation"
                          for k in chain.kinds)
        else:
            names, kinds = self.cartesian.names, self.cartesian.kinds
        if fixation_axes is None:  # candidates: every rotation; the controller picks a pair
            fixation_axes = tuple(i for i, k in enumerate(kinds) if k == "rotation") \
                if control == "joint" else tuple(range(len(names)))
        self.actuators = Actuators(names=names, kinds=kinds, optical_axis=None,
                                   fixation_axes=fixation_axes,
                                   limits=tuple(map(tuple, self.limits.tolist()))
                                   if control == "joint" else None)

    def _update(self) -> None:
        self.end2world = self.base2world @ self.chain.forward(self.joints)

    @property
    def cam2world(self) -> np.ndarray:
        if self.camera == "fixed":
            assert self.fixed_cam2world is not None
            return self.fixed_cam2world
        return self.end2world @ self.end2camera

    def read_joints(self) -> np.ndarray:
        """The joint readings (what a real arm's controller reports of itself)."""
        return self.joints.copy()

    def actuate(self, command: np.ndarray) -> Clip:
        command = np.asarray(command, float)
        note = ""
        if self.control == "joint":
            wanted = self.joints + command
        else:
            wanted, note = self.cartesian.solve(self, command)
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        clipped = np.clip(wanted, lo, hi)
        reasons = [f"{self.chain.names[i]} limited to {clipped[i]:.1f}"
                   f"{' deg' if self.chain.kinds[i] == 'revolute' else ''}"
                   for i in np.flatnonzero(np.abs(clipped - wanted) > 1e-9)]
        if note:
            reasons.insert(0, note)
        self.joints = clipped
        self._update()
        self.last_clip = Clip(bool(reasons), "; ".join(reasons))
        return self.last_clip

    def at_limit(self, tolerance: float = 1e-6) -> np.ndarray:
        """(n,) which joints are at a limit (within ``tolerance`` of their range)."""
        span = np.where(np.isfinite(self.limits[:, 1] - self.limits[:, 0]),
                        self.limits[:, 1] - self.limits[:, 0], 1.0)
        lo = self.joints - self.limits[:, 0] <= tolerance * span
        hi = self.limits[:, 1] - self.joints <= tolerance * span
        return lo | hi

    def link_points(self, joints: np.ndarray) -> np.ndarray:
        """(L, 3) world positions of the joints, the end link and the camera: a stick drawing."""
        frames = self.chain.frames(joints)
        pts = [(self.base2world @ f)[:3, 3] for f in frames]
        if self.camera == "hand":
            pts.append((self.base2world @ frames[-1] @ self.end2camera)[:3, 3])
        return np.array(pts)
