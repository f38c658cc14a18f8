"""Analytic image synthesis: exact projected polygons, anti-aliased, into a mono8 image."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from uvs.world.camera import Intrinsics, project_camera, to_camera
from uvs.world.landmarks import Landmark

NEAR = 1e-6  # near clipping plane, as a fraction of the landmark's largest depth
FOREGROUND = 255


def clip_polygon(poly: np.ndarray, normal: np.ndarray, offset: float) -> np.ndarray:
    """Sutherland-Hodgman: keep the part of a (N, D) polygon where ``poly @ normal >= offset``."""
    if len(poly) == 0:
        return poly
    out = []
    side = poly @ normal - offset
    for i in range(len(poly)):
        j = (i + 1) % len(poly)
        a, b, sa, sb = poly[i], poly[j], side[i], side[j]
        if sa >= 0:
            out.append(a)
        if (sa >= 0) != (sb >= 0):
            t = sa / (sa - sb)
            out.append(a + t * (b - a))
    return np.array(out).reshape(-1, poly.shape[1])


def image_polygon(landmark: Landmark, cam2world: np.ndarray,
                  intrinsics: Intrinsics, jitter: float = 0.0,
                  rng: np.random.Generator | None = None) -> np.ndarray:
    """(K, 2) pixel polygon of the visible part of a landmark (empty when all is behind)."""
    pc = to_camera(landmark.world_vertices(), cam2world)
    ref = pc[:, 2].mean() if intrinsics.projection == "weak_perspective" else None
    if ref is not None and ref <= 0:
        return np.zeros((0, 2))
    near = NEAR * max(float(np.abs(pc[:, 2]).max()), 1e-12)
    clipped = pc if pc[:, 2].min() >= near else clip_polygon(pc, np.array([0.0, 0.0, 1.0]), near)
    if len(clipped) < 3:
        return np.zeros((0, 2))
    noise = rng.normal(0.0, jitter, (len(clipped), 2)) if jitter > 0 and rng is not None \
        else None
    if intrinsics.distorted:  # straight edges curve: project points along each edge
        clipped, noise = _subdivide(clipped, noise)
    uv = project_camera(clipped, intrinsics, ref)
    if noise is not None:
        uv = uv + noise
    # Clip to a generous box around the image so that fixed-point coordinates cannot overflow.
    margin = 4.0 * max(intrinsics.width, intrinsics.height)
    lo, hi = -margin, margin + max(intrinsics.width, intrinsics.height)
    if uv.min() >= lo and uv.max() <= hi:
        return uv
    for axis in (0, 1):
        for sign, bound in ((1.0, lo), (-1.0, -hi)):
            n = np.zeros(2)
            n[axis] = sign
            uv = clip_polygon(uv, n, bound)
    return uv if len(uv) >= 3 else np.zeros((0, 2))


EDGE_STEPS = 24  # points per polygon edge under lens distortion


def _subdivide(poly: np.ndarray, noise: np.ndarray | None
               ) -> tuple[np.ndarray, np.ndarray | None]:
    """Each edge as EDGE_STEPS points; vertex jitter interpolated along the edges."""
    t = np.arange(EDGE_STEPS)[:, None] / EDGE_STEPS
    nxt = np.roll(poly, -1, axis=0)
    pts = (poly[:, None, :] * (1 - t) + nxt[:, None, :] * t).reshape(-1, poly.shape[1])
    if noise is None:
        return pts, None
    n_next = np.roll(noise, -1, axis=0)
    return pts, (noise[:, None, :] * (1 - t) + n_next[:, None, :] * t).reshape(-1, 2)


def render(landmarks: Sequence[Landmark], cam2world: np.ndarray,
           intrinsics: Intrinsics, jitter: float = 0.0,
           rng: np.random.Generator | None = None) -> np.ndarray:
    """Render landmarks as white polygons on black: (height, width) uint8.

    Pixel (r, c) covers [c - 0.5, c + 0.5] x [r - 0.5, r + 0.5] in image coordinates, so a
    vertex at (u, v) lies at column u, row v. Each pixel's grey level is the exact area of the
    polygon inside it (:func:`coverage`); cv2's anti-aliased fill bloats polygons by about
    0.7 px, and 4 x 4 supersampling made omega from contours 100 times noisier than this.
    ``jitter`` moves each projected vertex by Gaussian noise of that std (px), drawn from ``rng``.
    """
    image = np.zeros((intrinsics.height, intrinsics.width), np.uint8)
    for landmark in landmarks:
        uv = image_polygon(landmark, cam2world, intrinsics, jitter, rng)
        if len(uv) == 0:
            continue
        if landmark.texture is None:
            _fill_coverage(image, uv)
        else:
            _fill_texture(image, uv, landmark, cam2world, intrinsics)
    return image


VIEW_SHIFT = 4  # fixed-point fraction bits of the view render: 1/16 px


def render_view(landmarks: Sequence[Landmark], cam2world: np.ndarray,
                intrinsics: Intrinsics) -> np.ndarray:
    """A picture for viewing only (the log's image with point features, whose omega comes from
    the matched vertices, never from this image): cv2's anti-aliased polygon fill at 1/16 px,
    about ten times cheaper than the exact-coverage :func:`render`, and bloated by about
    0.7 px, which a viewer does not see but contour features would."""
    image = np.zeros((intrinsics.height, intrinsics.width), np.uint8)
    scale = float(1 << VIEW_SHIFT)
    for landmark in landmarks:
        uv = image_polygon(landmark, cam2world, intrinsics)
        if len(uv):
            pts = np.rint(uv * scale).astype(np.int32)
            cv2.fillPoly(image, [pts], FOREGROUND, cv2.LINE_AA, VIEW_SHIFT)
    return image


def coverage(uv: np.ndarray, height: int, width: int) -> tuple[np.ndarray, int, int]:
    """Exact area of a polygon inside each pixel: (coverage in [0, 1], row0, col0) of its box.

    Signed-area accumulation (as font rasterisers do): every edge is cut where it crosses a
    pixel row or column, each piece adds its signed height to the cell it lies in and the next,
    split by where it sits across the cell, and a running sum along each row gives the area.
    """
    p = np.asarray(uv, float) + 0.5  # pixel (r, c) now covers [c, c + 1) x [r, r + 1)
    c0 = max(int(np.floor(p[:, 0].min())), 0)
    c1 = min(int(np.floor(p[:, 0].max())) + 1, width)
    r0 = max(int(np.floor(p[:, 1].min())), 0)
    r1 = min(int(np.floor(p[:, 1].max())) + 1, height)
    if c1 <= c0 or r1 <= r0:
        return np.zeros((0, 0)), r0, c0
    q = p - [c0, r0]
    bw, bh = c1 - c0, r1 - r0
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
    return np.clip(cov, 0.0, 1.0), r0, c0


def _fill_coverage(image: np.ndarray, uv: np.ndarray) -> None:
    cov, r0, c0 = coverage(uv, *image.shape)
    if cov.size == 0:
        return
    level = np.rint(cov * FOREGROUND).astype(np.uint8)
    region = image[r0:r0 + cov.shape[0], c0:c0 + cov.shape[1]]
    np.maximum(region, level, out=region)


def _fill_texture(image: np.ndarray, uv: np.ndarray, landmark: Landmark,
                  cam2world: np.ndarray, intrinsics: Intrinsics) -> None:
    """A textured landmark over what is drawn: its texture, weighted by the exact coverage."""
    from uvs.world.texture import textured

    cov, r0, c0 = coverage(uv, *image.shape)
    if cov.size == 0:
        return
    tex = textured(landmark, cam2world, intrinsics, (r0, c0, cov.shape[0], cov.shape[1]))
    if tex is None:
        return
    region = image[r0:r0 + cov.shape[0], c0:c0 + cov.shape[1]]
    mixed = cov * tex + (1.0 - cov) * region
    region[:] = np.clip(np.rint(mixed), 0, 255).astype(np.uint8)


def degrade(image: np.ndarray, blur: float = 0.0, grey_noise: float = 0.0,
            rng: np.random.Generator | None = None) -> np.ndarray:
    """Gaussian blur (std, px) then additive Gaussian grey-level noise (std), clipped to mono8."""
    out = image
    if blur > 0:
        out = cv2.GaussianBlur(out, (0, 0), blur)
    if grey_noise > 0:
        noise = grey(out.shape, grey_noise, np.random.default_rng(rng), np.int16)
        out = np.clip(out.astype(np.int16) + noise, 0, 255).astype(np.uint8)
    return out


def grey(shape: tuple[int, ...], std: float, rng: np.random.Generator,
         dtype: type = np.float32, out: np.ndarray | None = None) -> np.ndarray:
    """Gaussian grey-level noise of ``std``: OpenCV's normal draw (ten times numpy's here),
    seeded from ``rng`` each call; into ``out`` (of ``shape``) when given."""
    cv2.setRNGSeed(int(rng.integers(2**31 - 1)))
    noise: np.ndarray = np.empty(shape, dtype) if out is None else out
    cv2.randn(noise, np.array([0.0]), np.array([std]))
    return noise
