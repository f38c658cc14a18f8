"""CALIBRATED BASELINE on an arm: the IBVS camera velocity turned into an arm command through
the arm's kinematic Jacobian, which the simulator knows and the uncalibrated methods never see.

IBVS gives the camera's motion relative to the landmarks, a twist ``(v, w)`` in the camera
frame (translation in length units, rotation in degrees, one step's worth). With the camera
in the hand the end link moves so that the camera makes that motion; with a fixed camera
watching landmarks on the end link, the end link makes the opposite relative motion. Either
way the joint step is the least-squares one, ``pinv(J) twist``, and under Cartesian control
the command that takes the end link to where that joint step would.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from uvs.geometry import invert
from uvs.robots.arm import Arm


def end_twist(arm: Arm, camera_twist: np.ndarray) -> np.ndarray:
    """(6,) twist of the end link in the base frame (velocity of its origin, angular
    velocity in rad) that makes the camera-frame relative motion ``camera_twist``."""
    cam = arm.cam2world
    base = arm.base2world
    r = base[:3, :3].T @ cam[:3, :3]  # camera axes in the base frame
    to_base = invert(base)
    c = (to_base @ cam)[:3, 3]
    p = (to_base @ arm.end2world)[:3, 3]  # the end link where the arm is (computed on moving)
    v, w = r @ camera_twist[:3], r @ np.radians(camera_twist[3:])
    sign = -1.0 if arm.camera == "fixed" else 1.0
    return sign * np.concatenate([v + np.cross(w, p - c), w])


def arm_command(arm: Arm) -> Callable[[np.ndarray], np.ndarray]:
    """The arm's command (joint or Cartesian) for an IBVS camera twist, where the arm is."""

    def command(camera_twist: np.ndarray) -> np.ndarray:
        twist = end_twist(arm, np.asarray(camera_twist, float))
        step = np.linalg.pinv(arm.chain.jacobian(arm.joints)) @ twist / arm.chain.rates()
        if arm.control == "joint":
            return step
        return arm.cartesian.command_for(arm, arm.joints + step)

    return command
