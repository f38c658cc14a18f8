"""Accuracy and cost of the moment-based affine estimate on random warps of each preset, and
(``--projective``) of the homography refined by ECC alignment on random perspective warps.

    python benchmarks/contour_accuracy.py [--warps 1000] [--blur 1 --grey-noise 20]
                                          [--projective] [--scene] [--report docs/reports/N.md]

``--report`` writes the accuracy columns as a documentation report (the times, which vary
from one machine and minute to the next, stay on the terminal).

``--scene``: the same affine warps rendered into camera-like images (a textured background
plane, a light at 45 degrees, three distractors, exposure 20% brighter in the second view, and
all of them together), the landmark found and tracked by ``uvs.vision.tracking`` (a window, Otsu's
threshold, moments weighted by local contrast); failed are frames it would not accept, wrong
the accepted ones whose estimate maps the vertices more than 1 px off (a wrong region). The
distractors stay put while the landmark moves, so they may hide part of it in the second view;
a warp whose first (target) view has the landmark partly hidden is drawn again, as a user would
not teach a target in which the landmark is hidden.

Projective: the affine warp above composed with a perspective row of up to 0.002 / px about
the shape's centre (up to about 15% of scale change across a shape of radius 80 px); the
estimate is the moment-based affine refined by ``uvs.vision.align`` (what ``appearance: projective``
does with contours); the error is the mean distance of the mapped vertices; ms/pair times the
extraction of the current region, its moments and the alignment (the target's are computed
once in a run).

For each warp: render the preset (radius 40 to 80 px, 640 x 480) before and after a random affine
warp (scale 0.6 to 1.5, rotation +-180 deg, shear +-0.3), extract both regions, estimate the
affine map from their moments and report the mean error of the mapped vertices (px).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from uvs.bench.published import Table
from uvs.geometry import transform
from uvs.vision.contours import extract_regions
from uvs.vision.moments import affine_from_moments
from uvs.world.camera import Intrinsics
from uvs.world.landmarks import PRESETS, Landmark, preset_vertices
from uvs.world.render import coverage, degrade, image_polygon, render

INTR = Intrinsics(640, 480, 100.0)  # a plane at depth 1: one unit is 100 px... scaled below


def draw(vertices_px: np.ndarray, rng, blur: float, noise: float) -> np.ndarray:
    # orthographic-equivalent: the plane at depth 1 with f = 100 px; place pixels directly
    lm = Landmark((vertices_px - INTR.principal_point) / INTR.focal_length,
                  transform(np.eye(3), [0.0, 0.0, 1.0]))
    return degrade(render([lm], np.eye(4), INTR), blur, noise, rng)


def random_warp(rng) -> np.ndarray:
    s = rng.uniform(0.6, 1.5)
    th = rng.uniform(-np.pi, np.pi)
    sh = rng.uniform(-0.3, 0.3)
    rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    return s * rot @ np.array([[1.0, sh], [0.0, 1.0]])


def affine_pair(preset: str, rng) -> tuple[np.ndarray, np.ndarray]:
    """A preset's vertices (radius 40 to 80 px) before and after a random affine warp, px."""
    radius = rng.uniform(40, 80)
    base = preset_vertices(preset, 1.0)
    base = base / np.linalg.norm(base, axis=1).max() * radius
    a = random_warp(rng)
    centre = np.array([320.0, 240.0]) + rng.uniform(-60, 60, 2)
    return base + centre, base @ a.T + centre + rng.uniform(-30, 30, 2)


def run(preset: str, warps: int, blur: float, noise: float, rng) -> tuple[np.ndarray, list]:
    errors, times = [], []
    for _ in range(warps):
        src, dst = affine_pair(preset, rng)
        t0 = time.perf_counter()
        im1, im2 = draw(src, rng, blur, noise), draw(dst, rng, blur, noise)
        r1, r2 = extract_regions(im1, 1), extract_regions(im2, 1)
        est = affine_from_moments(r1[0].moments, r2[0].moments)
        times.append(time.perf_counter() - t0)
        if not est:
            errors.append(np.inf)
            continue
        mapped = (src - r1[0].moments.centroid) @ est.matrix.T + r2[0].moments.centroid
        errors.append(float(np.linalg.norm(mapped - dst, axis=1).mean()))
    return np.array(errors), times


def perspective_warp(rng, centre: np.ndarray) -> np.ndarray:
    """A pixel homography about ``centre``: random affine, shift and perspective row."""
    h = np.eye(3)
    h[:2, :2] = random_warp(rng)
    h[:2, 2] = rng.uniform(-30, 30, 2)
    h[2, :2] = rng.uniform(-0.002, 0.002, 2)
    c = np.array([[1, 0, centre[0]], [0, 1, centre[1]], [0, 0, 1.0]])
    return c @ h @ np.linalg.inv(c)


def run_projective(preset: str, warps: int, blur: float, noise: float,
                   rng) -> tuple[np.ndarray, list]:
    from uvs.vision.align import TargetRegion

    errors, times = [], []
    for _ in range(warps):
        radius = rng.uniform(40, 80)
        base = preset_vertices(preset, 1.0)
        base = base / np.linalg.norm(base, axis=1).max() * radius
        centre = np.array([320.0, 240.0]) + rng.uniform(-40, 40, 2)
        src = base + centre
        hom = perspective_warp(rng, centre)
        d = np.column_stack([src, np.ones(len(src))]) @ hom.T
        dst = d[:, :2] / d[:, 2:]
        im1, im2 = draw(src, rng, blur, noise), draw(dst, rng, blur, noise)
        r1 = extract_regions(im1, 1)
        target = TargetRegion(im1, r1[0].box, r1[0].near)
        t0 = time.perf_counter()
        r2 = extract_regions(im2, 1)
        est = affine_from_moments(r1[0].moments, r2[0].moments)
        fit = None
        if est:
            initial = np.eye(3)
            ct, cc = r1[0].moments.centroid, r2[0].moments.centroid
            initial[:2, :2], initial[:2, 2] = est.matrix, cc - est.matrix @ ct
            fit = target.align(im2, initial)
        times.append(time.perf_counter() - t0)
        if fit is None or not fit:
            errors.append(np.inf)
            continue
        m = np.column_stack([src, np.ones(len(src))]) @ fit.matrix.T
        errors.append(float(np.linalg.norm(m[:, :2] / m[:, 2:] - dst, axis=1).mean()))
    return np.array(errors), times


SCENES = {
    "texture 0.3": dict(level=100.0, contrast=0.3),
    "light 45 deg": dict(light=(np.array([0.0, -0.7071, -0.7071]), 0.3)),
    "3 distractors": dict(distractors=3),
    "exposure +20%": dict(gain=1.2),
    "all together": dict(level=100.0, contrast=0.3, distractors=3, gain=1.2,
                         light=(np.array([0.0, -0.7071, -0.7071]), 0.3)),
}


def run_scene(preset: str, warps: int, condition: dict, blur: float, noise: float,
              rng) -> tuple[np.ndarray, list]:
    from uvs.vision.tracking import TrackedContours
    from uvs.world.scene_render import Camera, Look

    errors, times = [], []
    look = Look(level=condition.get("level", 0.0), contrast=condition.get("contrast", 0.0),
                light=condition.get("light"), distractors=condition.get("distractors", 0),
                albedo=(1.0,), seed=int(rng.integers(1 << 30)))
    for _ in range(warps):
        while True:  # a target view with the landmark partly hidden is drawn again
            src, dst = affine_pair(preset, rng)
            lm1 = Landmark((src - INTR.principal_point) / INTR.focal_length,
                           transform(np.eye(3), [0.0, 0.0, 1.0]))
            lm2 = Landmark((dst - INTR.principal_point) / INTR.focal_length,
                           transform(np.eye(3), [0.0, 0.0, 1.0]))
            camera = Camera(look, [lm1], np.eye(4), INTR)
            cov, _r, _c = coverage(image_polygon(lm1, np.eye(4), INTR), INTR.height, INTR.width)
            seen = camera.designations([lm1], np.eye(4), INTR)[0]
            if np.count_nonzero(seen) >= 0.99 * np.count_nonzero(cov > 0.5):
                break
        im1 = degrade(camera.frame([lm1], np.eye(4), INTR, gain=1.0), blur, noise, rng)
        im2 = degrade(camera.frame([lm2], np.eye(4), INTR, gain=condition.get("gain", 1.0)),
                      blur, noise, rng)
        t0 = time.perf_counter()
        try:
            tracker = TrackedContours(im1, camera.designations([lm1], np.eye(4), INTR), 640)
        except ValueError:
            errors.append(np.inf)
            times.append(time.perf_counter() - t0)
            continue
        meas = tracker.measure(im2)
        times.append(time.perf_counter() - t0)
        if not meas:
            errors.append(np.inf)
            continue
        from uvs.vision.affine import affine_from_invariants

        est = affine_from_invariants(meas.omega, 640)
        c1 = tracker.tracks[0].target.moments.centroid
        mapped = (src - c1) @ est.matrix.T + c1 + est.translation
        errors.append(float(np.linalg.norm(mapped - dst, axis=1).mean()))
    return np.array(errors), times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--warps", type=int, default=1000)
    ap.add_argument("--blur", type=float, default=0.0)
    ap.add_argument("--grey-noise", type=float, default=0.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--projective", action="store_true",
                    help="perspective warps, homography by moments + ECC alignment")
    ap.add_argument("--scene", action="store_true",
                    help="camera-like images: background, light, distractors, exposure")
    ap.add_argument("--report", help="write the accuracy columns to this Markdown report")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    print(f"blur {args.blur:g} px, grey noise {args.grey_noise:g}; {args.warps} warps each")
    if args.scene:
        table = Table("| condition | preset | median (px) | p95 (px) | failed | wrong |",
                      "| --- | --- | --- | --- | --- | --- |")
        for name, condition in SCENES.items():
            for preset in PRESETS:
                err, times = run_scene(preset, args.warps, condition, args.blur,
                                       args.grey_noise, rng)
                finite = err[np.isfinite(err)]
                table.add(f"| {name} | {preset} | "
                          f"{np.median(finite) if finite.size else np.nan:.3f} | "
                          f"{np.percentile(finite, 95) if finite.size else np.nan:.3f} | "
                          f"{np.mean(~np.isfinite(err)):.1%} | "
                          f"{np.mean(err[np.isfinite(err)] > 1):.1%} |")
                print(f"  {1e3 * np.median(times):.2f} ms (median)", flush=True)
    else:
        table = Table("| preset | median (px) | p95 (px) | max (px) | > 5 px | failed |",
                      "| --- | --- | --- | --- | --- | --- |")
        for preset in PRESETS:
            err, times = (run_projective if args.projective else run)(
                preset, args.warps, args.blur, args.grey_noise, rng)
            finite = err[np.isfinite(err)]
            table.add(f"| {preset} | {np.median(err):.3f} | {np.percentile(err, 95):.3f} | "
                      f"{finite.max() if finite.size else np.nan:.3f} | "
                      f"{np.mean(err > 5):.2%} | {np.mean(~np.isfinite(err)):.2%} |")
            print(f"  {1e3 * np.median(times):.3f} ms a pair (median)", flush=True)
    table.seeds.append(str(args.seed))
    table.report(args.report)


if __name__ == "__main__":
    main()


def pipeline_cost(repeats: int = 300, blur: float = 0.0, noise: float = 0.0) -> float:
    """Median ms of one move's image pipeline for two landmarks at 640 x 480: render, extract,
    two affine estimates (the target view's regions are computed once, as in a run)."""
    from uvs.geometry import look_at
    from uvs.vision.contours import ContourFeatures
    from uvs.world.sim import Scene

    rng = np.random.default_rng(1)
    lms = [Landmark(preset_vertices("l_shape", 2.0), transform(np.eye(3), [-1.5, 0, 0])),
           Landmark(preset_vertices("irregular", 2.0), transform(np.eye(3), [1.6, 0.2, 0.5]))]
    intr = Intrinsics(640, 480, 800.0)
    target = look_at([0, 0, -12], [0, 0, 0])
    scene = Scene(lms, intr, target, bounded=True, rng=rng, features="contours", blur=blur,
                  grey_noise=noise)
    assert isinstance(scene.contours, ContourFeatures)
    poses = [look_at(rng.uniform(-1, 1, 3) + [0, 0, -12], rng.uniform(-0.3, 0.3, 3))
             for _ in range(repeats)]
    times = []
    for pose in poses:
        t0 = time.perf_counter()
        meas = scene.measure(pose)
        times.append(time.perf_counter() - t0)
        assert meas, meas.reason
    return 1e3 * float(np.median(times))


if __name__ == "__main__":
    for b, n in ((0.0, 0.0), (1.0, 20.0)):
        print(f"pipeline, two landmarks, blur {b:g}, grey noise {n:g}: "
              f"{pipeline_cost(blur=b, noise=n):.3f} ms per move (median)")
