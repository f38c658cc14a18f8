"""``uvs replay --verify``: recompute omega from what the log recorded and compare."""

from __future__ import annotations

import numpy as np

from uvs.features import affine_from_points, invariants
from uvs.log import LogData
from uvs.spec import parse_spec


def verify_log(data: LogData) -> str:
    """Largest difference between recorded omega and omega recomputed from recorded points."""
    if not data.spec_text or not data.target_points:
        return "verify: the log holds no spec or target points to recompute from"
    width = parse_spec(data.spec_text, "spec.yaml").camera.resolution[0]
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
