"""The paper's simulated free-flying camera (the "bee"): six actuators on the camera axes."""

from __future__ import annotations

import numpy as np

from uvs.geometry import motion
from uvs.records import Actuators

ACTUATORS = Actuators(
    names=("tx", "ty", "tz", "rx", "ry", "rz"),
    kinds=("translation",) * 3 + ("rotation",) * 3,
    optical_axis=2,
    fixation_axes=(3, 4),
)


class FreeFlyer:
    """A camera that moves by ``(tx, ty, tz, rx, ry, rz)`` in its own current frame.

    Translations are in scene length units, rotations a rotation vector in degrees; one command
    is one rigid motion ``cam2world <- cam2world @ motion(t, r)``.
    """

    actuators = ACTUATORS

    def __init__(self, cam2world: np.ndarray, mount: np.ndarray | None = None):
        self.cam2world = np.array(cam2world, float)
        # the actuator frame's axes in the camera frame (a camera mounted at an unknown angle)
        self.mount = None if mount is None or np.allclose(mount, np.eye(3)) else mount

    def actuate(self, command: np.ndarray) -> None:
        command = np.asarray(command, float)
        t, r = command[:3], command[3:]
        if self.mount is not None:
            t, r = self.mount @ t, self.mount @ r
        self.cam2world = self.cam2world @ motion(t, r)

    @property
    def joints(self) -> None:
        return None
