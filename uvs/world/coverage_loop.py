"""The exact coverage of a polygon as one compiled loop (numba): the arithmetic of
:func:`uvs.world.render.coverage_numpy`, operation for operation and in its order of
summation, so that every pixel gets the same bits (``tests/test_render_coverage.py``).

The numpy version builds a dozen arrays per polygon (crossings, pieces, their cells), each a
numpy call of a few microseconds; a landmark's exact coverage took about 0.3 ms of a contour
move's 0.6-0.8 ms frame (``benchmarks/move_cost.py --spec experiments/fig3a-contours.yaml``).
Compiled once per process (about 1 s, cached on disk by numba where it can write).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _coverage(q: np.ndarray, bw: int, bh: int) -> np.ndarray:  # pragma: no cover - compiled
    """The pieces' signed heights accumulated per cell as ``np.bincount`` sums them (first the
    pieces left of the box, whole rows, then each inside piece's share of its cell, then its
    share of the next cell, each in the order of the pieces: by edge, then along it), then
    summed along each row."""
    n = q.shape[0]
    xa = np.empty(n)
    ya = np.empty(n)
    xb = np.empty(n)
    yb = np.empty(n)
    m = 0
    for i in range(n):  # the sloped edges (horizontal ones add no area)
        j = (i + 1) % n
        if q[i, 1] != q[j, 1]:
            xa[m], ya[m], xb[m], yb[m] = q[i, 0], q[i, 1], q[j, 0], q[j, 1]
            m += 1
    # each edge's pieces: (row, column, signed height, fraction across the cell)
    cap = 16
    rows = np.empty(cap, np.int64)
    cols = np.empty(cap, np.int64)
    ds = np.empty(cap)
    fs = np.empty(cap)
    k = 0
    for e in range(m):
        dx, dy = xb[e] - xa[e], yb[e] - ya[e]
        nx = _count(xa[e], xb[e], dx)
        ny = _count(ya[e], yb[e], dy)
        ts = np.empty(2 + nx + ny)
        ts[0], ts[1] = 0.0, 1.0
        first = math.floor(min(xa[e], xb[e])) + 1.0
        for c in range(nx):
            ts[2 + c] = (first + c - xa[e]) / dx
        first = math.floor(min(ya[e], yb[e])) + 1.0
        for c in range(ny):
            ts[2 + nx + c] = (first + c - ya[e]) / dy
        ts.sort()
        for p in range(len(ts) - 1):
            t0, t1 = ts[p], ts[p + 1]
            xm = xa[e] + dx * (t0 + t1) / 2
            ym = ya[e] + dy * (t0 + t1) / 2
            r, c = math.floor(ym), math.floor(xm)
            if r < 0 or r >= bh or c >= bw:  # pieces right of the box do not reach into it
                continue
            if k == cap:
                cap *= 2
                rows, cols, ds, fs = _grow(rows, cap), _grow(cols, cap), _grow(ds, cap), \
                    _grow(fs, cap)
            rows[k], cols[k], ds[k], fs[k] = r, c, dy * (t1 - t0), xm - math.floor(xm)
            k += 1
    acc = np.zeros(bh * (bw + 2))
    for p in range(k):  # pieces left of the box cover all of their row
        if cols[p] < 0:
            acc[rows[p] * (bw + 2)] += ds[p]
    for p in range(k):
        if cols[p] >= 0:
            acc[rows[p] * (bw + 2) + cols[p] + 1] += ds[p] * (1.0 - fs[p])
    for p in range(k):
        if cols[p] >= 0:
            acc[rows[p] * (bw + 2) + cols[p] + 2] += ds[p] * fs[p]
    # the running sum along each row (np.cumsum's order), its size, within [0, 1]
    out = np.empty((bh, bw))
    for r in range(bh):
        run = 0.0
        for c in range(bw + 1):
            run += acc[r * (bw + 2) + c]
            if c >= 1:
                out[r, c - 1] = min(max(abs(run), 0.0), 1.0)
    return out


@njit(cache=True)
def _count(a0: float, a1: float, da: float) -> int:  # pragma: no cover - compiled
    """How many whole grid lines an edge crosses strictly between its ends along one axis."""
    if da == 0:
        return 0
    first = math.floor(min(a0, a1)) + 1.0
    return int(max(math.ceil(max(a0, a1)) - first, 0.0))


@njit(cache=True)
def _grow(a: np.ndarray, cap: int) -> np.ndarray:  # pragma: no cover - compiled
    out = np.empty(cap, a.dtype)
    out[:len(a)] = a
    return out


def coverage_loop(q: np.ndarray, bw: int, bh: int) -> np.ndarray:
    """(bh, bw) coverage in [0, 1] of the polygon ``q`` (box coordinates, pixel (r, c)
    covering [c, c + 1) x [r, r + 1))."""
    return _coverage(np.ascontiguousarray(q, float), bw, bh)
