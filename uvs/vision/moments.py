"""Affine maps between two views of a planar region from its moments, without correspondences.

The region's centroid gives the translation; the second-order central moments give whitening
transforms ``W = C^(-1/2)`` with ``M = W2^-1 R(theta) W1``; the rotation left between the two
whitened shapes comes from their complex moments ``c_pq`` (``c_pq -> exp(i (p - q) theta) c_pq``
under a rotation by theta), by a grid search plus Newton refinement of a weighted score.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np

ORDER = 5
PAIRS = ((2, 1), (3, 0), (3, 1), (4, 0), (3, 2), (4, 1), (5, 0))
GRID = 360  # rotation grid for the search, before Newton refinement
WEAK = 0.1  # pairs below this fraction of the strongest keep a proportional weight
AMBIGUITY = 1.15  # best / second-best score peak below this: the rotation is ambiguous


@dataclass(frozen=True)
class Moments:
    """Area, centroid (x, y) and central moments ``mu[p, q]`` (p + q <= ORDER) of a region."""

    area: float
    centroid: np.ndarray
    mu: np.ndarray  # (ORDER + 1, ORDER + 1), mu[p, q] = sum w (x - cx)^p (y - cy)^q


_ABOVE_ORDER = np.add.outer(np.arange(ORDER + 1), np.arange(ORDER + 1)) > ORDER  # p + q


def image_moments(weights: np.ndarray, origin: tuple[float, float] = (0.0, 0.0)) -> Moments:
    """Moments of a grey-level region: (H, W) weights in [0, 1], pixel (r, c) at (c, r) + origin.

    Computed as ``Y^T I X`` with Y, X the powers of the centred row and column coordinates.
    """
    w = np.asarray(weights, float)
    h, wd = w.shape
    xs = np.arange(wd, dtype=float)
    ys = np.arange(h, dtype=float)
    area = float(w.sum())
    if area <= 0:
        return Moments(0.0, np.zeros(2), np.zeros((ORDER + 1, ORDER + 1)))
    cx = float(w.sum(axis=0) @ xs) / area
    cy = float(w.sum(axis=1) @ ys) / area
    px = np.vander(xs - cx, ORDER + 1, increasing=True)  # (W, ORDER + 1)
    py = np.vander(ys - cy, ORDER + 1, increasing=True)  # (H, ORDER + 1)
    raw = py.T @ w @ px  # raw[q, p] = sum w y^q x^p
    mu = raw.T.copy()
    mu[_ABOVE_ORDER] = 0.0
    return Moments(area, np.array([cx + origin[0], cy + origin[1]]), mu)


def polygon_moments(vertices: np.ndarray) -> Moments:
    """Exact moments of a simple polygon by Green's theorem (any orientation)."""
    v = np.asarray(vertices, float)
    x0, y0 = v[:, 0], v[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    cross = x0 * y1 - x1 * y0
    raw = np.zeros((ORDER + 1, ORDER + 1))
    for p in range(ORDER + 1):
        for q in range(ORDER + 1 - p):
            total = np.zeros_like(x0)
            for k in range(p + 1):
                for m in range(q + 1):
                    total += (comb(k + m, m) * comb(p + q - k - m, q - m)
                              * x0 ** k * x1 ** (p - k) * y0 ** m * y1 ** (q - m))
            raw[p, q] = float((cross * total).sum()) / ((p + q + 2) * (p + q + 1) * comb(p + q, p))
    if raw[0, 0] < 0:
        raw = -raw
    area = raw[0, 0]
    cx, cy = raw[1, 0] / area, raw[0, 1] / area
    mu = np.zeros_like(raw)
    for p in range(ORDER + 1):
        for q in range(ORDER + 1 - p):
            mu[p, q] = sum(comb(p, i) * comb(q, j) * raw[i, j] * (-cx) ** (p - i) * (-cy) ** (q - j)
                           for i in range(p + 1) for j in range(q + 1))
    return Moments(float(area), np.array([cx, cy]), mu)


def whitening(m: Moments) -> np.ndarray:
    """(2, 2) ``W = C^(-1/2)`` for the normalised covariance C of the region."""
    c = np.array([[m.mu[2, 0], m.mu[1, 1]], [m.mu[1, 1], m.mu[0, 2]]]) / m.area
    vals, vecs = np.linalg.eigh(c)
    return (vecs / np.sqrt(np.maximum(vals, 1e-300))) @ vecs.T


_BINOM = [np.array([comb(n, k) for k in range(n + 1)], float) for n in range(ORDER + 1)]


def complex_moments(m: Moments, w: np.ndarray) -> np.ndarray:
    """Area-normalised ``c_pq`` of the whitened region ``u = W (x - c)`` for PAIRS.

    With ``z = u1 + i u2 = a x + b y`` (a = W11 + i W21, b = W12 + i W22),
    ``z^p conj(z)^q`` expands binomially into central moments of order p + q.
    """
    a, b = complex(w[0, 0], w[1, 0]), complex(w[0, 1], w[1, 1])
    pa, pb = a ** _KS, b ** _KS
    qa, qb = pa.conj(), pb.conj()
    out = np.empty(len(PAIRS), complex)
    for n, (p, q, index) in enumerate(_PAIR_TERMS):
        zp = _BINOM[p] * pa[p::-1] * pb[:p + 1]  # coefficient of x^(p-k) y^k
        zq = _BINOM[q] * qa[q::-1] * qb[:q + 1]
        coef = np.convolve(zp, zq)  # coefficient of x^(p+q-k) y^k
        out[n] = coef @ m.mu[index]
    return out / m.area


_KS = np.arange(ORDER + 1)
# each pair's (p, q) and the central moments mu[p + q - k, k] its coefficients multiply
_PAIR_TERMS = [(p, q, (p + q - _KS[:p + q + 1], _KS[:p + q + 1])) for p, q in PAIRS]


@dataclass(frozen=True)
class RotationFit:
    theta: float
    confidence: float  # best / second-best score peak
    score: float


_K = np.array([p - q for p, q in PAIRS], float)
_GRID = np.linspace(-np.pi, np.pi, GRID, endpoint=False)
_TABLE = np.exp(1j * np.multiply.outer(_GRID, _K))  # (GRID, pairs), computed once


def _score(theta: np.ndarray | None, c1: np.ndarray, c2: np.ndarray,
           weights: np.ndarray) -> np.ndarray:
    """Score at angles ``theta`` (None: the search grid)."""
    rot = _TABLE if theta is None else np.exp(1j * np.multiply.outer(theta, _K))
    return (rot @ (weights * c2.conj() * c1)).real


def fit_rotation(c1: np.ndarray, c2: np.ndarray) -> RotationFit:
    """Rotation theta with ``c2 ~ exp(i (p - q) theta) c1``: grid search, then Newton.

    Each pair's term is normalised by its magnitude (so that no order dominates), except that
    pairs weaker than WEAK x the strongest keep a proportionally smaller weight (their phase is
    mostly noise). The score is 1 at a perfect match; ``confidence`` is the best peak over the
    second best (1 for an affinely symmetric shape, whose score has equal peaks).
    """
    mag = np.abs(c1) * np.abs(c2)
    weights = 1.0 / np.maximum(mag, WEAK * max(float(mag.max()), 1e-300))
    norm = float((weights * mag).sum())
    if norm <= 0:
        return RotationFit(0.0, 1.0, 0.0)
    weights = weights / norm
    k, grid = _K, _GRID
    s = _score(None, c1, c2, weights)
    ring = np.concatenate([s[-1:], s, s[:1]])
    peaks = np.flatnonzero((s >= ring[:-2]) & (s > ring[2:]))
    if len(peaks) == 0:
        return RotationFit(0.0, 1.0, float(s.max()))
    order = peaks[np.argsort(s[peaks])[::-1]]
    theta = float(grid[order[0]])
    for _ in range(8):  # Newton on dS/dtheta = 0
        z = weights * (c2.conj() * c1 * np.exp(1j * k * theta))
        d1 = float((z * 1j * k).real.sum())
        d2 = float((z * -(k ** 2)).real.sum())
        if d2 >= 0:
            break
        step = -d1 / d2  # within +-0.02 (a NaN stays one, as np.clip leaves it)
        step = 0.02 if step > 0.02 else -0.02 if step < -0.02 else step
        theta += step
        if abs(step) < 1e-12:
            break
    best = float(_score(np.array([theta]), c1, c2, weights)[0])
    second = float(s[order[1]]) if len(order) > 1 else 0.0
    confidence = best / max(second, 1e-3 * max(best, 1e-12))
    return RotationFit(float(np.arctan2(np.sin(theta), np.cos(theta))), confidence, best)


@dataclass(frozen=True)
class AffineEstimate:
    """``current = matrix @ (x - target centroid) + current centroid``; falsy when ambiguous."""

    matrix: np.ndarray
    translation: np.ndarray
    confidence: float
    ok: bool = True
    reason: str = ""

    def __bool__(self) -> bool:
        return self.ok


def affine_from_moments(target: Moments, current: Moments, ambiguity: float = AMBIGUITY,
                        target_whitened: np.ndarray | None = None,
                        current_whitened: np.ndarray | None = None,
                        whitenings: tuple[np.ndarray, np.ndarray] | None = None
                        ) -> AffineEstimate:
    """Affine map from the target region to the current one (see module docstring).

    ``target_whitened`` and ``current_whitened`` may pass the regions' complex moments
    (:func:`complex_moments` of their :func:`whitening`), and ``whitenings`` the two
    whitenings, where they are computed already.
    """
    if target.area <= 0 or current.area <= 0:
        return AffineEstimate(np.eye(2), np.zeros(2), 0.0, False, "empty region")
    w1, w2 = (whitening(target), whitening(current)) if whitenings is None else whitenings
    c1 = complex_moments(target, w1) if target_whitened is None else target_whitened
    c2 = complex_moments(current, w2) if current_whitened is None else current_whitened
    fit = fit_rotation(c1, c2)
    c, s = np.cos(fit.theta), np.sin(fit.theta)
    matrix = np.linalg.solve(w2, np.array([[c, -s], [s, c]]) @ w1)
    translation = current.centroid - target.centroid
    if fit.confidence < ambiguity:
        return AffineEstimate(matrix, translation, fit.confidence, False,
                              f"rotation ambiguous (peak ratio {fit.confidence:.3f} < "
                              f"{ambiguity:g}): the shape is (nearly) affinely symmetric")
    return AffineEstimate(matrix, translation, fit.confidence)
