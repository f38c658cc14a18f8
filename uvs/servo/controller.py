"""The servo controller: measure, command, record. Blind by construction.

A :class:`Controller` is built from a measurement function (returns a
:class:`~uvs.records.Measurement`), an actuation function (takes an actuator command), the
robot's actuator description and the servo settings. Nothing else reaches it: no pose, depth,
landmark geometry or kinematics. The estimators in :mod:`uvs.servo.estimators` drive it.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Iterator

import numpy as np

from uvs.records import Actuators, Measurement, Move, Outcome
from uvs.servo.config import ServoConfig

MoveGen = Generator[Move, None, Measurement]
NOISE_MARGIN = 10.0  # a deliberate move's effect should be this many times the noise
SETTLE_GAIN = 2.0  # settle gains min(1, SETTLE_GAIN / (k + 2)): Robbins-Monro
INITIAL_SPEED = 0.25  # initial speed along the optical axis, as a fraction of its step limit


class Stop(Exception):
    """Ends a run: raised inside the move machinery, caught by :meth:`Controller.run`."""

    def __init__(self, status: str, reason: str):
        super().__init__(reason)
        self.status, self.reason = status, reason


class Settle(Exception):
    """|omega| reached the noise floor: average the remaining error out (Controller.settle)."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


class Controller:
    """Runs one servo method to the end, yielding a :class:`~uvs.records.Move` per motion."""

    def __init__(self, measure: Callable[[], Measurement],
                 actuate: Callable[[np.ndarray], object],
                 actuators: Actuators, config: ServoConfig,
                 calibrated_camera: tuple[float, float, float] | None = None):
        # calibrated_camera (focal length, cx, cy in px) is read only by the calibrated
        # fixation mode ('computed'); the uncalibrated methods never see it.
        self._measure, self._actuate = measure, actuate
        self.actuators, self.config = actuators, config
        self.calibrated_camera = calibrated_camera
        kinds = np.array([k == "translation" for k in actuators.kinds])
        self.perturbation = np.where(kinds, config.perturbation_translation,
                                     config.perturbation_rotation)
        self.base_limit = np.where(kinds, config.step_translation, config.step_rotation)
        self.step_limit = self.base_limit.copy()
        fix = actuators.fixation_axes if config.fixation else None
        if config.fixation and fix is None:
            raise ValueError("fixation requested but the robot names no fixation axes")
        # Two fixation axes are used as given; with more candidates the best-conditioned pair
        # is chosen from measured image motion at the start (choose_fixation_axes).
        self.fixation_candidates: tuple[int, ...] = tuple(fix) if fix else ()
        self.fixation_axes: tuple[int, ...] = self.fixation_candidates[:2]
        self.axes = tuple(j for j in range(actuators.count) if j not in self.fixation_axes)
        self.moves = 0
        self.jacobian: np.ndarray | None = None
        self.fixation_jacobian: np.ndarray | None = None  # (2, 2) fixation point per axis
        self.fixation_columns: np.ndarray | None = None  # (6n, 2) omega per fixation axis
        self.initial_velocity = np.zeros(actuators.count)
        self.outcome: Outcome | None = None
        self.last = Measurement(omega=np.zeros(0))
        self.omega0 = 1.0
        self._best = np.inf
        self._stalled = 0
        self._lost = 0
        self.noise = np.zeros(0)
        self.noise_norm = 0.0
        self.tolerance = config.tolerance
        self._settling = False
        self.recovered = False  # the last move lost a landmark and was undone

    # -- running -------------------------------------------------------------------------
    def run(self) -> Iterator[Move]:
        """Yield every move until the run ends; then :attr:`outcome` says how.

        The first record (move 0, kind ``start``) is the initial measurement, before any motion.
        """
        from uvs.servo.estimators import STRATEGIES

        try:
            first = self._measure()
            if not first:
                raise Stop("lost", f"before the first move: {first.reason}")
            self.last = first
            self._estimate_noise(first)
            self.omega0 = max(self.norm(), 1e-12)
            n = first.omega.size
            self.rows = np.array([i for i in range(n)
                                  if not (self.fixation_axes and i % 6 in (4, 5))])
            yield self._record(np.zeros(self.actuators.count), "start", None, first.omega,
                               None, "")
            if len(self.fixation_candidates) > 2:
                yield from self.choose_fixation_axes()
            if self.norm() < self.tolerance:
                raise Stop("converged", "already at the target appearance")
            yield from self.fixate()
            if self.config.method == "perturbation":
                yield from self.initial_motion()
            try:
                yield from STRATEGIES[self.config.method](self)
            except Settle as settle:
                yield from self.settle(settle.reason)
        except Stop as stop:
            self.outcome = Outcome(stop.status, stop.reason, self.moves, self.norm())

    def norm(self) -> float:
        return float(np.linalg.norm(self.last.omega))

    def move(self, command: np.ndarray, kind: str, axis: int | None = None,
             update: Callable[[Measurement], int | None] | None = None,
             note: str = "") -> MoveGen:
        """Command one motion, measure, let ``update`` refine the estimate, yield the record.

        ``update`` returns the actuator whose Jacobian column it changed (-1 for all), or None.
        """
        cfg = self.config
        if self.moves >= cfg.max_moves:
            raise Stop("max_moves", f"move budget of {cfg.max_moves} spent at |omega| = "
                       f"{self.norm():.3g}")
        command = np.asarray(command, float)
        self._actuate(command)
        self.moves += 1
        meas = self._measure()
        self.recovered = False
        if not meas:
            nan = np.full_like(self.last.omega, np.nan)
            yield self._record(command, kind, axis, nan, None, meas.reason)
            self._lost += 1
            if self._lost > cfg.lost_grace or self.moves >= cfg.max_moves:
                raise Stop("lost", f"move {self.moves}: {meas.reason}")
            # within the grace: undo the move and carry on from where the landmarks were seen
            self._actuate(-command)
            self.moves += 1
            back = self._measure()
            yield self._record(-command, "recover", axis, back.omega if back else nan, None,
                               f"undo: {meas.reason}")
            if not back:
                raise Stop("lost", f"move {self.moves}: {back.reason} (undo failed)")
            self.last, self.recovered = back, True
            return back
        self._lost = 0
        if not np.all(np.isfinite(meas.omega)):
            yield self._record(command, kind, axis, meas.omega, None, "omega not finite")
            raise Stop("diverged", f"move {self.moves}: omega is not finite")
        updated = update(meas) if update is not None else None
        self.last = meas
        yield self._record(command, kind, axis, meas.omega, updated, note)
        norm = self.norm()
        if norm < self.tolerance and self.noise_norm > 0 and not self._settling \
                and self.config.settle_moves > 0 and self.jacobian is not None:
            raise Settle(f"|omega| = {norm:.3g} < tolerance {self.tolerance:.3g} (the measured "
                         f"noise floor)")
        if norm < self.tolerance and not self._settling:
            raise Stop("converged", f"|omega| = {norm:.3g} < tolerance {self.tolerance:.3g}"
                       + (" (the measured noise floor)" if self.tolerance > cfg.tolerance else ""))
        if norm > cfg.divergence_factor * self.omega0:
            raise Stop("diverged", f"move {self.moves}: |omega| = {norm:.3g} exceeds "
                       f"{cfg.divergence_factor:g} x its initial {self.omega0:.3g}")
        return meas

    def _record(self, command, kind, axis, omega, updated, note) -> Move:
        jac = None if self.jacobian is None else self.jacobian.copy()
        axes = self.axes if jac is not None else ()
        return Move(move=self.moves, kind=kind, command=command.copy(), omega=omega.copy(),
                    step_limit=self.step_limit.copy(), axis=axis, jacobian=jac,
                    jacobian_axes=axes, updated_column=updated, note=note)

    @property
    def gain(self) -> float:
        """Broyden's step gain: the configured one, else 0.8 noise-free (median path ratio
        1.17 -> 1.12 over 200 fig3a starts, same moves) and 1.0 with measured noise (with
        contours at 0.5 px: 88% / 98% success on fig3a / fig3b against 82% / 88% at 0.8)."""
        if self.config.gain is not None:
            return self.config.gain
        return 1.0 if self.noise_norm > 0 else 0.8

    @property
    def stalled_cycles(self) -> int:
        """Cycles since the last new best |omega|."""
        return self._stalled

    def end_cycle(self) -> None:
        """Divergence check at the end of each cycle of the method."""
        norm = self.norm()
        if norm < self._best * (1.0 - 1e-3):
            self._best, self._stalled = norm, 0
            return
        self._stalled += 1
        if self._stalled >= self.config.divergence_cycles:
            raise Stop("diverged", f"no improvement on the best |omega| = {self._best:.3g} for "
                       f"{self._stalled} cycles (now {norm:.3g})")

    # -- shared pieces of the methods ----------------------------------------------------
    def command(self, values: np.ndarray, axes: tuple[int, ...] | None = None) -> np.ndarray:
        """Full actuator command with ``values`` on ``axes`` (default: the servoed axes)."""
        out = np.zeros(self.actuators.count)
        out[list(self.axes if axes is None else axes)] = values
        return out

    def limit(self, step: np.ndarray, axes: tuple[int, ...] | None = None) -> np.ndarray:
        """Scale a step uniformly so that no axis exceeds its step limit (keeps its direction)."""
        lim = self.step_limit[list(self.axes if axes is None else axes)]
        ratio = float(np.max(np.abs(step) / lim)) if step.size else 0.0
        return step / ratio if ratio > 1.0 else step

    def error_scale(self) -> float:
        """Fraction by which perturbations shrink: the remaining error, within limits."""
        return float(np.clip(self.norm() / self.omega0, self.config.min_perturbation, 1.0))

    def perturbation_size(self, axis: int, column: np.ndarray | None = None,
                          fraction: float = 0.3) -> float:
        """Size of a deliberate move along ``axis`` that follows the remaining error.

        With a column estimate, the move whose predicted appearance change is ``fraction`` of
        the current |omega|; without one, the spec's size scaled by the remaining error; always
        between ``min_perturbation`` times the spec's size and the spec's size.
        """
        size = self.perturbation[axis] * self.error_scale()
        if column is not None:
            gain = float(np.linalg.norm(column[self.rows]))
            if gain > 0:
                size = min(self.perturbation[axis], fraction * self.norm() / gain)
        # never below min_perturbation x the spec's size, nor (with an estimate) below the move
        # whose effect is NOISE_MARGIN times the measured noise: noise would swamp it
        floor = self.config.min_perturbation * self.perturbation[axis]
        if column is not None and self.noise_norm > 0:
            gain = float(np.linalg.norm(column[self.rows]))
            if gain > 0:
                floor = max(floor, NOISE_MARGIN * self.noise_norm / gain)
        return min(max(size, floor), self.perturbation[axis])

    def adapt(self, axis: int, column: np.ndarray) -> None:
        """Adaptive step limits: slow an axis whose motion changes the appearance a lot."""
        cfg = self.config
        if not cfg.adaptive:
            return
        change = float(np.linalg.norm(column[self.rows])) * self.step_limit[axis]
        if change > cfg.change_high:
            self.step_limit[axis] *= cfg.shrink
        elif change < cfg.change_low:
            self.step_limit[axis] *= cfg.grow
        lo, hi = self.base_limit[axis] / cfg.limit_range, self.base_limit[axis] * cfg.limit_range
        self.step_limit[axis] = float(np.clip(self.step_limit[axis], lo, hi))

    def calibrate(self, sign: float = 1.0, scale: float = 1.0) -> Generator[Move, None, np.ndarray]:
        """Deliberate moves along each servoed axis in turn; returns the (6n, k) Jacobian.

        Moves are chained (each column from consecutive measurements); ``sign`` alternates
        between calls so that the calibration moves do not add up to a drift. Where the change
        a move caused is under NOISE_MARGIN times the measured noise, the axis moves back by
        twice as much (up to its step limit), past where it started, and the column is taken
        from that larger move: a column below the noise is noise, and alternating signs keep
        the camera within a third of the last move of its start.
        """
        n = self.last.omega.size
        jac = np.zeros((n, len(self.axes))) if self.jacobian is None else self.jacobian.copy()
        self.jacobian = jac
        for col, j in enumerate(self.axes):
            delta = sign * self.perturbation[j] * scale
            total = 0.0
            while True:
                before = self.last.omega
                total += delta

                def update(meas: Measurement, col=col, j=j, delta=delta, before=before) -> int:
                    jac[:, col] = (meas.omega - before) / delta
                    return j

                cmd = np.zeros(self.actuators.count)
                cmd[j] = delta
                yield from self.move(cmd, "calibration", axis=j, update=update)
                effect = float(np.linalg.norm((self.last.omega - before)[self.rows]))
                if effect >= NOISE_MARGIN * self.noise_norm \
                        or abs(total - 2 * delta) > self.step_limit[j]:
                    break
                delta *= -2.0  # back past the start: the excursion stays a third of the move
            self.adapt(j, jac[:, col])
        return jac

    def solve(self, jac: np.ndarray) -> np.ndarray:
        """Least-squares move that nulls omega: ``-pinv(L) omega`` on the servoed rows.

        With measurement noise, damped (Tikhonov) in axis units normalised by the perturbation
        sizes, with damping equal to the noise in |omega|: directions whose effect is lost in
        the noise are not chased, where a plain pseudo-inverse amplifies the noise into large
        moves. Noise-free this is exactly ``-pinv(L) omega``.
        """
        rows = self.rows
        if self.noise_norm <= 0:
            return -np.linalg.pinv(jac[rows]) @ self.last.omega[rows]
        scale = self.perturbation[list(self.axes)]
        u, sv, vt = np.linalg.svd(jac[rows] * scale, full_matrices=False)
        gain = sv / (sv ** 2 + self.noise_norm ** 2)
        return -scale * (vt.T @ (gain * (u.T @ self.last.omega[rows])))

    def settle(self, reason: str) -> Iterator[Move]:
        """At the noise floor: a fresh calibration sweep, then ``settle_moves`` steps of gain
        min(1, SETTLE_GAIN / (k + 2)) with it: stochastic approximation, so the camera ends at
        the average of the noisy corrections (pose noise down by about sqrt(k)) instead of at
        one noisy sample."""
        self._settling = True
        assert self.jacobian is not None
        # a fresh, noise-robust estimate first: the one that brought the camera here was
        # built from noisy steps (measured: broyden with contours at 0.5 px, 100 starts,
        # fig3a 97% -> 100%, fig3b 89% -> 97%)
        jac = (yield from self.calibrate(1.0)).copy()
        for k in range(self.config.settle_moves):
            yield from self.fixate()
            rows = self.rows
            step = -np.linalg.pinv(jac[rows]) @ self.last.omega[rows]  # undamped: averaged
            step = self.limit(step * min(1.0, SETTLE_GAIN / (k + 2.0)))
            yield from self.move(self.command(step), "step", note="settle")
        raise Stop("converged", f"{reason}; then {self.config.settle_moves} averaging moves")

    def _estimate_noise(self, first: Measurement) -> None:
        """Measurement noise from repeated measurements at rest (no move is made).

        Sets :attr:`noise` (per entry of omega), :attr:`noise_norm` (its 2-norm: the |omega| to
        expect at the target) and :attr:`tolerance`, the larger of the spec's tolerance and
        twice the noise norm, so that a noisy run can end converged at its noise floor.
        """
        samples = [first.omega]
        for _ in range(max(self.config.noise_samples - 1, 0)):
            again = self._measure()
            if again and again.omega.shape == first.omega.shape:
                samples.append(again.omega)
        self.noise = np.std(samples, axis=0, ddof=1) if len(samples) > 1 \
            else np.zeros_like(first.omega)
        self.noise_norm = float(np.linalg.norm(self.noise))
        if self.noise_norm < 1e-3 * self.config.tolerance:  # rounding, not noise
            self.noise, self.noise_norm = np.zeros_like(self.noise), 0.0
        self.tolerance = max(self.config.tolerance, 2.0 * self.noise_norm)

    def initial_motion(self) -> Iterator[Move]:
        """One move along the optical axis, towards the landmarks if they look too small.

        This sets the initial speed of the perturbation method's continuous trajectory; the
        calibration and broyden methods compute each step whole and have no initial speed.
        """
        opt = self.actuators.optical_axis
        if self.config.initial_motion != "optical_axis" or opt is None or opt not in self.axes:
            return
        div = float(np.mean(self.last.omega[0::6]))
        if abs(div) < self.config.tolerance:
            return
        self.initial_velocity[opt] = -np.sign(div) * self.step_limit[opt] * INITIAL_SPEED
        yield from self.move(self.initial_velocity.copy(), "initial", axis=opt,
                             note=f"div = {div:.3g}")

    # -- fixation ------------------------------------------------------------------------
    def fixation_error(self) -> np.ndarray:
        """(2,) mean landmark centroid displacement over the image width, from omega."""
        om = self.last.omega
        return np.array([om[4::6].mean(), om[5::6].mean()])

    def fixate(self) -> Iterator[Move]:
        """Rotate on the fixation axes until the fixation point sits at its target position."""
        cfg = self.config
        if not self.fixation_axes:
            return
        fa = self.fixation_axes
        for _ in range(cfg.fixation_iterations):
            err = self.fixation_error()
            # the tolerance tightens as the rest of omega settles, so the run can converge
            rest = float(np.linalg.norm(self.last.omega[self.rows]))
            if np.linalg.norm(err) < min(cfg.fixation_tolerance, max(rest, cfg.tolerance / 4)):
                return
            if cfg.fixation_mode == "computed":
                step = self._computed_fixation()
            else:
                if self.fixation_jacobian is None or abs(np.linalg.det(
                        self.fixation_jacobian)) < 1e-12:
                    yield from self._measure_fixation_jacobian()
                    err = self.fixation_error()
                assert self.fixation_jacobian is not None
                step = -np.linalg.solve(self.fixation_jacobian, err)
            step = self.limit(step, fa)
            before = err
            omega_before = self.last.omega
            g, cols = self.fixation_jacobian, self.fixation_columns

            def update(meas: Measurement, step=step, before=before, g=g, cols=cols,
                       omega_before=omega_before) -> None:
                if g is None:
                    return None
                om = meas.omega
                change = np.array([om[4::6].mean(), om[5::6].mean()]) - before
                g += np.outer(change - g @ step, step) / float(step @ step)
                if cols is not None:
                    full = om - omega_before
                    cols += np.outer(full - cols @ step, step) / float(step @ step)
                return None

            yield from self.move(self.command(step, fa), "fixation", update=update)

    def choose_fixation_axes(self) -> Iterator[Move]:
        """Measure the fixation point's image motion for each candidate axis (one small move
        each) and fixate with the pair whose 2 x 2 motion is best conditioned; the others are
        servoed. On an arm this is robot-independent: whichever two joints move the image
        point along independent directions from this pose."""
        cols, full = {}, {}
        for j in self.fixation_candidates:
            before, omega_before = self.fixation_error(), self.last.omega
            cmd = np.zeros(self.actuators.count)
            cmd[j] = self.perturbation[j]
            yield from self.move(cmd, "fixation", axis=j, note="choosing fixation axes")
            cols[j] = (self.fixation_error() - before) / self.perturbation[j]
            full[j] = (self.last.omega - omega_before) / self.perturbation[j]
        best, pair = -1.0, self.fixation_candidates[:2]
        for i, a in enumerate(self.fixation_candidates):
            for b in self.fixation_candidates[i + 1:]:
                g = np.column_stack([cols[a], cols[b]]) * self.perturbation[[a, b]]
                sv = np.linalg.svd(g, compute_uv=False)
                if sv[-1] > best:
                    best, pair = float(sv[-1]), (a, b)
        self.fixation_axes = pair
        self.fixation_jacobian = np.column_stack([cols[pair[0]], cols[pair[1]]])
        self.fixation_columns = np.column_stack([full[pair[0]], full[pair[1]]])
        self.axes = tuple(j for j in range(self.actuators.count) if j not in pair)

    def _measure_fixation_jacobian(self) -> Iterator[Move]:
        g = np.zeros((2, 2))
        full = np.zeros((self.last.omega.size, 2))
        for col, j in enumerate(self.fixation_axes):
            delta = self.perturbation[j]
            before, omega_before = self.fixation_error(), self.last.omega
            cmd = np.zeros(self.actuators.count)
            cmd[j] = delta
            yield from self.move(cmd, "fixation", axis=j)
            g[:, col] = (self.fixation_error() - before) / delta
            full[:, col] = (self.last.omega - omega_before) / delta
        self.fixation_jacobian = g
        self.fixation_columns = full

    def step_command(self, step: np.ndarray, jac: np.ndarray,
                     shorten: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Full command for a servo step, with fixation folded in: the fixation axes also move
        to cancel the image motion of the fixation point that the step is predicted to cause
        (from the tx, ty rows of ``jac``), so the landmarks stay in view during big steps.
        Where the fixation axes cannot keep up within their limits the whole move is shortened
        (``shorten``) or the fixation part clipped. Returns the command and the (2,) fixation
        part (zeros without fixation)."""
        cmd = self.command(step)
        if not self.fixation_axes or self.fixation_jacobian is None \
                or self.config.fixation_mode != "measured":
            return cmd, np.zeros(2)
        shift = np.array([jac[4::6].mean(axis=0) @ step, jac[5::6].mean(axis=0) @ step])
        try:
            turn = -np.linalg.solve(self.fixation_jacobian, self.fixation_error() + shift)
        except np.linalg.LinAlgError:
            return cmd, np.zeros(2)
        ratio = float(np.max(np.abs(turn) / self.step_limit[list(self.fixation_axes)]))
        if ratio > 1.0 and shorten:  # fixation could not keep up: shorten the whole move
            cmd, turn = cmd / ratio, turn / ratio
        elif ratio > 1.0:
            turn = turn / ratio
        cmd[list(self.fixation_axes)] = turn
        return cmd, turn

    def _computed_fixation(self) -> np.ndarray:
        """The paper's calibrated fixation: rotation angles from the focal length (free flyer)."""
        if self.calibrated_camera is None:
            raise Stop("lost", "computed fixation needs the focal length (calibrated mode)")
        f, cx, cy = self.calibrated_camera
        pp = np.array([cx, cy])
        cur, tgt = self.last.fixation_point - pp, self.last.fixation_target - pp
        ry = np.degrees(np.arctan2(cur[0], f) - np.arctan2(tgt[0], f))
        rx = -np.degrees(np.arctan2(cur[1], f) - np.arctan2(tgt[1], f))
        return np.array([rx, ry])
