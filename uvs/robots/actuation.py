"""How a robot executes a command in the simulator (the truth, never told the servo): a scale
error per actuator, Gaussian noise proportional to each command's size, and backlash (a dead
band that a change of direction has to cross before the actuator moves again)."""

from __future__ import annotations

import numpy as np

Seed = np.random.Generator | np.random.SeedSequence | int | list[int] | None


class Actuation:
    """``execute(command)`` gives the motion the actuators really make."""

    def __init__(self, count: int, scale_error=None, noise: float = 0.0, backlash=None,
                 rng: Seed = None):
        self.scale = 1.0 + (np.zeros(count) if scale_error is None
                            else np.asarray(scale_error, float))
        self.noise = float(noise)
        self.play = np.zeros(count) if backlash is None else np.asarray(backlash, float)
        self.rng = np.random.default_rng(rng)
        self.input = np.zeros(count)  # where the drive has been commanded to
        self.output = np.zeros(count)  # where the actuator is: within play / 2 of the input
        # its settings are fixed: whether it moves exactly as commanded is decided once
        self.perfect = bool(np.all(self.scale == 1.0) and self.noise == 0
                            and not np.any(self.play))

    def execute(self, command: np.ndarray) -> np.ndarray:
        command = np.asarray(command, float)
        if self.perfect:
            return command
        moved = command * self.scale
        if self.noise > 0:
            moved = moved + self.rng.normal(0.0, 1.0, moved.shape) * self.noise * np.abs(command)
        if not np.any(self.play):
            return moved
        self.input = self.input + moved
        half = 0.5 * self.play
        new = np.clip(self.output, self.input - half, self.input + half)
        executed, self.output = new - self.output, new
        return executed
