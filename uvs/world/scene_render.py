"""Images that look like a camera's (``scene`` in the spec): the landmarks in front of a
textured background plane seen in perspective, Lambertian shading of two-sided planes under a
distant light, distractor shapes that are not landmarks, and exposure that drifts and flickers.

Pure rendering of the simulator's truth; the controller only ever sees the image. The
background is a plane through the landmarks' centroid pushed back by their size, facing the
target camera; its texture (procedural noise, or a photograph) is mapped by the plane's
homography (``cv2.warpPerspective``). Each polygon's exact pixel coverage (:func:`coverage`)
blends its shaded grey over what lies behind it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from uvs.errors import TargetViewError
from uvs.geometry import transform
from uvs.world.camera import Intrinsics, to_camera
from uvs.world.landmarks import Landmark, centroid
from uvs.world.render import coverage, image_polygon

TEXTURE = 1024  # texels a side of the background tile
TILES = 3  # the tile repeated TILES x TILES: about 3,000 px at the target view
WHITE = 200.0  # grey of a fully lit albedo-1 landmark: headroom for exposure to brighten it


@dataclass(frozen=True)
class Look:
    """The ``scene`` of a spec as plain values (the simulator's, never the controller's)."""

    level: float = 0.0
    contrast: float = 0.0
    scale: float = 8.0
    image: str | None = None
    light: tuple[np.ndarray, float] | None = None  # unit direction towards it, ambient
    albedo: tuple[float, ...] = ()
    distractors: int = 0
    drift: float = 0.0
    flicker: float = 0.0
    seed: int = 0  # the scene's own draws: backdrop texture and distractors
    # the exposure flicker's stream (None: from ``seed``, as ``uvs run`` draws it)
    flicker_seed: np.random.SeedSequence | None = None


class Exposure:
    """A camera's exposure gain: ``drift`` per 100 robot moves, and a ``flicker`` (std of a
    per-frame factor) drawn every frame from its own stream."""

    def __init__(self, look: Look):
        self.drift, self.flicker = look.drift, look.flicker
        self.rng = np.random.default_rng([look.seed, 0xF1C] if look.flicker_seed is None
                                         else look.flicker_seed)
        self.moves = 0  # robot moves so far: the exposure drifts with them

    def tick(self) -> None:
        """The robot made a move."""
        self.moves += 1

    def gain(self) -> float:
        """This frame's exposure gain: drift per 100 moves, flicker drawn every frame."""
        g = 1.0 + self.drift * self.moves / 100.0
        if self.flicker:
            g *= 1.0 + self.flicker * float(self.rng.standard_normal())
        return max(g, 0.0)


class Camera:
    """Renders frames of a :class:`Look`: the backdrop and distractors are made once."""

    def __init__(self, look: Look, landmarks: Sequence[Landmark], target2world: np.ndarray,
                 intr: Intrinsics):
        self.look = look
        rng = np.random.default_rng([look.seed, 0x5CE])
        self.backdrop = make_backdrop(landmarks, target2world, intr, look.level, look.contrast,
                                      look.scale, look.image, rng) \
            if (look.level or look.contrast or look.image) else None
        self.distractors = make_distractors(landmarks, look.distractors, rng)
        self.exposure = Exposure(look)  # ticked by the scene, with every robot move

    def gain(self) -> float:
        """This frame's exposure gain (:class:`Exposure`)."""
        return self.exposure.gain()

    def frame(self, landmarks: Sequence[Landmark], cam2world: np.ndarray, intr: Intrinsics,
              jitter: float = 0.0, rng: np.random.Generator | None = None,
              gain: float | None = None) -> np.ndarray:
        """One whole noise-free frame (mono8) at this frame's exposure, or at ``gain``."""
        img, _fill = self.clean(landmarks, cam2world, intr, None, jitter, rng)
        img *= np.float32(self.gain() if gain is None else gain)
        return np.clip(np.rint(img), 0, 255).astype(np.uint8)

    def clean(self, landmarks: Sequence[Landmark], cam2world: np.ndarray, intr: Intrinsics,
              region: tuple[int, int, int, int] | None = None, jitter: float = 0.0,
              rng: np.random.Generator | None = None) -> tuple[np.ndarray, float]:
        """The float image (at gain 1) of ``region`` (x0, y0, x1, y1; None: all of it) and the
        grey the backdrop has beyond its texture (0 without one)."""
        albedo = self.look.albedo or (1.0,) * len(landmarks)
        return compose(landmarks, albedo, self.distractors, cam2world, intr, self.backdrop,
                       self.look.light, 1.0, jitter, rng, region)

    def designations(self, landmarks: Sequence[Landmark], cam2world: np.ndarray,
                     intr: Intrinsics) -> list[np.ndarray]:
        """Each landmark's pixels at ``cam2world`` where it is in front of everything else: what
        a user pointing at the landmarks in the target image would designate."""
        out = []
        everything = list(landmarks) + list(self.distractors)
        for k, lm in enumerate(landmarks):
            alone = np.zeros((intr.height, intr.width), np.float32)
            uv = image_polygon(lm, cam2world, intr)
            cov, r0, c0 = coverage(uv, intr.height, intr.width)
            if cov.size:
                alone[r0:r0 + cov.shape[0], c0:c0 + cov.shape[1]] = cov
            mask = alone > 0.5
            mine = float(to_camera(lm.world_vertices(), cam2world)[:, 2].mean())
            for j, other in enumerate(everything):
                if j == k or float(to_camera(other.world_vertices(), cam2world)[:, 2].mean()) \
                        >= mine:
                    continue
                uv = image_polygon(other, cam2world, intr)
                cov, r0, c0 = coverage(uv, intr.height, intr.width)
                if cov.size:
                    mask[r0:r0 + cov.shape[0], c0:c0 + cov.shape[1]] &= cov < 0.5
            out.append(mask)
        return out


@dataclass(frozen=True)
class Backdrop:
    """The background plane: ``plane2world`` (z its normal, towards the target camera),
    texel size (world units) and the texture (float32 grey levels, 0..255)."""

    plane2world: np.ndarray
    texel: float
    texture: np.ndarray
    level: float = 0.0  # grey beyond the texture


def make_backdrop(landmarks: Sequence[Landmark], target2world: np.ndarray, intr: Intrinsics,
                  level: float, contrast: float, scale_px: float, image: str | None,
                  rng: np.random.Generator) -> Backdrop:
    centre = centroid(landmarks)
    size = max(float(np.ptp(np.vstack([lm.world_vertices() for lm in landmarks]), axis=0).max()),
               1e-6)
    normal = np.mean([lm.normal * lm.side(target2world) for lm in landmarks], axis=0)
    normal = normal / max(float(np.linalg.norm(normal)), 1e-12)
    origin = centre - normal * size  # behind the landmarks, seen from the target
    depth = float(to_camera(origin[None], target2world)[0, 2])
    texel = max(depth, 1e-6) / intr.focal_length  # one texel ~ one pixel at the target view
    z = normal
    x = np.cross([0.0, 1.0, 0.0] if abs(z[1]) < 0.9 else [1.0, 0.0, 0.0], z)
    x = x / np.linalg.norm(x)
    plane2world = transform(np.column_stack([x, np.cross(z, x), z]), origin)
    if image is not None:
        photo = cv2.imread(image, cv2.IMREAD_GRAYSCALE)
        if photo is None:
            raise TargetViewError(f"cannot read {image} as an image")
        tex = cv2.resize(photo.astype(np.float32), (TEXTURE, TEXTURE),
                         interpolation=cv2.INTER_AREA)
        tex = (tex - tex.mean()) / max(float(tex.std()), 1e-6)
    else:
        # Gaussian-filtered white noise, filtered in the Fourier domain so that the tile wraps
        noise = rng.standard_normal((TEXTURE, TEXTURE))
        f = np.fft.fftfreq(TEXTURE)
        kernel = np.exp(-2 * (np.pi * scale_px) ** 2 * (f[:, None] ** 2 + f[None, :] ** 2))
        smooth = np.real(np.fft.ifft2(np.fft.fft2(noise) * kernel))
        tex = (smooth / max(float(smooth.std()), 1e-12)).astype(np.float32)
    grey = level * (1.0 + contrast * np.clip(tex / 2.0, -1.0, 1.0))
    # the tile repeated 3 x 3 (it wraps seamlessly): warped with a constant border, three times
    # faster than OpenCV's wrapping border
    tiled = np.tile(np.clip(grey, 0, 255).astype(np.float32), (TILES, TILES))
    return Backdrop(plane2world, texel, tiled, float(level))


def shade(normal: np.ndarray, cam2world: np.ndarray, origin: np.ndarray,
          light: tuple[np.ndarray, float] | None) -> float:
    """Lambertian brightness of a two-sided plane: lit only if the light is on the side the
    camera sees."""
    if light is None:
        return 1.0
    direction, ambient = light
    facing = normal if float((cam2world[:3, 3] - origin) @ normal) > 0 else -normal
    return ambient + (1.0 - ambient) * max(0.0, float(facing @ direction))


def _draw_backdrop(image: np.ndarray, back: Backdrop, cam2world: np.ndarray,
                   intr: Intrinsics, light, corner: tuple[int, int] = (0, 0)) -> float:
    """The backdrop warped into ``image``, whose pixel (0, 0) is the camera's ``corner``;
    returns its grey beyond the texture (0 when the plane is behind the camera)."""
    rot = cam2world[:3, :3].T
    p2w = back.plane2world
    k = np.array([[intr.focal_length, 0, intr.principal_point[0]],
                  [0, intr.focal_length, intr.principal_point[1]], [0, 0, 1.0]])
    # texel (i, j) -> plane (s, t) -> camera -> pixels
    half = TILES * TEXTURE / 2.0
    texel2plane = np.array([[back.texel, 0, -half * back.texel],
                            [0, back.texel, -half * back.texel], [0, 0, 1.0]])
    cols = np.column_stack([rot @ p2w[:3, 0], rot @ p2w[:3, 1],
                            rot @ (p2w[:3, 3] - cam2world[:3, 3])])
    shift = np.array([[1.0, 0, -corner[0]], [0, 1.0, -corner[1]], [0, 0, 1.0]])
    hom = shift @ k @ cols @ texel2plane if any(corner) else k @ cols @ texel2plane
    if float(cols[2, 2]) <= 0:  # the plane's origin behind the camera: leave it out
        return 0.0
    lit = shade(p2w[:3, 2], cam2world, p2w[:3, 3], light)
    warped = cv2.warpPerspective(back.texture, hom, (image.shape[1], image.shape[0]),
                                 flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                                 borderValue=back.level)
    image += warped * lit
    return back.level * lit


def compose(landmarks: Sequence[Landmark], albedo: Sequence[float],
            distractors: Sequence[Landmark], cam2world: np.ndarray, intr: Intrinsics,
            backdrop: Backdrop | None, light, gain: float, jitter: float = 0.0,
            rng: np.random.Generator | None = None,
            region: tuple[int, int, int, int] | None = None) -> tuple[np.ndarray, float]:
    """The camera's float image of ``region`` (x0, y0, x1, y1; None: the whole image):
    backdrop, then polygons far to near, times the gain; and the backdrop's grey beyond its
    texture, times the gain."""
    x0, y0, x1, y1 = region or (0, 0, intr.width, intr.height)
    image = np.zeros((y1 - y0, x1 - x0), np.float32)
    fill = 0.0
    if backdrop is not None:
        fill = _draw_backdrop(image, backdrop, cam2world, intr, light, (x0, y0))
    polys = [(lm, WHITE * a, True) for lm, a in zip(landmarks, albedo, strict=True)]
    polys += [(d, WHITE * 0.9, False) for d in distractors]
    depth = [float(to_camera(lm.world_vertices(), cam2world)[:, 2].mean()) for lm, _a, _l in polys]
    for i in np.argsort(depth)[::-1]:
        lm, grey, is_landmark = polys[i]
        uv = image_polygon(lm, cam2world, intr, jitter if is_landmark else 0.0, rng)
        if len(uv) == 0:
            continue
        cov, r0, c0 = coverage(uv - [x0, y0] if x0 or y0 else uv, *image.shape)
        if cov.size == 0:
            continue
        lit = grey * shade(lm.normal, cam2world, lm.plane2world[:3, 3], light)
        if lm.texture is not None:  # a picture: its grey levels, shaded and weighted alike
            from uvs.world.texture import textured

            picture = textured(lm, cam2world, intr,
                                (r0 + y0, c0 + x0, cov.shape[0], cov.shape[1]))
            if picture is None:
                continue
            lit = picture * np.float32(lit / WHITE)
        under = image[r0:r0 + cov.shape[0], c0:c0 + cov.shape[1]]
        under += cov.astype(np.float32) * (lit - under)
    if gain != 1.0:
        image *= np.float32(gain)
    return image, fill * gain


def make_distractors(landmarks: Sequence[Landmark], count: int,
                     rng: np.random.Generator) -> list[Landmark]:
    """``count`` irregular planar pentagons of the landmarks' size, in the landmarks' plane
    region, placed beside them (not overlapping their centroid's neighbourhood)."""
    from uvs.geometry import euler_to_matrix

    pts = np.vstack([lm.world_vertices() for lm in landmarks])
    centre, size = pts.mean(axis=0), float(np.ptp(pts, axis=0).max())
    base = landmarks[0].plane2world
    out = []
    for k in range(count):
        angle = 2 * np.pi * (k + rng.uniform(0.2, 0.8)) / max(count, 1)
        radius = size * rng.uniform(0.9, 1.4)
        offset = base[:3, :3] @ np.array([np.cos(angle), np.sin(angle), 0.0]) * radius
        sides = rng.integers(4, 7)
        theta = np.sort(rng.uniform(0, 2 * np.pi, sides))
        r = size * 0.45 * rng.uniform(0.6, 1.0, sides)
        verts = np.column_stack([r * np.cos(theta), r * np.sin(theta)])
        tilt = base[:3, :3] @ euler_to_matrix(rng.uniform(-20, 20, 3))
        out.append(Landmark(verts, transform(tilt, centre + offset)))
    return out
