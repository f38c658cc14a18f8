"""A complete rig: a camera that flies over a flat board with two landmarks (docs/rigs.md)."""

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

SHAPES = [np.array([[-3, -2], [1, -2], [1, -1], [-2, -1], [-2, 1], [-3, 1]], float),
          np.array([[1.5, 0.2], [3.6, 0.4], [3.3, 2.3], [1.9, 2.1], [1.4, 1.2]], float)]


def pose(position, rotation_deg):
    cam2world = np.eye(4)
    cam2world[:3, :3] = Rotation.from_rotvec(rotation_deg, degrees=True).as_matrix()
    cam2world[:3, 3] = position
    return cam2world


class FlatRig:
    axes = ("tx", "ty", "tz", "rx", "ry", "rz")  # moves in the camera's own frame
    kinds = ("translation",) * 3 + ("rotation",) * 3
    optical_axis = 2

    def __init__(self, start=(0.8, -0.5, -9.0), start_rotation=(4.0, -3.0, 10.0),
                 target=(0.0, 0.0, -8.0), size=(640, 480), focal=600.0):
        self.cam2world, self.target = pose(start, start_rotation), pose(target, (0, 0, 0))
        self.size, self.focal = size, focal

    def grab(self):
        return self.render(self.cam2world)

    def move(self, command):
        self.cam2world = self.cam2world @ pose(command[:3], command[3:])

    def reset(self, start):  # uvs bench: the camera at (x, y, z, rx, ry, rz)
        self.cam2world = pose(start[:3], start[3:])

    def render(self, cam2world, labels=False):
        w, h = self.size
        k = 1 if labels else 4  # 4 x 4 samples a pixel, averaged
        image = np.full((h * k, w * k), 0 if labels else 30, np.uint8)
        world2cam = np.linalg.inv(cam2world)
        for n, shape in enumerate(SHAPES, start=1):
            xyz = world2cam[:3, :3] @ np.c_[shape, np.zeros(len(shape))].T + world2cam[:3, 3:]
            uv = k * (self.focal * xyz[:2] / xyz[2] + np.array([[w / 2], [h / 2]]))
            cv2.fillPoly(image, [np.round(uv.T * 16 + 8 * (k - 1)).astype(np.int32)],
                         n if labels else 220, cv2.LINE_8, shift=4)
        return cv2.resize(image, (w, h), interpolation=cv2.INTER_AREA) if k > 1 else image

    def target_view(self):  # for uvs capture: the target image and its label image
        return self.render(self.target), self.render(self.target, labels=True)

    def truth(self):  # simulated rigs only; the controller never reads it
        return {"cam2world": self.cam2world.copy()}

    def target_truth(self):
        return {"cam2world": self.target.copy()}


make = FlatRig  # the factory that rig.driver names: make(**rig.options)
