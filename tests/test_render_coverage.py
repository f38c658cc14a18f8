"""The compiled exact coverage against the numpy version it replaced, bit for bit."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from uvs.world.coverage_loop import coverage_loop
from uvs.world.render import coverage


def coverage_numpy(q: np.ndarray, bw: int, bh: int) -> np.ndarray:
    """The numpy version (uvs before the loop was compiled): crossings, pieces and their
    cells as arrays, the shares summed by np.bincount."""
    xa, ya = q[:, 0], q[:, 1]
    xb, yb = np.roll(xa, -1), np.roll(ya, -1)
    sloped = ya != yb  # horizontal edges add no area
    xa, ya, xb, yb = xa[sloped], ya[sloped], xb[sloped], yb[sloped]
    dx, dy = xb - xa, yb - ya
    edges = np.arange(len(xa))

    def crossings(a0: np.ndarray, a1: np.ndarray, da: np.ndarray) -> tuple[np.ndarray, ...]:
        first = np.floor(np.minimum(a0, a1)) + 1
        count = np.maximum(np.ceil(np.maximum(a0, a1)) - first, 0).astype(int)
        count[da == 0] = 0
        owner = np.repeat(edges, count)
        offset = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        return owner, (np.repeat(first, count) + offset - a0[owner]) / da[owner]

    ex, tx = crossings(xa, xb, dx)
    ey, ty = crossings(ya, yb, dy)
    owner = np.concatenate([edges, edges, ex, ey])
    t = np.concatenate([np.zeros(len(edges)), np.ones(len(edges)), tx, ty])
    order = np.lexsort((t, owner))
    owner, t = owner[order], t[order]
    same = owner[:-1] == owner[1:]
    e, t0, t1 = owner[:-1][same], t[:-1][same], t[1:][same]
    xm = xa[e] + dx[e] * (t0 + t1) / 2
    ym = ya[e] + dy[e] * (t0 + t1) / 2
    r, c = np.floor(ym).astype(int), np.floor(xm).astype(int)
    d, f = dy[e] * (t1 - t0), xm - np.floor(xm)
    keep = (r >= 0) & (r < bh) & (c < bw)  # pieces right of the box do not reach into it
    r, c, d, f = r[keep], c[keep], d[keep], f[keep]
    left = c < 0  # pieces left of the box cover all of its row
    inside = ~left
    # each piece's share added to its cells of the (bh, bw + 2) accumulator, in one pass (the
    # sums in the order of the pieces, as repeated np.add.at would make them)
    row = (r * (bw + 2))
    cells = np.concatenate([row[left], row[inside] + c[inside] + 1, row[inside] + c[inside] + 2])
    shares = np.concatenate([d[left], d[inside] * (1.0 - f[inside]), d[inside] * f[inside]])
    acc = np.bincount(cells, shares, minlength=bh * (bw + 2)).reshape(bh, bw + 2)
    cov = np.abs(np.cumsum(acc, axis=1))[:, 1:bw + 1]
    return np.clip(cov, 0.0, 1.0)




def _box(uv, clip):
    """As coverage() makes it, cut to a window ``clip`` (x0, y0, x1, y1): pieces left of the
    box (whole rows), above, below and right of it."""
    p = np.asarray(uv, float) + 0.5
    c0 = max(int(np.floor(p[:, 0].min())), clip[0])
    r0 = max(int(np.floor(p[:, 1].min())), clip[1])
    c1 = min(int(np.floor(p[:, 0].max())) + 1, clip[2])
    r1 = min(int(np.floor(p[:, 1].max())) + 1, clip[3])
    return p - [c0, r0], c1 - c0, r1 - r0


@settings(max_examples=300, deadline=None)
@given(st.integers(3, 12), st.floats(1.0, 60.0), st.integers(0, 2**31 - 1))
def test_the_loop_gives_the_numpy_bits(n, size, seed):
    rng = np.random.default_rng(seed)
    uv = rng.uniform(-size, size, (n, 2)) + rng.uniform(0, 100, 2)
    if seed % 3 == 0:  # vertices on the grid: crossings at corners, horizontal edges
        uv = np.round(uv * 2) / 2
    middle = uv.mean(axis=0).astype(int)
    clip = (-10**6, -10**6, 10**6, 10**6) if seed % 2 else \
        (*(middle - rng.integers(0, 20, 2)), *(middle + rng.integers(1, 20, 2)))
    q, bw, bh = _box(uv, clip)
    if bw <= 0 or bh <= 0:
        return
    want, got = coverage_numpy(q, bw, bh), coverage_loop(q, bw, bh)
    assert want.shape == got.shape
    assert want.tobytes() == got.tobytes()


def test_a_square_covers_its_area():
    cov, r0, c0 = coverage(np.array([[10.2, 10.2], [20.7, 10.2], [20.7, 30.1], [10.2, 30.1]]),
                           480, 640)
    assert abs(cov.sum() - 10.5 * 19.9) < 1e-9 and (r0, c0) == (10, 10)
    cut, _, _ = coverage(np.array([[-5.0, -5.0], [3.0, -5.0], [3.0, 3.0], [-5.0, 3.0]]), 480, 640)
    assert abs(cut.sum() - 3.5 * 3.5) < 1e-9  # clipped at the image's edge
