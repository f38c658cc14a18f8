"""``uvs replay --verify``: recompute omega from what the log recorded and compare."""

from __future__ import annotations

import numpy as np

from uvs.contours import ContourFeatures
from uvs.features import affine_from_points, invariants
from uvs.log import LogData
from uvs.spec import parse_spec


def verify_log(data: LogData) -> str:
    """Largest difference between recorded omega and omega recomputed from the record.

    Contours: from the recorded images, tracked from the recorded target image as in the run.
    Points: from the recorded image points.
    """
    if not data.spec_text:
        return "verify: the log holds no spec"
    spec = parse_spec(data.spec_text, "spec.yaml")
    width = spec.camera.resolution[0]
    if spec.features == "contours":
        pad = 0 if spec.camera.field_of_view == "bounded" else width // 2
        return _verify_contours(data, width, len(spec.landmarks), pad)
    if not data.target_points:
        return "verify: the log holds no target points to recompute from"
    worst, checked = 0.0, 0
    for move in data.moves:
        if not move.points or not np.all(np.isfinite(move.omega)):
            continue
        again = np.concatenate([invariants(affine_from_points(t, p), width)
                                for t, p in zip(data.target_points, move.points, strict=True)])
        worst = max(worst, float(np.abs(again - move.omega).max()))
        checked += 1
    return f"verify: {checked} moves recomputed from recorded points; largest |omega| " \
           f"difference {worst:.3g}"


def _verify_contours(data: LogData, width: int, count: int, pad: int) -> str:
    """The log holds the camera's frames; with an unbounded field of view the features were
    computed on a canvas padded by ``pad`` on each side, rebuilt here with black borders (so
    the check is exact while the landmarks stay inside the frame)."""
    if data.target_image is None:
        return "verify: the log holds no target image"
    h, w = data.target_image.shape
    inset = (pad, pad, w + pad, h + pad)

    def canvas(image: np.ndarray) -> np.ndarray:
        return np.pad(image, pad) if pad else image

    features = ContourFeatures(canvas(data.target_image), count, width, inset)
    worst, checked = 0.0, 0
    for move in data.moves:
        if move.image is None or not np.all(np.isfinite(move.omega)) or not move.omega.size:
            continue
        meas = features.measure(canvas(move.image))
        if not meas:
            return f"verify: move {move.move}: {meas.reason}"
        worst = max(worst, float(np.abs(meas.omega - move.omega).max()))
        checked += 1
    return f"verify: {checked} moves recomputed from recorded images; largest |omega| " \
           f"difference {worst:.3g}"
