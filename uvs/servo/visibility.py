"""Keeping every landmark in view: where a move would carry each landmark's image extent,
predicted from the estimated Jacobian, and the move shortened or bent so that none leaves
the image's inner band.

Blind: what is used is the image size in pixels, each landmark's measured extent (its points
or its region's bounding box) and the target view's, the current omega and the estimate.

The prediction. Omega's first six rows of a landmark give the affine map ``M`` (2 x 2) and the
displacement ``W t`` of its centre (``uvs.vision.affine``: ``M - I`` is linear in div, curl,
def1, def2). A point ``p`` of the extent sits at ``q = M^-1 (p - c)`` in the target view's
frame about the centre ``c``; after a change ``d omega`` it is predicted at

    p' = p + W dt + dM q,

linear in ``d omega`` and so, through the estimate, in the command: ``p' = p + G cmd``. That
makes the largest fraction of a move that keeps every point inside a closed form, and the
bend a projection: the part of the move that would push a landmark out is taken away along
the constraints that stop it (in the perturbation sizes' units), and the rest is kept.

Most moves come nowhere near the border: :class:`Clearance` bounds every point's motion from
the change of omega alone (``|W dt| + |dM|_F |q|``) and lets such moves through before any
prediction is made in full. On arrays of a few points numpy's per-call cost is most of the
time, so these paths are plain floats (benchmarks/visibility_cost.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvs.layout import FeatureLayout


@dataclass(frozen=True)
class Band:
    """The image's inner band: (2,) lowest and highest allowed x, y, px."""

    low: np.ndarray
    high: np.ndarray

    @classmethod
    def of(cls, size: tuple[int, int], margin: float,
           target: Sequence[np.ndarray] = ()) -> Band:
        """``margin`` px inside an image of ``size`` (width, height) whose pixel centres are at
        integers; widened to the target view's own extents where they come nearer the border
        (the servo must be free to reach its target)."""
        low = np.full(2, -0.5 + margin)
        high = np.array(size, float) - 0.5 - margin
        if target:
            pts = np.concatenate([np.asarray(t, float) for t in target])
            low = np.minimum(low, pts.min(axis=0))
            high = np.maximum(high, pts.max(axis=0))
        return cls(low, high)


def affine_part(omega: np.ndarray, block: int, landmark: int) -> tuple[float, ...]:
    """A landmark's affine map ``M = [[a, b], [c, d]]`` from its div, curl, def1, def2
    (``uvs.vision.affine``: ``M - I`` is linear in them), as plain floats."""
    div, curl, def1, def2 = omega[landmark * block:landmark * block + 4].tolist()
    return (1.0 + 0.5 * (div + def1), 0.5 * (def2 - curl), 0.5 * (def2 + curl),
            1.0 + 0.5 * (div - def1))


class Clearance:
    """A cheap first look at one measurement's extents, in plain floats (a landmark has a few
    points): each landmark's room (the nearest distance of a point to the band's sides, < 0
    outside it), the radius that bounds its points' ``|q|``, and its size. A move whose image
    motion is bounded below the room of every landmark needs no prediction in full."""

    def __init__(self, extents: Sequence[np.ndarray], omega: np.ndarray, block: int,
                 band: Band):
        lo_x, lo_y = band.low.tolist()
        hi_x, hi_y = band.high.tolist()
        self.block = block
        self.room: list[float] = []
        self.radius: list[float] = []
        sizes = []
        for i, e in enumerate(extents):
            pts = e.tolist() if isinstance(e, np.ndarray) else np.asarray(e, float).tolist()
            xs, ys = [p[0] for p in pts], [p[1] for p in pts]
            x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
            cx, cy = sum(xs) / len(xs), sum(ys) / len(ys)
            self.room.append(min(x0 - lo_x, hi_x - x1, y0 - lo_y, hi_y - y1))
            spread = math.sqrt(max((x - cx) ** 2 + (y - cy) ** 2 for x, y in pts))
            a, b, c, d = affine_part(omega, block, i)
            det = abs(a * d - b * c)
            inverse = math.sqrt(a * a + b * b + c * c + d * d) / det if det > 0 else math.inf
            self.radius.append(spread * inverse)  # |q| <= |M^-1| |p - c|
            sizes.append(math.sqrt((x1 - x0) * (y1 - y0)))
        self.sizes = np.array(sizes)

    def clear(self, change: np.ndarray, width: float, doubt: float) -> bool:
        """Whether a change of omega (rows,) moves no point, even ``doubt`` times its motion
        off, as far as the band: ``|W dt| + |dM|_F |q|`` below every landmark's room."""
        ch = change.tolist()
        b = self.block
        for i, (room, radius) in enumerate(zip(self.room, self.radius, strict=True)):
            ddiv, dcurl, ddef1, ddef2, dtx, dty = ch[i * b:i * b + 6]
            dm = 0.5 * math.sqrt(2.0 * (ddiv * ddiv + dcurl * dcurl + ddef1 * ddef1
                                        + ddef2 * ddef2))
            if (width * math.hypot(dtx, dty) + dm * radius) * (1.0 + doubt) >= room:
                return False
        return True


class Extents:
    """The landmarks' measured extents with what predicts their motion: each point's position
    and its place ``q`` in the target view's frame (one measurement's worth, computed once)."""

    def __init__(self, extents: Sequence[np.ndarray], omega: np.ndarray, layout: FeatureLayout,
                 width: float):
        self.block, self.width, self.rows = layout.block, width, omega.size
        owner: list[int] = []
        q: list[tuple[float, float]] = []
        position: list[float] = []
        for i, e in enumerate(extents):
            pts = np.asarray(e, float).tolist()
            a, b, c, d = affine_part(omega, layout.block, i)
            det = a * d - b * c
            cx = sum(p[0] for p in pts) / len(pts)
            cy = sum(p[1] for p in pts) / len(pts)
            for x, y in pts:
                q.append(((d * (x - cx) - b * (y - cy)) / det,
                          (a * (y - cy) - c * (x - cx)) / det))
                position += (x, y)
                owner.append(i)
        self.owner = np.array(owner, int)
        self.q = np.array(q).reshape(-1, 2)  # (N, 2)
        self.position = np.array(position)  # (2N,) x, y interleaved

    def motion(self, change: np.ndarray) -> np.ndarray:
        """(2N,) the points' image motion for a change of omega (rows,), or (2N, m) for m
        changes (rows, m): ``W dt + dM q``."""
        if change.ndim == 1:  # plain floats: a few points
            ch, w, b = change.tolist(), self.width, self.block
            out: list[float] = []
            for i, (qx, qy) in zip(self.owner.tolist(), self.q.tolist(), strict=True):
                ddiv, dcurl, ddef1, ddef2, dtx, dty = ch[i * b:i * b + 6]
                out += (w * dtx + 0.5 * ((ddiv + ddef1) * qx + (ddef2 - dcurl) * qy),
                        w * dty + 0.5 * ((ddef2 + dcurl) * qx + (ddiv - ddef1) * qy))
            return np.array(out)
        ch = change.reshape(-1, self.block, *change.shape[1:])[self.owner]
        qx, qy = self.q[:, 0], self.q[:, 1]
        if change.ndim == 2:
            qx, qy = qx[:, None], qy[:, None]
        ddiv, dcurl, ddef1, ddef2, dtx, dty = (ch[:, k] for k in range(6))
        dx = self.width * dtx + 0.5 * ((ddiv + ddef1) * qx + (ddef2 - dcurl) * qy)
        dy = self.width * dty + 0.5 * ((ddef2 + dcurl) * qx + (ddiv - ddef1) * qy)
        return np.stack([dx, dy], axis=1).reshape(-1, *change.shape[1:])


def reach(position: np.ndarray, rate: np.ndarray, band: Band, doubt: float = 0.0) -> float:
    """The largest fraction in [0, 1] of a motion ``rate`` (2N,) from ``position`` (2N,) that
    keeps every coordinate in the band, also where each point lands up to ``doubt`` times its
    motion off in any direction; a coordinate already outside may not go further out.

    In plain floats: a move has a few points, and numpy's per-call cost is most of the
    time on arrays this small."""
    pos, rt = position.tolist(), rate.tolist()
    low, high = band.low.tolist(), band.high.tolist()
    best = 1.0
    for k in range(0, len(pos), 2):
        off = doubt * math.hypot(rt[k], rt[k + 1]) if doubt > 0 else 0.0
        for axis in (0, 1):
            p, r = pos[k + axis], rt[k + axis]
            if r + off > 0:
                best = min(best, max(high[axis] - p, 0.0) / (r + off))
            if r - off < 0:
                best = min(best, min(low[axis] - p, 0.0) / (r - off))
    return best


def blocking(position: np.ndarray, rate: np.ndarray, band: Band, slack: float) -> np.ndarray:
    """The coordinates (as +-1 outward signs, 0 elsewhere) that stop a motion: within
    ``slack`` px of their side of the band, or past it, and moving outwards."""
    low, high = np.tile(band.low, len(position) // 2), np.tile(band.high, len(position) // 2)
    out = np.zeros(len(position))
    out[(position >= high - slack) & (rate > 0)] = 1.0
    out[(position <= low + slack) & (rate < 0)] = -1.0
    return out


def keep_in_view(command: np.ndarray, gain: np.ndarray, position: np.ndarray, band: Band,
                 scale: np.ndarray, doubt: float = 0.0, bends: int = 3) -> np.ndarray:
    """``command`` unchanged if its predicted image motion ``gain @ command`` keeps every
    point in the band (each up to ``doubt`` times its motion off in any direction); else
    shortened to where the first point meets the band and, when the prediction is not in
    doubt, the rest bent: the remainder,
    without its component along the blocked points' outward motion (in the units of
    ``scale``), followed as far as it stays inside, up to ``bends`` times."""
    rate = gain @ command
    first = reach(position, rate, band, doubt)
    if first >= 1.0:
        return command
    if doubt > 0:  # the prediction missed before: shortened only, not bent along it
        return first * command
    done = first * command
    rest = (1.0 - first) * command
    for _ in range(bends):
        at = position + gain @ done
        sides = blocking(at, gain @ rest, band, slack=1e-6 * (1.0 + float(np.abs(at).max())))
        if sides.any():
            # the remainder without its motion of the blocked coordinates: they slide along
            # the border while the rest of the move goes on
            rows = gain[sides != 0] * scale  # the blocked coordinates, in scaled axis units
            unit = rest / scale
            rest = (unit - np.linalg.pinv(rows) @ (rows @ unit)) * scale
        part = reach(at, gain @ rest, band, doubt)
        done, rest = done + part * rest, (1.0 - part) * rest
        if part >= 1.0:
            break
    return done
