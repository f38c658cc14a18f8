"""The paper's perturbed continuous motion in time (``servo.method: perturbation`` with
``servo.timing: {mode: continuous}``).

The camera moves on its trajectory, ``-gain pinv(L) omega`` over the axes estimated so far,
and each axis in turn gets a perturbation on top of it: a velocity pulse out by the
perturbation size (scaled, as the calibration pulses are, by how far omega has come down) and
one back, within the limits, so that the perturbations add no drift. Once the frames exposed
around a perturbation have arrived, the axis's column is the least-squares fit, over those
frames, of

    omega(t) - L_others q_others(t) = a + b t + c t^2 + L_j q_j(t),

``q`` the motion the controller made up to each frame's exposure. The paper compares a
perturbed move's change with the unperturbed one's; here the unperturbed trajectory is the
quadratic in time, what the other axes' motion does through their estimates is taken off
first, and the perturbation is what does not fit a quadratic: the same separation as the
look-then-move method's interpolation through on-trajectory points
(:mod:`uvs.servo.methods.perturbation`), over every frame of the perturbation instead of three.
No column comes from anything but a perturbation: there is no sweep and no secant update.
With measured noise the perturbations do not shrink as omega comes down: each is sized to stand
out of the noise (:meth:`PerturbedController._noisy_size`). Blind: the controller knows its own
motion and each frame's exposure time.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from uvs.records import Measurement, Move
from uvs.servo import noise
from uvs.servo.continuous import ContinuousController, Motion, pulse
from uvs.servo.limits import error_scale

MARGIN = 3  # frames fitted before and after a perturbation
FIT_RATIO = 0.1  # a fit whose residual is over this share of the perturbation's effect: refused
NOISE_FIT = 1.5  # a fit's residual this many times one frame's noise in |omega| is the noise's
HISTORY = 400  # frames kept (a perturbation and its margins take a few dozen)
# with measured noise, a first perturbation (no column to size it) of this many perturbation
# sizes: at the spec's size the first columns were noise and 12% of 50 fig3a-continuous starts
# at 0.5 px diverged (76% success); 3x 94%, 6x 100%, 10x 98% (50% / 78 / 80 / 82% at 1 px)
FIRST_SIZE = 6.0


class PerturbedController(ContinuousController):
    """Runs the perturbation method in time, a :class:`~uvs.records.Move` per frame (kind
    ``frame``; the axis perturbed in ``axis``, the column fitted in ``updated_column``)."""

    # (exposure, omega, motion made up to it, perturbation made up to it) per frame, from the
    # first perturbation on
    _history: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] | None = None

    def _noisy(self) -> bool:
        # its own noise rules (_noisy_size); the sweeps' and broyden's (ContinuousController.
        # _noisy) are not for it: shrinking its steps sent runs down directions whose columns
        # were not yet well fitted (17-42% success on 12 fig3a starts)
        return False

    def _begin(self) -> Iterator[Move]:
        m = self.actuators.count
        self.jacobian = np.zeros((self.last.omega.size, m))
        self.estimated = np.zeros(m, bool)
        self.axis = 0
        self._plan: list[float] = []
        self._span: tuple[float, float] | None = None  # (start, end) of the perturbation
        self._history = []
        self._q, self._p, self._t = np.zeros(m), np.zeros(m), self.exposed()
        # the perturbations' own velocities, a ramp per frame period as the motion's
        self._dither = Motion(m, self.period, np.full(m, np.inf), np.full(m, np.inf))
        for _ in range(self.frames):
            self._dither.commit(np.zeros(m))
        self._start_perturbation()
        return
        yield  # a generator that makes no move

    def _seen(self, meas: Measurement) -> None:
        if self._history is None:  # the noise samples at rest, before _begin
            return
        t = self.exposed()
        self._q = self._q + self.motion.between(self._t, t)
        self._p = self._p + self._dither.between(self._t, t)
        self._t = t
        self._history.append((t, meas.omega.copy(), self._q.copy(), self._p.copy()))
        del self._history[:-HISTORY]

    def _start_perturbation(self) -> None:
        j = self.axis
        if self.noise_norm > 0:
            size = self._noisy_size(j)
        else:
            size = self.perturbation[j] * error_scale(self.norm(), self.omega0,
                                                      self.config.steps.min_perturbation)
        # within half the limits: the trajectory has the other half
        out = pulse(size, self.motion.amax[j] / 2, self.motion.vmax[j] / 2, self.period)
        self._plan = out + [-v for v in out]
        self._span = (self.now, np.inf)

    def _noisy_size(self, j: int) -> float:
        """With measured noise a perturbation of axis ``j`` never shrinks with the error: with
        its column estimated it is as long as makes its effect stand NOISE_MARGIN times out of
        one frame's noise (never shorter than the perturbation size), without one
        :data:`FIRST_SIZE` perturbation sizes; at most half a step limit, the other half the
        trajectory's."""
        size, most = float(self.perturbation[j]), 0.5 * float(self.step_limit[j])
        if not self.estimated[j] or self.jacobian is None:
            return min(FIRST_SIZE * size, most)
        gain = float(np.linalg.norm(self.jacobian[:, j]))
        if gain > 0:
            size = max(size, min(noise.standing_move(self.noise_norm, gain), most))
        return size

    def _command(self, jac: np.ndarray, omega: np.ndarray, gain: float) -> np.ndarray:
        est = np.flatnonzero(self.estimated)
        if est.size == self.actuators.count:
            wanted = self._velocity(jac, omega, gain)
        else:
            wanted = np.zeros(self.actuators.count)
            if est.size:
                wanted[est] = gain * noise.solve(jac[:, est], omega, self.perturbation[est],
                                                 self.damping())
        dither = np.zeros(self.actuators.count)
        if self._plan:
            dither[self.axis] = self._plan.pop(0)
            if not self._plan:
                assert self._span is not None
                self._span = (self._span[0], self.now + self.period)
        self._dither.commit(dither)
        return wanted + dither

    def _learn(self) -> int | None:
        assert self._span is not None
        start, end = self._span
        if self.exposed() < end + MARGIN * self.period:
            return None
        j = self.axis
        fitted = self._fit(j, start - MARGIN * self.period, end + MARGIN * self.period)
        if fitted is not None:
            assert self.jacobian is not None
            self.jacobian[:, j] = fitted
            self.estimated[j] = True
        self.axis = (j + 1) % self.actuators.count
        self._start_perturbation()
        return j if fitted is not None else None

    def _fit(self, j: int, t0: float, t1: float) -> np.ndarray | None:
        """Axis ``j``'s column from the frames exposed between ``t0`` and ``t1``; None when
        they are too few or the axis hardly moved."""
        assert self._history is not None
        rows = [r for r in self._history if t0 <= r[0] <= t1]
        if len(rows) < 6:
            return None
        t = np.array([r[0] for r in rows])
        omega = np.array([r[1] for r in rows])
        q = np.array([r[2] for r in rows])
        p = np.array([r[3] for r in rows])[:, j]
        q, p = q - q[0], p - p[0]
        assert self.jacobian is not None
        # what the motion but the perturbation did, through the estimate, taken off
        trajectory = q.copy()
        trajectory[:, j] -= p
        y = omega - trajectory @ self.jacobian.T
        tau = (t - t.mean()) / max(t1 - t0, 1e-9)
        design = np.column_stack([np.ones_like(tau), tau, tau * tau, p])
        if np.ptp(p) <= 0 or np.linalg.matrix_rank(design) < 4:
            return None
        coef, *_ = np.linalg.lstsq(design, y, rcond=None)
        residual = float(np.sqrt(np.mean(np.sum((y - design @ coef) ** 2, axis=1))))
        signal = float(np.linalg.norm(coef[3]) * np.ptp(p))
        # the trajectory did not fit a quadratic (beyond the frames' own noise)
        if residual > FIT_RATIO * signal + NOISE_FIT * self.noise_norm:
            return None
        return coef[3]

    def _stale(self, jac: np.ndarray) -> bool:
        return False  # each perturbation refreshes its column; nothing is calibrated again
