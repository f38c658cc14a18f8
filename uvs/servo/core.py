"""The servo core both timings stand on: one move-and-measure protocol and what is written once
on top of it.

A timing says how a displacement is made and how a mean at rest is taken, and nothing else
the shared pieces need:

- :meth:`ServoCore.displace` moves by a command from rest to rest and measures there (the mean
  of ``frames`` frames at rest): look-then-move, one blocking move
  (:meth:`uvs.servo.loop.ServoLoop.move`); in time, a velocity profile within the limits, held
  until a frame exposed at rest arrives (:class:`uvs.servo.continuous.ContinuousController`);
- :meth:`ServoCore.at_rest` is the mean of frames where the robot is;
- :meth:`ServoCore.clock` is the time in the unit of the target's own motion term (a move, a
  second).

On these stand, once each: the calibration sweep (:func:`uvs.servo.sweep.calibrate`), settling
at the noise floor (:func:`uvs.servo.settle.settle`), the secant update with its guards
(:class:`uvs.servo.estimate.Secant`), the noise start and weighting (:meth:`take_noise`,
:func:`uvs.servo.noise.noise_start`), the damped step (:meth:`solve`), the records
(:meth:`record`) and the tally of moves, frames and the best |omega| with the outcome
(:class:`uvs.servo.progress.Progress`).

The hooks for what only look-then-move does (keeping the landmarks in view, the stall rule, an
estimate's staleness) are identities here; :class:`~uvs.servo.loop.ServoLoop` overrides them,
and the settings table (docs/settings.md) says which settings each timing honours.
"""

from __future__ import annotations

from collections.abc import Callable, Generator

import numpy as np

from uvs.layout import FeatureLayout
from uvs.records import Actuators, Measurement, Move
from uvs.servo import noise
from uvs.servo.config import ServoConfig
from uvs.servo.limits import StepLimits
from uvs.servo.progress import Progress
from uvs.vectors import norm

MoveGen = Generator[Move, None, Measurement]
Update = Callable[[Measurement], "int | None"]


class ServoCore(Progress):
    """What a blind controller holds in either timing: its measurement and actuation
    functions, actuators, settings, layout of omega, step limits, the estimate, the noise and
    weighting, and the servoed axes and rows."""

    # a calibration move whose effect is under NOISE_MARGIN times the noise is made again,
    # twice as large and the other way (:func:`uvs.servo.sweep.calibrate`)
    redo_in_noise = True
    # servo.damping: auto here: what measured best look-then-move (docs/noise.md)
    AUTO_DAMPING = "measured"
    # servo.settle_moves unset here: 16 (fig3a at 2 px, 200 starts: 94 -> 98% affine, 92 -> 96%
    # projective against 8, docs/noise.md)
    AUTO_SETTLE_MOVES = 16
    # settling: how many times a fresh sweep replaces an estimate whose step sent the averaged
    # |omega| away (uvs.servo.settle); none here, where the stall rule ends such a settle
    SETTLE_RESWEEPS = 0

    def __init__(self, measure: Callable[[], Measurement],
                 actuate: Callable[[np.ndarray], object],
                 actuators: Actuators, config: ServoConfig,
                 layout: FeatureLayout | None = None):
        super().__init__()
        self._measure, self._actuate = measure, actuate
        self.actuators, self.config = actuators, config
        self.layout = layout  # None: the affine layout of the first measurement
        self.limits = StepLimits(actuators, config.steps)
        self.perturbation = self.limits.perturbation
        self.fixation_axes: tuple[int, ...] = ()
        self.axes = tuple(range(actuators.count))  # the servoed actuators
        self.rows = np.zeros(0, int)  # the servoed rows of omega
        self.last_frames = 1  # frames averaged in :attr:`last`
        self.jacobian: np.ndarray | None = None
        # the target's own motion term of omega per unit of :meth:`clock`, where the method
        # estimates it (broyden with target_motion: estimate): deliberate moves' columns are
        # taken net of it
        self.drift: np.ndarray | None = None
        self.omega0 = 1.0
        self.noise = np.zeros(0)
        self.noise_norm = 0.0
        # weighting by noise: every measurement's omega times these once the noise is
        # measured, so that every step, norm and update sees the weighted rows; None: as
        # measured. Records carry omega and the Jacobian as measured.
        self.weights: np.ndarray | None = None
        self.tolerance = config.stopping.tolerance
        self.settling = False

    @property
    def step_limit(self) -> np.ndarray:
        return self.limits.current

    # -- the protocol: how this timing moves and measures ------------------------------------
    def displace(self, command: np.ndarray, kind: str, axis: int | None = None,
                 update: Update | None = None, frames: int = 1, note: str = "") -> MoveGen:
        """Move by ``command`` from rest to rest, measure there (the mean of ``frames`` frames
        at rest), let ``update`` refine the estimate from that measurement; yields the records
        the motion makes, returns the measurement."""
        raise NotImplementedError

    def at_rest(self, frames: int) -> MoveGen:
        """The mean of ``frames`` frames where the robot is (it comes to rest first)."""
        raise NotImplementedError

    def clock(self) -> float:
        """The time now, in the unit of :attr:`drift`."""
        raise NotImplementedError

    # -- the noise at the start ------------------------------------------------------------
    def take_noise(self, floor: noise.NoiseFloor, weights: np.ndarray | None) -> None:
        """The noise floor measured at the start (:func:`uvs.servo.noise.noise_start`): with
        ``weights``, every measurement from here on weighted; :attr:`tolerance` the larger of
        the spec's and twice the noise norm, so that a noisy run can end at its floor."""
        if weights is not None:
            measured, self.weights = self._measure, weights
            self._measure = lambda: noise.weighted(measured(), weights)
            self.last = noise.weighted(self.last, weights)
        self.noise, self.noise_norm = floor.per_entry, floor.norm
        self.tolerance = max(self.config.stopping.tolerance, 2.0 * self.noise_norm)

    def precise_frames(self) -> int:
        """Frames to average for a precise measurement at rest (:func:`noise.precise_frames`)."""
        return noise.precise_frames(self.noise_norm, self.config.stopping.tolerance,
                                    self.config.noise.frames)

    def sweep_frames(self, scale: float) -> int:
        """Frames to average at rest around a calibration sweep's moves of ``scale`` times the
        perturbation sizes: a precise measurement's here."""
        return self.precise_frames()

    def damping_mode(self) -> str:
        """``servo.damping`` in force: ``auto`` is this timing's :attr:`AUTO_DAMPING`."""
        mode = self.config.noise.damping
        return self.AUTO_DAMPING if mode == "auto" else mode

    def settle_moves(self) -> int:
        """``servo.settle_moves`` in force: unset, this timing's :attr:`AUTO_SETTLE_MOVES`."""
        moves = self.config.noise.settle_moves
        return self.AUTO_SETTLE_MOVES if moves is None else moves

    def damping(self) -> float:
        """The noise that damps a step (``servo.damping``): one frame's (``frame``), or that of
        :attr:`last`, its frames averaged (``measured``)."""
        return self.floor() if self.damping_mode() == "measured" else self.noise_norm

    def floor(self) -> float:
        """The measurement noise in |omega| of :attr:`last` (its frames averaged)."""
        return self.noise_norm / float(np.sqrt(self.last_frames))

    # -- steps -------------------------------------------------------------------------------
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
        self.limits.adapt(axis, norm(column[self.rows]))

    def solve(self, jac: np.ndarray, damping: float | None = None,
              shrink: bool = False) -> np.ndarray:
        """``-pinv(L) omega`` on the servoed rows, damped by ``damping`` (default: with
        ``damping: frame`` the single-frame measured noise, with ``measured`` the noise of
        :attr:`last`, its frames averaged) or with ``shrink`` shrunk by each direction's
        signal-to-noise ratio (:func:`uvs.servo.noise.solve`)."""
        scale = self.perturbation[list(self.axes)]
        if damping is None:
            damping = self.damping()
        return noise.solve(jac[self.rows], self.last.omega[self.rows], scale, damping, shrink)

    # -- what only look-then-move does (ServoLoop overrides these) ----------------------------
    def deliberate(self, axis: int, delta: float, column: np.ndarray | None) -> float:
        """A deliberate move of ``axis`` by ``delta``, kept in view where the view is kept."""
        return delta

    def in_view(self, command: np.ndarray, jac: np.ndarray | None,
                fixing: np.ndarray | None = None) -> np.ndarray:
        """``command`` kept in view where the view is kept (unchanged: the same array)."""
        return command

    def note_estimate(self) -> None:
        """A fresh estimate was made (where the view is kept, its staleness starts here)."""

    def end_cycle(self) -> None:
        """The end of a cycle of the method (where the stall rule applies, it is checked)."""

    # -- records -----------------------------------------------------------------------------
    def record(self, command: np.ndarray, kind: str, axis: int | None, omega: np.ndarray,
               updated: int | None, note: str, frames: int = 1,
               step_limit: np.ndarray | None = None, time: float | None = None) -> Move:
        """The record of a motion: omega and the estimate as measured (the weighting taken
        back off), with what the controller measured."""
        jac = None if self.jacobian is None else self.jacobian.copy()
        omega, jac = noise.unweighted(omega, jac, self.weights)
        axes = self.axes if jac is not None else ()
        return Move(move=self.moves, kind=kind, command=command.copy(), omega=omega.copy(),
                    step_limit=(self.step_limit if step_limit is None else step_limit).copy(),
                    axis=axis, jacobian=jac, jacobian_axes=axes, updated_column=updated,
                    note=note, frames=frames, time=time, measurement=self.last)
