"""Measurement noise: its floor measured at rest, and the step that does not chase it."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass

import numpy as np

from uvs.records import Measurement, Move

NOISE_MARGIN = 10.0  # a deliberate move's effect should be this many times the noise
SETTLE_GAIN = 2.0  # settle gains min(1, SETTLE_GAIN / (k + 1)): Robbins-Monro
WEIGHING_SAMPLES = 30  # weighting by noise: frames at rest that measure each row's noise
# (three give each row's std within a factor of two or three, and weights that are noise)
OFF_FLOOR = 3.0  # settling: an averaged |omega| this many times its own noise is an error
SINGULAR = 1e-12  # shrinking: singular values below this share of the largest are left out


@dataclass(frozen=True)
class NoiseFloor:
    """``per_entry`` std of each entry of omega; ``norm`` its 2-norm: the |omega| to expect
    at the target."""

    per_entry: np.ndarray
    norm: float


def measure_noise(samples: Sequence[np.ndarray], tolerance: float) -> NoiseFloor:
    """The noise floor from repeated measurements at rest; below a thousandth of the
    tolerance it is rounding, not noise, and counts as zero."""
    per_entry = np.std(samples, axis=0, ddof=1) if len(samples) > 1 \
        else np.zeros_like(samples[0])
    norm = float(np.linalg.norm(per_entry))
    if norm < 1e-3 * tolerance:
        return NoiseFloor(np.zeros_like(per_entry), 0.0)
    return NoiseFloor(per_entry, norm)


Sample = Callable[[], Generator[Move, None, Measurement]]


def noise_start(first: Measurement, at_rest: Sample, samples_wanted: int, tolerance: float,
                weighting: str, rows: np.ndarray
                ) -> Generator[Move, None, tuple[NoiseFloor, np.ndarray | None]]:
    """The noise floor at the start of a run, from ``first`` and measurements taken at rest
    (``at_rest``: one frame, yielding the records it makes, if any; a look-then-move
    controller measures without moving, a continuous one holds still for a frame period), in
    either timing: ``samples_wanted`` in all (``servo.noise_samples``), and with weighting by
    noise and noise measured, :data:`WEIGHING_SAMPLES` and each row's weight. A measurement
    that fails is left out, and ends the extra samples. Returns the floor (weighted, with
    weights) and the weights (None: unweighted)."""
    samples = [first.omega]
    for _ in range(max(samples_wanted - 1, 0)):
        again = yield from at_rest()
        if again and again.omega.shape == first.omega.shape:
            samples.append(again.omega)
    floor = measure_noise(samples, tolerance)
    weighing = weighting == "noise" and floor.norm > 0
    while weighing and len(samples) < WEIGHING_SAMPLES:  # each row's noise
        again = yield from at_rest()
        if not again or again.omega.shape != first.omega.shape:
            break
        samples.append(again.omega)
    if weighing:
        floor = measure_noise(samples, tolerance)
    if weighing and floor.norm > 0:
        weights, floor = weigh(floor, rows)
        return floor, weights
    return floor, None


def row_weights(per_entry: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Weights that bring every servoed row of omega (``rows``) noisier than their median row
    down to that row's noise, ``min(1, median std / std)``: a row that is mostly noise weighs
    what it is worth. Quieter rows keep weight one (weighting them up by their noise shrank
    the calibration moves, sized by the weighted columns, until the other rows of those
    columns were measured in the noise). Other rows (fixation's) and noise-free: one."""
    per_entry = np.asarray(per_entry, float)
    weights = np.ones_like(per_entry)
    typical = float(np.median(per_entry[rows])) if len(rows) else 0.0
    if typical > 0:
        weights[rows] = np.minimum(1.0, typical / np.maximum(per_entry[rows], 1e-300))
    return weights


def weigh(floor: NoiseFloor, rows: np.ndarray) -> tuple[np.ndarray, NoiseFloor]:
    """Weighting by noise from a measured ``floor``: the weights (:func:`row_weights` over the
    servoed ``rows``) and the floor of the weighted rows."""
    weights = row_weights(floor.per_entry, rows)
    per_entry = floor.per_entry * weights
    return weights, NoiseFloor(per_entry, float(np.linalg.norm(per_entry)))


def weighted(meas: Measurement, weights: np.ndarray | None) -> Measurement:
    """``meas`` with its omega times ``weights`` (None: as it is)."""
    if weights is None or not meas or meas.omega.shape != weights.shape:
        return meas
    return dataclasses.replace(meas, omega=meas.omega * weights)


def unweighted(omega: np.ndarray, jac: np.ndarray | None, weights: np.ndarray | None
               ) -> tuple[np.ndarray, np.ndarray | None]:
    """omega and a Jacobian estimate as measured: the weighting by noise taken back off (what
    a record holds; both timings weigh what they measure, :func:`weighted`)."""
    if weights is None:
        return omega, jac
    return omega / weights, None if jac is None else jac / weights[:, None]


def solve(jac: np.ndarray, omega: np.ndarray, scale: np.ndarray,
          noise_norm: float, shrink: bool = False) -> np.ndarray:
    """Least-squares move that nulls ``omega``: ``-pinv(jac) omega``.

    With measurement noise, damped (Tikhonov) in axis units normalised by ``scale`` (the
    perturbation sizes), with damping equal to the noise in |omega|: directions whose effect is
    lost in the noise are not chased, where a plain pseudo-inverse amplifies the noise into
    large moves. With ``shrink`` each singular direction's full correction is scaled by its
    signal-to-noise ratio instead, ``c^2 / (c^2 + noise^2 / rows)`` for the component ``c`` of
    omega along it (Wiener): a direction measured well above the noise is corrected in full
    however little a move changes it, one within the noise hardly at all. Noise-free either is
    exactly ``-pinv(jac) omega``.
    """
    if noise_norm <= 0:
        return -np.linalg.pinv(jac) @ omega
    u, sv, vt = np.linalg.svd(jac * scale, full_matrices=False)
    along = u.T @ omega
    if shrink:
        var = noise_norm ** 2 / len(omega)
        kept = sv > SINGULAR * sv[0]
        gain = np.zeros_like(sv)
        gain[kept] = along[kept] ** 2 / (along[kept] ** 2 + var) / sv[kept]
    else:
        gain = sv / (sv ** 2 + noise_norm ** 2)
    return -scale * (vt.T @ (gain * along))


def standing_move(noise_norm: float, gain: float, spread: float = 1.0) -> float:
    """The length of a deliberate move along a column of norm ``gain`` whose effect stands
    NOISE_MARGIN times out of the noise of what measures it: ``noise_norm`` in |omega| times
    ``spread`` (one frame's: 1; a change between two means of F frames: sqrt(2 / F))."""
    return NOISE_MARGIN * noise_norm * spread / gain


def precise_frames(noise_norm: float, tolerance: float, most: int) -> int:
    """Frames to average for a precise measurement at rest: none to average noise-free; with
    measured noise as many as bring the noise of the mean to half the tolerance, at most
    ``most``."""
    if noise_norm <= 0:
        return 1
    wanted = int(np.ceil((2.0 * noise_norm / tolerance) ** 2))
    return int(min(max(wanted, 1), most))


def settle_gain(k: int) -> float:
    """Gain of the k-th averaging move at the noise floor (stochastic approximation)."""
    return min(1.0, SETTLE_GAIN / (k + 1.0))
