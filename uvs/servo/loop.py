"""The move loop: command a motion, measure, refine, record, and the rules that end a run.

A :class:`ServoLoop` is built from a measurement function (returns a
:class:`~uvs.records.Measurement`), an actuation function (takes an actuator command), the
robot's actuator description, the servo settings and the layout of omega. Nothing else reaches
it: no pose, depth, landmark geometry or kinematics. Every commanded motion goes through
:meth:`ServoLoop.move`, which yields one :class:`~uvs.records.Move` record and applies the
stopping rules; the methods (:mod:`uvs.servo.methods`) decide what to command.
"""

from __future__ import annotations

from collections.abc import Callable, Generator

import numpy as np

from uvs.layout import FeatureLayout
from uvs.records import Actuators, Measurement, Move
from uvs.servo import noise
from uvs.servo.averaging import mean_of_frames
from uvs.servo.config import ServoConfig
from uvs.servo.limits import StepLimits
from uvs.servo.redundancy import avoid_limits
from uvs.servo.stopping import StallRule, Stop, check_end, limiting

MoveGen = Generator[Move, None, Measurement]
Update = Callable[[Measurement], "int | None"]


class ServoLoop:
    """Moves, measurements and records of one run, and the state every method shares."""

    def __init__(self, measure: Callable[[], Measurement],
                 actuate: Callable[[np.ndarray], object],
                 actuators: Actuators, config: ServoConfig,
                 layout: FeatureLayout | None = None,
                 joints: Callable[[], np.ndarray] | None = None):
        self._measure, self._actuate = measure, actuate
        self._joints = joints  # an arm's joint readings (what its controller reports)
        self.joint_limits = None if actuators.limits is None \
            else np.asarray(actuators.limits, float)
        self.actuators, self.config = actuators, config
        self.layout = layout  # None: the affine layout of the first measurement
        self.limits = StepLimits(actuators, config)
        self.perturbation = self.limits.perturbation
        self.fixation_axes: tuple[int, ...] = ()
        self.axes = tuple(range(actuators.count))  # the servoed actuators
        self.rows = np.zeros(0, int)  # the servoed rows of omega
        self.moves = 0
        self.frames = 0  # camera frames measured after moves (several at rest when averaging)
        self.last_frames = 1  # frames averaged in :attr:`last`
        self.jacobian: np.ndarray | None = None
        self.last = Measurement(omega=np.zeros(0))
        self.omega0 = 1.0
        self.best_norm, self.best_move = np.inf, 0  # the best |omega| of any move
        self._stall = StallRule(config)
        self._lost = 0
        self.noise = np.zeros(0)
        self.noise_norm = 0.0
        self.tolerance = config.tolerance
        self.settling = False
        self.recovered = False  # the last move lost a landmark and was undone

    @property
    def step_limit(self) -> np.ndarray:
        return self.limits.current

    # -- the start -----------------------------------------------------------------------
    def begin(self) -> Measurement:
        """The first measurement, the noise floor at rest, the servoed rows."""
        first = self._measure()
        if not first:
            raise Stop("lost", f"before the first move: {first.reason}")
        self.last = first
        if self.layout is None:
            self.layout = FeatureLayout.affine_for(first.omega.size)
        self.measure_noise(first)
        self.omega0 = max(self.norm(), 1e-12)
        self.best_norm, self.best_move = self.norm(), 0
        self.set_fixation_axes(self.fixation_axes)
        return first

    def set_fixation_axes(self, axes: tuple[int, ...]) -> None:
        """Which actuators fixation drives; the rest are servoed, on the rows fixation leaves."""
        self.fixation_axes = tuple(axes)
        self.axes = tuple(j for j in range(self.actuators.count) if j not in self.fixation_axes)
        if self.layout is not None:
            self.rows = self.layout.servoed_rows(bool(self.fixation_axes))

    def measure_noise(self, first: Measurement) -> None:
        """Measurement noise from repeated measurements at rest (no move is made).

        Sets :attr:`noise` (per entry of omega), :attr:`noise_norm` and :attr:`tolerance`, the
        larger of the spec's tolerance and twice the noise norm, so that a noisy run can end
        converged at its noise floor.
        """
        samples = [first.omega]
        for _ in range(max(self.config.noise_samples - 1, 0)):
            again = self._measure()
            if again and again.omega.shape == first.omega.shape:
                samples.append(again.omega)
        floor = noise.measure_noise(samples, self.config.tolerance)
        self.noise, self.noise_norm = floor.per_entry, floor.norm
        self.tolerance = max(self.config.tolerance, 2.0 * self.noise_norm)

    # -- moving --------------------------------------------------------------------------
    def norm(self) -> float:
        return float(np.linalg.norm(self.last.omega))

    def precise_frames(self) -> int:
        """Frames to average for a precise measurement at rest: none to average noise-free;
        with measured noise as many as bring the noise of the mean to half the tolerance, at
        most ``frames``."""
        if self.noise_norm <= 0:
            return 1
        wanted = int(np.ceil((2.0 * self.noise_norm / self.config.tolerance) ** 2))
        return int(min(max(wanted, 1), self.config.frames))

    def floor(self) -> float:
        """The measurement noise in |omega| of :attr:`last` (its frames averaged)."""
        return self.noise_norm / float(np.sqrt(self.last_frames))

    def move(self, command: np.ndarray, kind: str, axis: int | None = None,
             update: Update | None = None, note: str = "", frames: int = 1) -> MoveGen:
        """Command one motion, measure, let ``update`` refine the estimate, yield the record.

        ``update`` returns the actuator whose Jacobian column it changed (-1 for all), or None.
        ``frames`` > 1 averages that many frames taken at rest after the motion.
        """
        cfg = self.config
        if self.moves >= cfg.max_moves:
            raise Stop("max_moves", f"move budget of {cfg.max_moves} spent at |omega| = "
                       f"{self.norm():.3g}")
        command = np.asarray(command, float)
        self._actuate(command)
        self.moves += 1
        meas = mean_of_frames(self._measure, frames, self._count_frame)
        self.recovered = False
        if not meas:
            return (yield from self._recover(command, kind, axis, meas))
        self._lost = 0
        self.last_frames = frames
        if not np.all(np.isfinite(meas.omega)):
            yield self.record(command, kind, axis, meas.omega, None, "omega not finite")
            raise Stop("diverged", f"move {self.moves}: omega is not finite")
        updated = update(meas) if update is not None else None
        self.last = meas
        norm = self.norm()
        if norm < self.best_norm:
            self.best_norm, self.best_move = norm, self.moves
        yield self.record(command, kind, axis, meas.omega, updated, note, frames)
        check_end(self, norm)
        return meas

    def rest(self, frames: int) -> MoveGen:
        """A precise measurement where the camera is: a zero move averaging ``frames``."""
        return self.move(np.zeros(self.actuators.count), "rest", frames=frames,
                         note=f"{frames} frames averaged at rest")

    def _count_frame(self) -> None:
        self.frames += 1

    def _recover(self, command: np.ndarray, kind: str, axis: int | None,
                 meas: Measurement) -> MoveGen:
        """A landmark could not be measured: within the grace, undo the move and carry on
        from where the landmarks were seen; beyond it, the run ends lost."""
        nan = np.full_like(self.last.omega, np.nan)
        yield self.record(command, kind, axis, nan, None, meas.reason)
        self._lost += 1
        if self._lost > self.config.lost_grace or self.moves >= self.config.max_moves:
            raise Stop("lost", f"move {self.moves}: {meas.reason}")
        self._actuate(-command)
        self.moves += 1
        back = self._measure()
        yield self.record(-command, "recover", axis, back.omega if back else nan, None,
                          f"undo: {meas.reason}")
        if not back:
            raise Stop("lost", f"move {self.moves}: {back.reason} (undo failed)")
        self.last, self.recovered, self.last_frames = back, True, 1
        return back

    def record(self, command, kind, axis, omega, updated, note, frames: int = 1) -> Move:
        jac = None if self.jacobian is None else self.jacobian.copy()
        axes = self.axes if jac is not None else ()
        return Move(move=self.moves, kind=kind, command=command.copy(), omega=omega.copy(),
                    step_limit=self.step_limit.copy(), axis=axis, jacobian=jac,
                    jacobian_axes=axes, updated_column=updated, note=note, frames=frames)

    @property
    def stalled_cycles(self) -> int:
        """Cycles since the last new best |omega|."""
        return self._stall.stalled

    def end_cycle(self) -> None:
        """The stall rule at the end of each cycle of the method (:class:`StallRule`)."""
        self._stall.end_cycle(self)

    def limiting(self) -> str:
        """What limits the precision here, as far as the controller can tell."""
        return limiting(self)

    # -- shared pieces of the methods ----------------------------------------------------
    def command(self, values: np.ndarray, axes: tuple[int, ...] | None = None) -> np.ndarray:
        """Full actuator command with ``values`` on ``axes`` (default: the servoed axes)."""
        out = np.zeros(self.actuators.count)
        out[list(self.axes if axes is None else axes)] = values
        return out

    def limit(self, step: np.ndarray, axes: tuple[int, ...] | None = None) -> np.ndarray:
        """Scale a step uniformly so that no axis exceeds its step limit (keeps its direction)."""
        return self.limits.clip(step, self.axes if axes is None else axes)

    def adapt(self, axis: int, column: np.ndarray) -> None:
        """Adaptive step limits from an axis' estimated column."""
        self.limits.adapt(axis, float(np.linalg.norm(column[self.rows])))

    def solve(self, jac: np.ndarray, damping: float | None = None) -> np.ndarray:
        """``-pinv(L) omega`` on the servoed rows, damped by ``damping`` (default: the
        single-frame measured noise); on a redundant arm with ``joint_limits: avoid`` plus
        the motion away from nearby joint limits in the estimate's null space."""
        scale = self.perturbation[list(self.axes)]
        step = noise.solve(jac[self.rows], self.last.omega[self.rows], scale,
                           self.noise_norm if damping is None else damping)
        limits = self.joint_limits
        if self.config.joint_limits == "avoid" and limits is not None \
                and self._joints is not None:
            axes = list(self.axes)
            step = step + avoid_limits(jac[self.rows], scale, self._joints()[axes],
                                       limits[axes],
                                       self.step_limit[axes], 6 - len(self.fixation_axes))
        return step
