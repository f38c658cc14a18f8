"""Direct alignment (features: texture) against the truth over seeded poses, and its cost: the
report of docs/texture.md.

    python benchmarks/texture_accuracy.py [--spec experiments/fig3a-texture.yaml]
                                          [--poses 200] [--times] [--report FILE.md]

Poses: the spec's bench start region (seeded), each rendered noise-free by uvs's simulator
(the texture mapped by the plane's exact homography); omega is measured from the spec's target
view with a fresh alignment (a global start, as on a first frame) and compared with the omega
of the true homography between the target and the pose, about the same patch centroid (the
designated pixels' mean), through the same width normalisation. ``--times`` adds the median
time of one warm-started alignment (the servo's case: the map of a nearby frame to start from)
and of a cold one, per landmark patch, and the patch's size: a report of times.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from uvs.bench.published import Table
from uvs.bench.trials import random_starts
from uvs.runs.run import make_scene
from uvs.spec.schema import load_spec
from uvs.vision.projective import Homography, normalise, projective_invariants
from uvs.world.texture import texture_homography

ROOT = Path(__file__).resolve().parents[1]


def true_omega(scene, cam2world: np.ndarray, target2world: np.ndarray) -> np.ndarray:
    """omega of the plane's true homography target -> pose, per landmark."""
    out = []
    feats = scene.contours
    for lm, patch in zip(scene.landmarks, feats.patches, strict=True):
        h_t = texture_homography(lm, target2world, scene.intrinsics, lm.texture)
        h_c = texture_homography(lm, cam2world, scene.intrinsics, lm.texture)
        pixel = h_c @ np.linalg.inv(h_t)
        pixel = pixel / pixel[2, 2]
        hom = Homography(normalise(pixel, patch.centroid, feats.width), patch.centroid,
                         float(feats.width), patch.spread)
        full = projective_invariants(hom, feats.gain)
        out.append(full if feats.appearance == "projective" else full[:6])
    return np.concatenate(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default="experiments/fig3a-texture.yaml")
    ap.add_argument("--poses", type=int, default=200)
    ap.add_argument("--appearance", choices=["affine", "projective"], default=None)
    ap.add_argument("--times", action="store_true")
    ap.add_argument("--report")
    args = ap.parse_args()
    head = "| spec | appearance | poses | aligned | median max abs omega error | 90th " \
           "percentile | largest | within 1e-4 |"
    if args.times:
        head += " patch px | warm alignment ms | cold alignment ms |"
    table = Table(head, "|" + " --- |" * head.count(" |"), timed=args.times)
    spec, _ = load_spec(ROOT / args.spec)
    if args.appearance:
        spec = spec.model_copy(update={"appearance": args.appearance})
    scene = make_scene(spec)
    feats = scene.contours
    target = spec.cam2world("target")
    poses = random_starts(spec, args.poses)
    errors, lost, cold, warm = [], 0, [], []
    for pose in poses:
        image = scene.camera_image(pose)
        feats.reset()
        started = time.perf_counter()
        m = feats.measure(image)
        cold.append(time.perf_counter() - started)
        if not m:
            lost += 1
            continue
        errors.append(float(np.abs(m.omega - true_omega(scene, pose, target)).max()))
        started = time.perf_counter()
        feats.measure(image)  # warm: from the map just found
        warm.append(time.perf_counter() - started)
    table.seeds.append(str(spec.seed))
    line = (f"| {spec.name} | {spec.appearance} | {len(poses)} | {len(errors)} | "
            f"{np.median(errors):.2g} | {np.percentile(errors, 90):.2g} | {max(errors):.2g} | "
            f"{sum(e <= 1e-4 for e in errors)} |")
    if args.times:
        x0, y0, x1, y1 = feats.patches[0].box
        per = len(feats.patches)
        line += (f" {x1 - x0} x {y1 - y0} | {1000 * np.median(warm) / per:.3g} | "
                 f"{1000 * np.median(cold) / per:.3g} |")
    table.add(line)
    table.report(args.report)


if __name__ == "__main__":
    main()
