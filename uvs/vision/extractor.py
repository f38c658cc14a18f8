"""The feature extractor of a run, chosen in one place: the plain contour one for scenes of
landmarks on black, the tracker for scenes that look like a camera's, direct alignment for
textured landmarks. The simulated scene and ``uvs replay
--verify`` both build theirs here, so a log is checked by the extractor that measured it."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from uvs.layout import PERSPECTIVE_GAIN
from uvs.vision.contours import ContourFeatures
from uvs.vision.texture import TextureFeatures
from uvs.vision.tracking import TrackedContours


def contour_extractor(target_image: np.ndarray, count: int, width: int,
                      inset: tuple[int, int, int, int] | None,
                      designations: Sequence[np.ndarray] | None = None,
                      appearance: str = "affine", gain: float = PERSPECTIVE_GAIN
                      ) -> ContourFeatures | TrackedContours:
    """The extractor for ``count`` landmarks whose target view is ``target_image``.

    ``designations`` (one boolean mask of the target image per landmark, where a user pointed
    at it) marks a realistic scene: its landmarks are tracked (:class:`TrackedContours`, affine
    appearance only). Without them the landmarks are the ``count`` largest regions of the
    target view (:class:`ContourFeatures`). ``inset`` is the camera's frame on a padded canvas;
    ``gain``: projective appearance's perspective gain.
    """
    if designations is not None:
        return TrackedContours(target_image, list(designations), width, inset)
    return ContourFeatures(target_image, count, width, inset, bounded=True,
                           appearance=appearance, gain=gain)


def designated_extractor(target_image: np.ndarray, masks: Sequence[np.ndarray],
                         features: str = "contours", appearance: str = "affine",
                         gain: float = PERSPECTIVE_GAIN) -> TrackedContours | TextureFeatures:
    """The features of landmarks that ``masks`` designate in a camera-sized ``target_image``
    (a rig's, ``uvs track``'s, a textured scene's, and ``--verify`` of each): tracked contours
    (affine), or with ``features: texture`` direct alignment (affine or projective)."""
    h, w = target_image.shape[:2]
    if features == "texture":
        return TextureFeatures(target_image, list(masks), w, appearance, gain=gain)
    return TrackedContours(target_image, list(masks), w, (0, 0, w, h))
