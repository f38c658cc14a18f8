"""The 5-DOF Scorbot ER-VII with a camera in the hand: its DH table on the one kinematic chain
(:mod:`uvs.robots.chain`), and its controller's Cartesian frame (x, y, z, pitch, roll) with
closed-form inverse kinematics. For the simulator only: the controller sees the
:class:`~uvs.records.Actuators` description and the joint readings.
"""

from __future__ import annotations

import numpy as np

from uvs.geometry import euler_to_matrix, transform
from uvs.robots.arm import Arm
from uvs.robots.chain import DHLink, from_dh

# Classic Denavit-Hartenberg table, mm and degrees: (d, a, alpha, theta offset) per joint.
# From CAD-derived models of the ER-VII (other sources give a 350 mm forearm for a = 250 mm
# of joint 3); the tool length 212 mm is the flange. At zero the tool tip is at (812, 0, 358.5).
DH_ER7 = (
    (358.5, 50.0, -90.0, 0.0),  # base (waist)
    (0.0, 300.0, 0.0, 0.0),  # shoulder
    (0.0, 250.0, 0.0, 0.0),  # elbow
    (0.0, 0.0, -90.0, -90.0),  # wrist pitch
    (212.0, 0.0, 0.0, 0.0),  # wrist roll, to the tool flange
)
JOINT_NAMES = ("base", "shoulder", "elbow", "pitch", "roll")
# Joint limits (degrees) in the DH angles above: the ER-VII's mechanical ranges, base +-155,
# shoulder -35 to +130, elbow, pitch +-130, roll +-180. The shoulder range is stated with
# positive raising the arm; in this table a positive shoulder angle lowers it (joint 2 turns
# about +y at zero), so the range is [-130, 35] here.
JOINT_LIMITS = np.array([[-155.0, 155.0], [-130.0, 35.0], [-130.0, 130.0], [-130.0, 130.0],
                         [-180.0, 180.0]])
CARTESIAN_NAMES = ("x", "y", "z", "pitch", "roll")


CHAIN = from_dh([DHLink(a, alpha, d, offset, name=name, limits=tuple(lim))
                 for (d, a, alpha, offset), name, lim in zip(DH_ER7, JOINT_NAMES, JOINT_LIMITS,
                                                             strict=True)])


def forward(joints_deg: np.ndarray) -> np.ndarray:
    """``tool2base`` of the flange for (5,) joint angles in degrees."""
    return CHAIN.forward(joints_deg)


def tool_coordinates(tool2base: np.ndarray) -> np.ndarray:
    """The controller's Cartesian coordinates (x, y, z mm, pitch, roll deg) of a tool pose.

    pitch: the angle of the tool axis in the arm's vertical plane, from the outward horizontal
    (-90 looks straight down, beyond +-90 the tool points back over); roll: the rotation about
    the tool axis, measured as the wrist roll joint would be. The arm's plane is the tool tip's
    azimuth: the tip is taken to lie in front of the base.
    """
    z = tool2base[:3, 2]
    azimuth = np.arctan2(tool2base[1, 3], tool2base[0, 3])
    radial = np.array([np.cos(azimuth), np.sin(azimuth), 0.0])
    pitch = np.degrees(np.arctan2(z[2], float(z @ radial)))
    x = tool2base[:3, 0]
    # the tool x axis at zero roll lies in the arm's vertical plane: roll is measured from it
    side = np.array([-np.sin(azimuth), np.cos(azimuth), 0.0])  # horizontal, across the plane
    up_in_plane = np.cross(z, side)
    roll = np.degrees(np.arctan2(float(x @ side), float(x @ up_in_plane)))
    return np.array([*tool2base[:3, 3], pitch, -roll])


def inverse(coords: np.ndarray, dh=DH_ER7) -> np.ndarray | None:
    """Joint angles (deg) for Cartesian coordinates (x, y, z, pitch, roll); None if out of reach.

    Closed form, elbow up: the base angle from the azimuth of the tool tip, the wrist centre
    212 mm back along the tool axis, shoulder and elbow from the two-link triangle, the wrist
    pitch from the requested tool pitch.
    """
    x, y, z, pitch, roll = np.asarray(coords, float)
    d1, a1 = dh[0][0], dh[0][1]
    a2, a3, d5 = dh[1][1], dh[2][1], dh[4][0]
    base = np.degrees(np.arctan2(y, x))
    r = np.hypot(x, y)
    p = np.radians(pitch)
    # wrist centre in the arm plane (radial, vertical), relative to the shoulder axis
    wr = r - d5 * np.cos(p) - a1
    wz = z - d5 * np.sin(p) - d1
    c3 = (wr ** 2 + wz ** 2 - a2 ** 2 - a3 ** 2) / (2 * a2 * a3)
    if abs(c3) > 1.0:
        return None
    t3 = -np.arccos(c3)  # elbow up under these DH signs: negative elbow angle
    t2 = np.arctan2(wz, wr) - np.arctan2(a3 * np.sin(t3), a2 + a3 * np.cos(t3))
    # DH joints 2, 3 rotate about +y of the base-rotated frame: elevation = -angle
    shoulder, elbow = -np.degrees(t2), -np.degrees(t3)
    wrist = -pitch - shoulder - elbow
    return np.array([base, shoulder, elbow, wrist, roll])


class Tool:
    """The Scorbot controller's Cartesian frame: tool moves (x, y, z mm, pitch, roll deg) in
    the base frame, solved in closed form (:func:`inverse`); out of reach, the largest
    reachable part of the command."""

    names: tuple[str, ...] = CARTESIAN_NAMES
    kinds: tuple[str, ...] = ("translation",) * 3 + ("rotation",) * 2

    def solve(self, arm: Arm, command: np.ndarray) -> tuple[np.ndarray, str]:
        here = tool_coordinates(forward(arm.joints))
        full = inverse(here + command)
        if full is not None:
            return _unwrap(full, arm.joints), ""
        lo, hi = 0.0, 1.0
        for _ in range(30):
            mid = (lo + hi) / 2
            if inverse(here + mid * command) is None:
                hi = mid
            else:
                lo = mid
        sol = inverse(here + lo * command)
        note = f"out of reach: moved {lo:.0%} of the command"
        return (arm.joints.copy() if sol is None else _unwrap(sol, arm.joints)), note

    def command_for(self, arm: Arm, joints: np.ndarray) -> np.ndarray:
        return tool_coordinates(forward(joints)) - tool_coordinates(forward(arm.joints))


def scorbot(joints_deg: np.ndarray, control: str = "joint",
            flange2camera: np.ndarray | None = None,
            base2world: np.ndarray | None = None) -> Arm:
    """The simulated ER-VII with its camera in the hand.

    Fixation candidates, of which the controller picks the best-conditioned pair from measured
    image motion: base, wrist pitch, wrist roll under joint control (the paper uses pitch and
    roll; roll moves the fixation point only when the camera is off the roll axis); every
    Cartesian axis under Cartesian control. No actuator moves the camera along its optical
    axis.
    """
    mount = transform(euler_to_matrix([0, 0, 90]), np.array([0.0, 0, 60])) \
        if flange2camera is None else flange2camera
    fix: tuple[int, ...] = (0, 3, 4) if control == "joint" else (0, 1, 2, 3, 4)
    return Arm(CHAIN, joints_deg, control, mount, base2world, cartesian=Tool(),
               fixation_axes=fix)


def _unwrap(joints: np.ndarray, near: np.ndarray) -> np.ndarray:
    """Angles within 180 degrees of the current ones (roll wraps)."""
    return near + (joints - near + 180.0) % 360.0 - 180.0
