"""Servoing in time: a velocity command per camera frame (``servo.timing: {mode: continuous}``).

Each frame the controller gets the image exposed ``latency`` frames ago and sends the
velocity for the next frame period. It knows what a real controller knows of itself: the frame
rate, the latency and exposure of its camera (each frame's timestamp), and the velocity and
acceleration limits it is configured with, within which it shapes its own commands; so it knows
the motion it made between any two exposures. From that:

- the Jacobian starts from deliberate velocity pulses, one per axis (the calibration sweep in
  time): each moves its axis by the perturbation size and comes to rest, and the column is the
  change of omega between the frames exposed before and after, over the motion made;
- Broyden's secant update then runs over frame-to-frame changes of omega against the motion
  made between the two exposures, with the target's own motion term per second (``servo.
  target_motion: estimate``) estimated beside it, as :mod:`uvs.servo.methods.broyden` does per
  move;
- with ``latency_compensation: on`` the present omega is predicted from the late frame and the
  motion made since its exposure, through the estimate;
- the velocity is ``-gain pinv(L) omega`` (plus ``-pinv(L) b`` following the target), limited
  by the step limits per frame period and the robot's velocity and acceleration limits;
- with measured noise (and no target motion estimated) the noisy rules of
  :meth:`ContinuousController._noisy`: sized full-size sweeps made again a step's worth apart
  until the floor, the secant window held open until its motion stands out of the noise, and
  the correction shrunk per direction by its signal-to-noise ratio.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Iterator

import numpy as np

from uvs.layout import FeatureLayout
from uvs.ramp import ramp_displacement, ramp_end
from uvs.records import Actuators, Measurement, Move
from uvs.servo import noise
from uvs.servo.averaging import mean_at_rest
from uvs.servo.config import ServoConfig
from uvs.servo.core import MoveGen, ServoCore, Update
from uvs.servo.estimate import Secant
from uvs.servo.fixation import Fixation
from uvs.servo.limits import error_scale
from uvs.servo.settle import settle
from uvs.servo.stopping import Stop
from uvs.servo.sweep import calibrate

GAIN = 2.0  # per second: the error's correction, -GAIN pinv(L) omega (times servo.gain)
FIXATION_GAIN = 4.0  # per second: the fixation error's decay, with servo.fixation
# The secant update waits until the motion since its last update is this long (in
# perturbation sizes; one frame's motion is a few hundredths), or, tracking a moving target,
# WINDOW seconds have passed: a frame's own change is mostly what the estimate got wrong
# elsewhere, and over a longer baseline it says more.
SECANT_UNIT = 0.25
WINDOW = 0.5
# With measured noise (and, for broyden, no target motion estimated): the rules of the noisy
# sweeps (ContinuousController._noisy). A sweep made with an estimate in hand averages this
# many frames in each mean, and each of its pulses is sized by its column (deliberate).
SWEEP_FRAMES = 16  # (on 12 calibration starts at 0.5 / 1 px: 8 frames 83 / 67%, 16 100 / 83%,
# 32 92 / 58%, before the shrunk correction)
SHARE = 0.5  # a fresh sweep once |omega| is down to this share of the last sweep's


class Motion:
    """The controller's own velocities, one linear ramp per frame period
    (:mod:`uvs.ramp`, the law the robot follows): what it commanded within its limits,
    hence the motion it made between any two times."""

    def __init__(self, count: int, period: float, max_velocity: np.ndarray,
                 max_acceleration: np.ndarray):
        self.period, self.vmax, self.amax = period, max_velocity, max_acceleration
        self.velocity = np.zeros(count)
        self.ramps: list[tuple[np.ndarray, np.ndarray]] = []  # (start, end) velocity per period

    def shape(self, wanted: np.ndarray) -> np.ndarray:
        """The velocity at the end of the next period: ``wanted`` within the velocity limits,
        reached as far as the acceleration limits allow."""
        return ramp_end(self.velocity, wanted, self.vmax, self.amax, self.period)

    def commit(self, end: np.ndarray) -> np.ndarray:
        """Record the next period's ramp to ``end``; its displacement."""
        start, self.velocity = self.velocity, end
        self.ramps.append((start, end))
        return 0.5 * (start + end) * self.period

    def between(self, t0: float, t1: float) -> np.ndarray:
        """The displacement made from time ``t0`` to ``t1`` (seconds from the first period's
        start; before it the robot was at rest)."""
        out = np.zeros_like(self.velocity)
        p = self.period
        first, last = max(int(np.floor(t0 / p)), 0), min(int(np.ceil(t1 / p)), len(self.ramps))
        for k in range(first, last):
            a, b = max(t0, k * p) - k * p, min(t1, (k + 1) * p) - k * p
            if b <= a:
                continue
            out += ramp_displacement(*self.ramps[k], a, b, p)
        return out


def pulse(goal: float, acceleration: float, velocity: float, period: float) -> list[float]:
    """End velocities, one per frame period, of a move by ``goal`` that starts and ends at rest
    within the limits: a ramp up over ``n`` periods, ``h`` periods at the peak, a ramp down
    (displacement ``peak * period * (n + h)``)."""
    n = 1 if not np.isfinite(acceleration) else \
        max(int(np.ceil(np.sqrt(goal / (acceleration * period ** 2)))), 1)
    h = 0
    if goal / (n * period) > velocity:
        n = 1 if not np.isfinite(acceleration) else \
            max(int(np.ceil(velocity / (acceleration * period))), 1)
        h = max(int(np.ceil(goal / (velocity * period) - n)), 0)
    peak = goal / ((n + h) * period)
    return [peak * i / n for i in range(1, n + 1)] + [peak] * h + \
        [peak * (n - i) / n for i in range(1, n + 1)]


class ContinuousController(ServoCore):
    """Runs broyden in time, yielding a :class:`~uvs.records.Move` per frame (kind
    ``calibration`` while sweeping, ``frame`` after, ``rest`` at rest: the noise samples at the
    start, coming to rest, averaging). It stands on the servo core (:mod:`uvs.servo.core`): a
    displacement is a velocity profile from rest to rest, a mean at rest is of frames exposed at
    rest; it keeps only its per-frame law and its secant window."""

    # servo.damping: auto in time: one frame's noise (measured did worse at 1 px, docs/noise.md)
    AUTO_DAMPING = "frame"
    # servo.settle_moves unset in time: 8 (16 gave broyden the same 96% at 1 px on 50
    # fig3a-continuous starts for 2,676 frames against 2,128, its p90 at the frame budget)
    AUTO_SETTLE_MOVES = 8
    # settling in time has no stall rule: an estimate whose step sent the averaged |omega|
    # away is replaced by a fresh sweep, twice at most (the perturbation method at 1 px on
    # fig3a-continuous: its settle steps walked runs off to the frame budget)
    SETTLE_RESWEEPS = 2

    # its sweeps average as many frames as make each column's change stand NOISE_MARGIN times
    # out of the noise of the means (sweep_frames); doubling back besides cost broyden 25%
    # more frames at 0.5 px on 12 fig3a-continuous starts (median 1962 -> 2444), the same
    # success
    redo_in_noise = False
    _kept = False  # the estimate in hand is from a sized sweep: kept near the floor
    _swept: tuple[float, float] = (np.inf, 0.0)  # |omega| and the time after the last sweep

    def __init__(self, measure: Callable[[], Measurement],
                 actuate: Callable[[np.ndarray], object], actuators: Actuators,
                 config: ServoConfig, layout: FeatureLayout | None = None):
        super().__init__(measure, actuate, actuators, config, layout)
        m = actuators.count
        self.period = 1.0 / config.timing.rate
        limits = self.limits  # a look-then-move step's bound, per axis
        # without robot.dynamics the step limits bound a frame period's motion
        timing = config.timing
        vmax = np.asarray(timing.max_velocity, float) if timing.max_velocity else \
            limits.current / self.period
        amax = np.asarray(timing.max_acceleration, float) if timing.max_acceleration else \
            np.full(m, np.inf)
        self.motion = Motion(m, self.period, np.minimum(vmax, limits.current / self.period),
                             amax)
        self.delay = timing.latency * self.period + 0.5 * timing.exposure  # exposure to now
        # frames sent (periods elapsed): in time, a move is a frame; drift is the target's
        # motion term of omega per second
        self.secant = Secant(self.perturbation)  # Broyden's update over the secant's window
        # servo.fixation: the two fixation axes hold the landmarks' centroid (the first two
        # candidates where the robot names more)
        self.fixation_axes: tuple[int, ...] = tuple(actuators.fixation_axes[:2]) \
            if config.fixation and actuators.fixation_axes else ()
        self._anchor: tuple[np.ndarray, float] = (np.zeros(0), 0.0)  # the secant's start

    # -- the clock --------------------------------------------------------------------------
    @property
    def now(self) -> float:
        return self.frames * self.period

    def exposed(self) -> float:
        """When the frame in hand was exposed (its middle), in seconds from the start."""
        return self.now - self.delay

    def _frame(self, wanted: np.ndarray, kind: str, axis: int | None = None,
               note: str = "", learn: bool = False) -> Iterator[Move]:
        """Send the velocity for one frame period, take the next frame, learn from it (with
        ``learn``: the estimate's update, :meth:`_learn`), record it."""
        if self.frames >= self.config.stopping.max_moves:
            raise Stop("max_moves", f"frame budget of {self.config.stopping.max_moves} spent "
                       f"at |omega| = {self.norm():.3g}")
        end = self.motion.shape(wanted)
        displacement = self.motion.commit(end)
        self._actuate(end)
        self.frames += 1
        self.moves += 1
        meas = self._measure()
        if not meas or not np.all(np.isfinite(meas.omega)):
            self.last = meas if meas else Measurement(np.full_like(self.last.omega, np.nan),
                                                      ok=False, reason=meas.reason)
            yield self._record(displacement, kind, axis, meas.reason or "omega not finite",
                               None)
            raise Stop("lost" if not meas else "diverged",
                       f"frame {self.frames}: {meas.reason or 'omega not finite'}", float("nan"))
        self.last, self.last_frames = meas, 1
        self._seen(meas)
        self.seen(self.norm())
        updated = self._learn() if learn else (axis if kind == "calibration" else None)
        yield self._record(displacement, kind, axis, note, updated)

    def _sample(self) -> Generator[Move, None, Measurement]:
        """A frame period held still, its frame a noise sample (a lost frame ends the run)."""
        yield from self._frame(np.zeros(self.actuators.count), "rest",
                               note="noise sample at rest")
        return self.last

    def _seen(self, meas: Measurement) -> None:
        """A frame arrived (the perturbed motion keeps a history of them)."""

    def _record(self, displacement: np.ndarray, kind: str, axis: int | None,
                note: str, updated: int | None) -> Move:
        return self.record(displacement, kind, axis, self.last.omega, updated, note,
                           step_limit=self.motion.vmax * self.period, time=self.now)

    # -- the protocol (uvs.servo.core) in time ------------------------------------------------
    def displace(self, command: np.ndarray, kind: str, axis: int | None = None,
                 update: Update | None = None, frames: int = 1, note: str = "") -> MoveGen:
        """From rest to rest by a velocity profile within the limits (:meth:`_move_by`), then
        the mean of ``frames`` frames exposed at rest."""
        yield from self._move_by(command, kind, note, axis)
        meas = yield from self._rest_mean(frames, kind, axis)
        if update is not None:
            update(meas)
        return meas

    def at_rest(self, frames: int) -> MoveGen:
        return self._rest_mean(frames, "rest", None)

    def clock(self) -> float:
        """When the frame in hand was exposed: the target's motion term is per second."""
        return self.exposed()

    def _rest_mean(self, frames: int, kind: str, axis: int | None) -> MoveGen:
        """Come to rest; the mean (:func:`~uvs.servo.averaging.mean_at_rest`) of the frame
        then in hand, exposed at rest, and ``frames - 1`` more (a lost frame ends the run)."""
        yield from self._halt(axis, kind=kind)
        taken = [self.last]
        for _ in range(frames - 1):
            yield from self._frame(np.zeros(self.actuators.count), kind, axis=axis,
                                   note="averaged at rest")
            taken.append(self.last)
        self.last, self.last_frames = mean_at_rest(taken), len(taken)
        return self.last

    # -- the run ------------------------------------------------------------------------------
    def run(self) -> Iterator[Move]:
        try:
            yield from self._run()
        except Stop as stop:
            self.end(stop.status, stop.reason, stop.norm)
        if self.outcome is None:  # pragma: no cover - every path sets it
            self.end("interrupted", "")

    def _run(self) -> Iterator[Move]:
        cfg = self.config
        m = self.actuators.count
        first = self._measure()
        if not first:
            self.end("lost", f"before the first frame: {first.reason}", float("nan"))
            return
        self.last = first
        if self.layout is None:
            self.layout = FeatureLayout.affine_for(first.omega.size)
        self.rows = np.arange(first.omega.size)  # every row, on every axis
        yield self.record(np.zeros(m), "start", None, first.omega, None, "",
                          step_limit=self.motion.vmax * self.period, time=0.0)
        assert self.layout is not None
        floor, weights = yield from noise.noise_start(
            first, self._sample, cfg.noise.samples, cfg.stopping.tolerance, cfg.noise.weighting,
            self.layout.servoed_rows(cfg.fixation))
        self.take_noise(floor, weights)
        self.omega0 = max(self.norm(), 1e-12)
        if self.norm() < self.tolerance:
            self.best_norm, self.best_move = self.norm(), 0
            self.end("converged", f"the start is already within tolerance: |omega| = "
                     f"{self.norm():.3g}; no motion made")
            return
        estimate = cfg.target_motion == "estimate"
        self.drift = np.zeros(first.omega.size) if estimate else None
        self.secant = Secant(self.perturbation, self.drift)
        yield from self._begin()
        gain = GAIN * (cfg.gain if cfg.gain is not None else 1.0)
        held = 0
        while True:
            before, seen = self.last.omega, self.exposed()
            jac = self.jacobian
            assert jac is not None
            omega = before
            if cfg.timing.latency_compensation:  # where omega is now, not where it was seen
                omega = before + jac @ self.motion.between(seen, self.now) \
                    + (0.0 if self.drift is None else self.drift * (self.now - seen))
            yield from self._frame(self._command(jac, omega, gain), "frame", learn=True)
            if self.norm() < self.tolerance and self.noise_norm > 0 and self.drift is None \
                    and self.settle_moves() > 0:  # as look-then-move: average the rest out
                yield from settle(self, Fixation(()), f"|omega| = {self.norm():.3g} < "
                                  f"tolerance {self.tolerance:.3g} (the measured noise floor)")
            if self.norm() < self.tolerance:
                held += 1
                if held > cfg.timing.latency and self.drift is None:
                    self.end("converged", f"|omega| = {self.norm():.3g} < "
                              f"{self.tolerance:.3g}")
                    return
            else:
                held = 0
            if self.norm() > cfg.stopping.divergence_factor * self.omega0:
                self.end("diverged", f"|omega| = {self.norm():.3g}, over "
                          f"{cfg.stopping.divergence_factor:g} times the start's")
                return
            if self._stale(jac):
                yield from self._begin()

    # -- at the noise floor -------------------------------------------------------------------
    def _halt(self, axis: int | None = None, note: str = "coming to rest",
              kind: str = "rest") -> Iterator[Move]:
        """Come to rest, and wait for a frame exposed at rest."""
        m = self.actuators.count
        while np.any(self.motion.velocity) or \
                np.any(self.motion.between(self.exposed(), self.now)):
            yield from self._frame(np.zeros(m), kind, axis=axis, note=note)

    def _move_by(self, displacement: np.ndarray, kind: str, note: str,
                 axis: int | None = None) -> Iterator[Move]:
        """Move by ``displacement`` from rest (coming to it first) to rest within the
        limits: every axis on the profile of the one whose pulse takes longest, scaled to its
        own displacement."""
        yield from self._halt(axis, kind=kind)
        lengths = [len(pulse(abs(d), a, v, self.period)) if d else 0
                   for d, a, v in zip(displacement, self.motion.amax, self.motion.vmax,
                                      strict=True)]
        ref = int(np.argmax(lengths))
        if not lengths[ref]:
            return
        profile = np.array(pulse(abs(displacement[ref]), self.motion.amax[ref],
                                 self.motion.vmax[ref], self.period))
        unit = profile / (profile.sum() * self.period)  # end velocities of a unit move
        for v in unit:
            yield from self._frame(displacement * v, kind, axis=axis, note=note)
        yield from self._halt(axis, note=note, kind=kind)

    # -- broyden's estimate (a subclass may estimate otherwise) -------------------------------
    def _begin(self) -> Iterator[Move]:
        """The estimate from scratch: the calibration pulses, and the secant's first anchor."""
        if self._noisy():
            yield from self._sweep()
            self.secant.rejected = 0
        else:
            yield from self._pulses()
        self._anchor = (self.last.omega, self.exposed())

    def _command(self, jac: np.ndarray, omega: np.ndarray, gain: float) -> np.ndarray:
        """The velocity wanted for the next frame period."""
        return self._velocity(jac, omega, gain)

    def _learn(self) -> int | None:
        """The estimate's update from the frame in hand: the column updated, -1 for all, None
        for none."""
        return self._secant()

    def _stale(self, jac: np.ndarray) -> bool:
        """Whether to calibrate again: repeated rejected updates, or an ill-conditioned
        estimate."""
        if self._noisy() and self._swept_stale():
            return True
        return self.secant.rejected >= 3 or \
            bool(np.linalg.cond(jac * self.perturbation) > self.config.condition_max)

    # -- with measured noise ------------------------------------------------------------------
    def _noisy(self) -> bool:
        """Whether the noisy rules apply: measured noise, and no target motion estimated (a
        tracking broyden keeps its noise-free sweeps, damped steps and secant window).

        Under them, as the calibration method in time (:mod:`uvs.servo.swept_motion`): a sweep's
        pulses never shrink with the error and, once there is an estimate, are each sized so
        that their change stands NOISE_MARGIN times out of the noise of a column from means of
        :data:`SWEEP_FRAMES` frames (:meth:`deliberate`); a fresh sweep once the motion since
        the last reaches a step limit, or |omega| halves, except within NOISE_MARGIN times the
        noise on an estimate from a sized sweep (:meth:`_swept_stale`); the error's correction
        shrunk per direction by its signal-to-noise ratio rather than damped by the noise
        (:func:`uvs.servo.noise.solve`); and broyden's secant window held open until the
        motion's predicted effect stands NOISE_MARGIN times out of one frame's noise
        (:meth:`_secant`; a shorter one is refused by the update's own noise guard, so that
        in time under noise broyden made almost no updates)."""
        return self.noise_norm > 0 and self.drift is None

    def _sweep(self) -> Iterator[Move]:
        """From rest, a sweep whose estimate :meth:`_swept_stale` judges: under the noisy rules
        full-size pulses, sized where there is an estimate; else shrinking with the error."""
        yield from self._halt(note="coming to rest for a sweep")
        sized = self._sized()
        yield from self._pulses(1.0 if self._noisy() else None)
        self._kept = sized  # an estimate precise enough to keep near the floor
        self._swept = (self.norm(), self.now)

    def _swept_stale(self) -> bool:
        """A step's worth done on the last sweep's estimate: |omega| down to SHARE of what it
        was after it, or a step limit's motion since; never near the floor on a sized one."""
        swept, since = self._swept
        if self._kept and self.norm() <= noise.NOISE_MARGIN * self.noise_norm:
            return False
        moved = np.abs(self.motion.between(since, self.now))
        return self.norm() < SHARE * swept or bool(np.any(moved >= self.step_limit))

    def _sized(self) -> bool:
        """Whether a sweep's pulses are sized by the estimate (the noisy rules, an estimate
        with every column)."""
        return self._noisy() and self.jacobian is not None and \
            bool(np.all(np.any(self.jacobian != 0, axis=0)))

    def deliberate(self, axis: int, delta: float, column: np.ndarray | None) -> float:
        """A sized sweep's pulse of ``axis``: its change NOISE_MARGIN times the noise of a
        column from two means of SWEEP_FRAMES frames, within the perturbation size and half
        the step limit; otherwise ``delta``."""
        if not self._sized() or column is None:
            return delta
        frames = min(SWEEP_FRAMES, self.config.noise.frames)
        wanted = noise.standing_move(self.noise_norm, float(np.linalg.norm(column)),
                                     float(np.sqrt(2.0 / frames)))
        size = max(abs(delta), min(wanted, 0.5 * float(self.step_limit[axis])))
        return float(np.copysign(size, delta))

    def _velocity(self, jac: np.ndarray, omega: np.ndarray, gain: float) -> np.ndarray:
        """``-gain pinv(L) omega``, and ``-pinv(L) b`` following the target; with fixation
        the first two fixation axes hold the landmarks' centroid (its error falls at
        FIXATION_GAIN, through their columns of the estimate, against what the other axes do
        to it) and the others servo the rows but tx, ty."""
        scale, drift, lay = self.perturbation, self.drift, self.layout
        damping = self.damping()  # one frame's noise, but for a mean at rest with measured
        fix = self.fixation_axes
        if not fix or lay is None:
            wanted = gain * noise.solve(jac, omega, scale, damping, self._noisy())
            if drift is not None:
                wanted = wanted + noise.solve(jac, drift, scale, damping)
            return wanted
        axes = np.array([j for j in range(self.actuators.count) if j not in fix], int)
        rows = lay.servoed_rows(True)
        servo = jac[np.ix_(rows, axes)]
        v = gain * noise.solve(servo, omega[rows], scale[axes], damping, self._noisy())
        if drift is not None:
            v = v + noise.solve(servo, drift[rows], scale[axes], damping)
        tx, ty = lay.fixation_rows
        centre = np.vstack([jac[tx].mean(axis=0), jac[ty].mean(axis=0)])  # (2, m)
        error = FIXATION_GAIN * lay.fixation_error(omega) + centre[:, axes] @ v
        if drift is not None:
            error = error + lay.fixation_error(drift)
        out = np.zeros(self.actuators.count)
        out[axes] = v
        out[list(fix)] = noise.solve(centre[:, list(fix)], error, scale[list(fix)],
                                     damping)
        return out

    def _secant(self) -> int | None:
        """Broyden's update over the change from the frame of the last update (the anchor) to
        the one in hand, against the motion made between their exposures (and, for the
        target's own motion, the seconds between them), once that motion or time is long
        enough (SECANT_UNIT, WINDOW)."""
        jac = self.jacobian
        assert jac is not None
        before, seen = self._anchor
        now = self.exposed()
        step = self.motion.between(seen, now)
        scale = self.perturbation
        unit = step / scale
        elapsed = now - seen
        if float(np.linalg.norm(unit)) < SECANT_UNIT and \
                (self.drift is None or elapsed < WINDOW):
            return None
        if self._noisy() and not self.secant.stands_out(jac, step, self.rows, self.noise_norm):
            return None  # the window stays open until the motion stands out of the noise
        self._anchor = (self.last.omega, now)
        return self.secant.update(jac, self.last.omega - before, step, self.rows,
                                  self.noise_norm, elapsed)

    def sweep_frames(self, scale: float) -> int:
        """Frames to average at rest around a sweep's pulses: :data:`SWEEP_FRAMES` for a sized
        sweep; else, with an estimate to say how large each pulse's effect will be, as many as
        bring the noise of a column's change (two means) to 1 / NOISE_MARGIN of the smallest;
        else a precise measurement's."""
        if self._sized():
            return min(SWEEP_FRAMES, self.config.noise.frames)
        frames = self.precise_frames()
        jac = self.jacobian
        if jac is None:
            return frames
        effect = np.linalg.norm(jac, axis=0) * self.perturbation * scale
        if frames <= 1 or not np.all(effect > 0):
            return frames
        wanted = int(np.ceil(2.0 * (noise.NOISE_MARGIN * self.noise_norm / effect.min()) ** 2))
        return int(min(max(wanted, 1), self.config.noise.frames))

    def _pulses(self, scale: float | None = None) -> Iterator[Move]:
        """The calibration sweep (:func:`uvs.servo.sweep.calibrate`, as look-then-move's): each
        axis in turn moved by its perturbation size in a velocity pulse from rest to rest, the
        column omega's change between means at rest over the motion made (net of the
        target's), the frames averaged as :meth:`sweep_frames` says."""
        if self.jacobian is None:
            self.jacobian = np.zeros((self.last.omega.size, self.actuators.count))
        if scale is None:  # shrinking with the error, as the look-then-move sweeps
            scale = error_scale(self.norm(), self.omega0, self.config.steps.min_perturbation)
        # from rest, the frame in hand exposed at rest: the first column's change is measured
        # from it
        yield from self._halt(note="coming to rest for a sweep")
        yield from calibrate(self, 1.0, scale, self.sweep_frames(scale))
