"""When the camera sees a landmark whole: the one rule the simulator, the bench's start search
and the spec checks apply."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from uvs.world.camera import Intrinsics, in_front, in_image, project
from uvs.world.landmarks import Landmark


def unseen(landmarks: Sequence[Landmark], cam2world: np.ndarray, intrinsics: Intrinsics,
           bounded: bool, sides: Sequence[int] | None = None) -> str | None:
    """Why ``cam2world`` does not see every landmark whole, or None.

    Each landmark must be in front of the camera, seen from the side ``sides`` gives (its
    side at the target: a landmark seen from its other side is mirrored), and, with a
    ``bounded`` field of view, inside the image (:func:`~uvs.world.camera.in_image`).
    """
    for i, lm in enumerate(landmarks):
        world = lm.world_vertices()
        if not in_front(world, cam2world):
            return f"landmark {i} is (partly) behind the camera"
        if sides is not None and lm.side(cam2world) != sides[i]:
            return f"landmark {i} is seen from its other side than at the target"
        if bounded and not in_image(project(world, cam2world, intrinsics), intrinsics):
            return f"landmark {i} is partly outside the image"
    return None
