"""The rules that end a run: converged (or at the noise floor, to settle), diverged, stalled;
and what the controller can say about what limits its precision."""

from __future__ import annotations

from collections import deque
from typing import Protocol

import numpy as np

from uvs.records import Actuators
from uvs.servo.config import ServoConfig, StopSettings
from uvs.servo.limits import StepLimits


class LoopState(Protocol):
    """What the rules read of the move loop (:class:`uvs.servo.loop.ServoLoop`)."""

    config: ServoConfig
    actuators: Actuators
    limits: StepLimits
    perturbation: np.ndarray
    axes: tuple[int, ...]
    rows: np.ndarray
    jacobian: np.ndarray | None
    tolerance: float
    noise_norm: float
    settling: bool
    moves: int
    omega0: float
    best_norm: float
    best_move: int

    def norm(self) -> float: ...

    def settle_moves(self) -> int: ...


class Stop(Exception):
    """Ends a run: raised inside the move machinery, caught by the controller."""

    def __init__(self, status: str, reason: str, norm: float | None = None):
        super().__init__(reason)
        self.status, self.reason = status, reason
        self.norm = norm  # |omega| the run ends at; None: the controller's last


class Settle(Exception):
    """|omega| reached the noise floor: average the remaining error out (uvs.servo.settle)."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


def rising(norms: list[float], best: float) -> bool:
    """|omega| grows over these cycle-end values: it rose in at least three cycles of four,
    ending more than 10% above where the window began and above the best seen (a value
    wandering about a floor rises about half the time)."""
    if len(norms) < 2 or norms[-1] <= max(1.1 * norms[0], best):
        return False
    return float(np.mean(np.diff(norms) > 0)) >= 0.75


def check_end(loop: LoopState, norm: float) -> None:
    """The stopping rules after every measured move of |omega| = ``norm``: converged (or,
    with measured noise, at the noise floor: settle first), or diverged past
    ``divergence.factor``."""
    cfg = loop.config
    if norm < loop.tolerance and loop.noise_norm > 0 and not loop.settling \
            and loop.settle_moves() > 0 and loop.jacobian is not None:
        raise Settle(f"|omega| = {norm:.3g} < tolerance {loop.tolerance:.3g} (the measured "
                     f"noise floor)")
    if norm < loop.tolerance and not loop.settling:
        raise Stop("converged", f"|omega| = {norm:.3g} < tolerance {loop.tolerance:.3g}"
                   + (" (the measured noise floor)" if loop.tolerance > cfg.stopping.tolerance
                      else ""))
    if norm > cfg.stopping.divergence_factor * loop.omega0:
        raise Stop("diverged", f"move {loop.moves}: |omega| = {norm:.3g} exceeds "
                   f"{cfg.stopping.divergence_factor:g} x its initial {loop.omega0:.3g}")


class StallRule:
    """The stall rule at the end of each cycle of a method: after ``divergence.cycles``
    cycles without a new best |omega|, the run ends ``diverged`` if |omega| is rising over
    those cycles, else ``stalled``, saying what limits it."""

    def __init__(self, stopping: StopSettings):
        self.best = np.inf  # the best |omega| at the end of a cycle
        self.norms: deque[float] = deque(maxlen=stopping.divergence_cycles)
        self.stalled = 0  # cycles since the last new best

    def end_cycle(self, loop: LoopState) -> None:
        norm = loop.norm()
        self.norms.append(norm)
        if norm < self.best * (1.0 - 1e-3):
            self.best, self.stalled = norm, 0
            return
        self.stalled += 1
        cycles = loop.config.stopping.divergence_cycles
        if self.stalled < cycles:
            return
        if rising(list(self.norms), self.best):
            raise Stop("diverged", f"|omega| rising over the last {cycles} cycles: "
                       f"{self.norms[0]:.3g} -> {norm:.3g} (best "
                       f"{loop.best_norm:.3g} at move {loop.best_move})")
        raise Stop("stalled", f"no improvement on the best |omega| = {loop.best_norm:.3g} "
                   f"(move {loop.best_move}) for {self.stalled} cycles (now {norm:.3g}); "
                   + limiting(loop))


def limiting(loop: LoopState) -> str:
    """What the controller can tell about what limits the precision here: the measured
    noise floor, the estimated Jacobian's conditioning on the servoed rows (axis units
    scaled by the perturbation sizes) and step limits held at their floor."""
    notes = []
    if loop.noise_norm > 0:
        notes.append(f"|omega| is {loop.best_norm / loop.noise_norm:.3g} x the measured "
                     f"noise floor {loop.noise_norm:.3g}")
    if loop.jacobian is not None and loop.rows.size:
        scaled = loop.jacobian[loop.rows] * loop.perturbation[list(loop.axes)]
        sv = np.linalg.svd(scaled, compute_uv=False)
        cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
        notes.append(f"the estimated Jacobian's condition number is {cond:.3g}"
                     + (" (near-singular: some motion barely changes omega)"
                        if cond > 1e3 else ""))
    low = loop.limits.current <= loop.limits.base / loop.config.steps.limit_range * (1 + 1e-9)
    if loop.config.steps.adaptive and np.any(low):
        names = [loop.actuators.names[j] for j in np.flatnonzero(low)]
        notes.append("step limits at their floor on " + ", ".join(names))
    if not notes:
        notes.append("the tolerance may be tighter than these measurements allow")
    return "; ".join(notes)
