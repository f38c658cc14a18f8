"""The one registry of the blind methods: which controller runs a method in each timing.

``METHODS`` (:mod:`uvs.servo.config`) names them; look-then-move runs each through
:class:`~uvs.servo.controller.Controller` and its method (:mod:`uvs.servo.methods`),
continuous timing through a controller of its own per method. The calibrated baseline (ibvs)
is not here: it is a baseline, not a blind method (:mod:`uvs.baselines`).
"""

from __future__ import annotations

from uvs.servo.config import METHODS
from uvs.servo.continuous import ContinuousController
from uvs.servo.controller import Controller
from uvs.servo.perturbed_motion import PerturbedController
from uvs.servo.swept_motion import SweptController

CONTINUOUS: dict[str, type[ContinuousController]] = {
    "calibration": SweptController,
    "perturbation": PerturbedController,
    "broyden": ContinuousController,
}


def controller_class(method: str, timing: str) -> type[Controller] | type[ContinuousController]:
    """The controller that runs ``method`` (one of :data:`METHODS`) in ``timing``
    (look_then_move | continuous)."""
    if method not in METHODS:
        raise ValueError(f"method {method!r}: one of {', '.join(METHODS)}")
    return CONTINUOUS[method] if timing == "continuous" else Controller
