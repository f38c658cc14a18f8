"""Fixation: turn two actuators so that the landmarks' centroid stays at its target image
position, so the servo needs no Jacobian columns for them (the paper, sections 3.2 and 4).

Three kinds: ``measured`` (uncalibrated: the fixation point's image motion per axis is measured
by deliberate moves and refined by secant updates), ``computed`` (calibrated: rotation angles
from the focal length, the paper's simulation) and, on arms with more than two candidate
axes, the best-conditioned pair chosen from measured motion at the start.
"""

from __future__ import annotations

from collections.abc import Generator, Iterator

import numpy as np

from uvs.records import Measurement, Move
from uvs.servo.core import ServoCore
from uvs.servo.estimate import difference_column, secant_correction
from uvs.servo.loop import ServoLoop
from uvs.servo.noise import NOISE_MARGIN
from uvs.servo.stopping import Stop
from uvs.vectors import norm


class Fixation:
    """The fixation state of a run: candidate axes, the measured 2 x 2 fixation-point motion
    per axis and the (rows, 2) omega motion per fixation axis."""

    def __init__(self, candidates: tuple[int, ...],
                 calibrated_camera: tuple[float, float, float] | None = None):
        # calibrated_camera (focal length, cx, cy in px) is read only by the calibrated
        # fixation mode ('computed'); the uncalibrated methods never see it.
        self.candidates = candidates
        self.calibrated_camera = calibrated_camera
        self.jacobian: np.ndarray | None = None  # (2, 2) fixation point per axis
        self.columns: np.ndarray | None = None  # (rows, 2) omega per fixation axis: 6n or 8n

    @staticmethod
    def error(loop: ServoCore) -> np.ndarray:
        """(2,) mean landmark centroid displacement over the image width, from omega."""
        assert loop.layout is not None
        return loop.layout.fixation_error(loop.last.omega)

    @staticmethod
    def error_noise(loop: ServoCore) -> float:
        """One frame's noise in the norm of :meth:`error` (zero noise-free): each of its two
        entries a mean over the landmarks of the measured per-entry noise."""
        if not loop.noise_norm:
            return 0.0
        assert loop.layout is not None
        tx, ty = (norm(loop.noise[rows]) / len(rows) for rows in loop.layout.fixation_rows)
        return float(np.hypot(tx, ty))

    def fixate(self, loop: ServoLoop) -> Iterator[Move]:
        """Rotate on the fixation axes until the fixation point sits at its target position."""
        cfg = loop.config
        if not loop.fixation_axes:
            return
        fa = loop.fixation_axes
        layout = loop.layout
        assert layout is not None
        noise = self.error_noise(loop)
        for _ in range(cfg.fixation_iterations):
            err = self.error(loop)
            # the tolerance tightens as the rest of omega settles, so the run can converge
            rest = float(np.linalg.norm(loop.last.omega[loop.rows]))
            if np.linalg.norm(err) < min(cfg.fixation_tolerance,
                                         max(rest, cfg.stopping.tolerance / 4)):
                return
            if cfg.fixation_mode == "computed":
                step = self._computed(loop.last)
            else:
                if self.jacobian is None or abs(np.linalg.det(self.jacobian)) < 1e-12:
                    yield from self._measure_jacobian(loop)
                    err = self.error(loop)
                assert self.jacobian is not None
                step = -np.linalg.solve(self.jacobian, err)
            step = loop.limit(step, fa)
            before = err
            omega_before = loop.last.omega
            g, cols = self.jacobian, self.columns

            def update(meas: Measurement, step=step, before=before, g=g, cols=cols,
                       omega_before=omega_before, noise=noise) -> None:
                if g is None or norm(g @ step) < NOISE_MARGIN * noise:
                    return None  # the move's predicted effect would be the noise's
                change = layout.fixation_error(meas.omega) - before
                g += secant_correction(change - g @ step, step)
                if cols is not None:
                    full = meas.omega - omega_before
                    cols += secant_correction(full - cols @ step, step)
                return None

            yield from loop.move(loop.command(step, fa), "fixation", update=update)

    def choose_axes(self, loop: ServoLoop) -> Iterator[Move]:
        """Measure the fixation point's image motion for each candidate axis (one small move
        each) and fixate with the pair whose 2 x 2 motion is best conditioned; the others are
        servoed. On an arm this is robot-independent: whichever two joints move the image
        point along independent directions from this pose."""
        cols, full = yield from self._probe(loop, self.candidates, "choosing fixation axes")
        best, pair = -1.0, self.candidates[:2]
        for i, a in enumerate(self.candidates):
            for b in self.candidates[i + 1:]:
                g = np.column_stack([cols[a], cols[b]]) * loop.perturbation[[a, b]]
                sv = np.linalg.svd(g, compute_uv=False)
                if sv[-1] > best:
                    best, pair = float(sv[-1]), (a, b)
        loop.set_fixation_axes(pair)
        self.jacobian = np.column_stack([cols[pair[0]], cols[pair[1]]])
        self.columns = np.column_stack([full[pair[0]], full[pair[1]]])

    def _measure_jacobian(self, loop: ServoLoop) -> Iterator[Move]:
        cols, full = yield from self._probe(loop, loop.fixation_axes)
        self.jacobian = np.column_stack([cols[j] for j in loop.fixation_axes])
        self.columns = np.column_stack([full[j] for j in loop.fixation_axes])

    def _probe(self, loop: ServoLoop, axes: tuple[int, ...], note: str = ""
               ) -> Generator[Move, None, tuple[dict[int, np.ndarray], dict[int, np.ndarray]]]:
        """One deliberate move of each of ``axes`` by its perturbation size; the fixation
        point's (2,) and omega's (rows,) motion per unit of each, by finite differences."""
        cols, full = {}, {}
        for j in axes:
            before, omega_before = self.error(loop), loop.last.omega
            cmd = np.zeros(loop.actuators.count)
            cmd[j] = loop.perturbation[j]
            yield from loop.move(cmd, "fixation", axis=j, note=note)
            cols[j] = difference_column(self.error(loop), before, loop.perturbation[j])
            full[j] = difference_column(loop.last.omega, omega_before, loop.perturbation[j])
        return cols, full

    def effect(self, loop: ServoLoop, part: np.ndarray) -> np.ndarray:
        """Predicted change of omega caused by a move's fixation part."""
        if self.columns is None or not np.any(part):
            return np.zeros(loop.last.omega.size)
        return self.columns @ part

    def step_command(self, loop: ServoCore, step: np.ndarray, jac: np.ndarray,
                     shorten: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Full command for a servo step, with fixation folded in: the fixation axes also move
        to cancel the image motion of the fixation point that the step is predicted to cause
        (from the tx, ty rows of ``jac``), so the landmarks stay in view during big steps.
        Where the fixation axes cannot keep up within their limits the whole move is shortened
        (``shorten``) or the fixation part clipped. Returns the command and the (2,) fixation
        part (zeros without fixation)."""
        cmd = loop.command(step)
        if not loop.fixation_axes or self.jacobian is None \
                or loop.config.fixation_mode != "measured":
            return cmd, np.zeros(2)
        assert loop.layout is not None
        shift = loop.layout.fixation_motion(jac, step)
        try:
            turn = -np.linalg.solve(self.jacobian, self.error(loop) + shift)
        except np.linalg.LinAlgError:
            return cmd, np.zeros(2)
        ratio = float(np.max(np.abs(turn) / loop.step_limit[list(loop.fixation_axes)]))
        if ratio > 1.0 and shorten:  # fixation could not keep up: shorten the whole move
            cmd, turn = cmd / ratio, turn / ratio
        elif ratio > 1.0:
            turn = turn / ratio
        cmd[list(loop.fixation_axes)] = turn
        return cmd, turn

    def _computed(self, last: Measurement) -> np.ndarray:
        """The paper's calibrated fixation: rotation angles from the focal length (free flyer)."""
        if self.calibrated_camera is None:
            raise Stop("lost", "computed fixation needs the focal length (calibrated mode)")
        f, cx, cy = self.calibrated_camera
        pp = np.array([cx, cy])
        cur, tgt = last.fixation_point - pp, last.fixation_target - pp
        ry = np.degrees(np.arctan2(cur[0], f) - np.arctan2(tgt[0], f))
        rx = -np.degrees(np.arctan2(cur[1], f) - np.arctan2(tgt[1], f))
        return np.array([rx, ry])
