"""Step limits: the largest move per axis per step, fixed or adapted to the appearance change."""

from __future__ import annotations

import numpy as np

from uvs.records import Actuators
from uvs.servo.config import StepSettings


def error_scale(norm: float, omega0: float, floor: float) -> float:
    """Fraction by which deliberate moves shrink: |omega| over the start's, within
    ``[floor, 1]`` (``servo.min_perturbation``); both timings size their moves by it."""
    return float(np.clip(norm / omega0, floor, 1.0))


class StepLimits:
    """Per-actuator perturbation sizes, base step limits and the limits in force."""

    def __init__(self, actuators: Actuators, steps: StepSettings):
        self.steps = steps
        kinds = np.array([k == "translation" for k in actuators.kinds])
        self.perturbation = np.where(kinds, steps.perturbation_translation,
                                     steps.perturbation_rotation)
        self.base = np.where(kinds, steps.limit_translation, steps.limit_rotation)
        self.current = self.base.copy()

    def clip(self, step: np.ndarray, axes: tuple[int, ...]) -> np.ndarray:
        """Scale a step uniformly so that no axis exceeds its limit (keeps its direction)."""
        lim = self.current[list(axes)]
        ratio = float(np.max(np.abs(step) / lim)) if step.size else 0.0
        return step / ratio if ratio > 1.0 else step

    def adapt(self, axis: int, change: float) -> None:
        """Adaptive limits (the paper, section 3.2): slow an axis whose full-limit move changes
        the appearance by more than ``change_high``, speed up one below ``change_low``.
        ``change`` is |d omega / d alpha_axis| on the servoed rows."""
        cfg = self.steps
        if not cfg.adaptive:
            return
        change = change * self.current[axis]
        if change > cfg.change_high:
            self.current[axis] *= cfg.shrink
        elif change < cfg.change_low:
            self.current[axis] *= cfg.grow
        lo, hi = self.base[axis] / cfg.limit_range, self.base[axis] * cfg.limit_range
        self.current[axis] = float(np.clip(self.current[axis], lo, hi))
