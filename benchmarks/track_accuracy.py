"""``uvs track`` on a video of the PyBullet rig's camera moving over its board, against the
omega its truth gives: the track report of docs/rigs.md.

    python benchmarks/track_accuracy.py [--frames 300] [--amplitude 4] [--report FILE.md]

The wrist camera of uvs.rigs.pybullet_arm (eye-in-hand, its default scene) sweeps a smooth loop
of joint angles (every servoed joint within +-amplitude degrees of the target's, on its own
period), its frames written to a lossless video (FFV1); ``uvs track`` measures the video
against the target image and the label image that PyBullet's segmentation gives. The truth:
each landmark's polygon projected exactly (the rig's camera pose and field of view), its
moments computed exactly, and omega from them by the same estimator the tracker applies to
image moments (uvs.vision.moments.affine_from_moments): what a perfect image would give.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import cv2
import numpy as np
from click.testing import CliRunner

from uvs.bench.published import Table
from uvs.cli.commands import main as cli
from uvs.log import read_log
from uvs.rigs.pybullet_arm import make
from uvs.vision.affine import Affine, invariants
from uvs.vision.moments import affine_from_moments, polygon_moments


def projected(rig, cam2world: np.ndarray, polygons: list[np.ndarray]) -> list[np.ndarray]:
    """The polygons in the image (px), exactly, through the rig's pinhole camera."""
    w, h = rig.size
    focal = (h / 2) / np.tan(np.radians(rig.fov / 2))
    world2cam = np.linalg.inv(cam2world)
    out = []
    for poly in polygons:
        xyz = (world2cam[:3, :3] @ poly.T + world2cam[:3, 3:]).T
        out.append(np.c_[focal * xyz[:, 0] / xyz[:, 2] + w / 2,
                         focal * xyz[:, 1] / xyz[:, 2] + h / 2])
    return out


def true_omega(target: list[np.ndarray], current: list[np.ndarray], width: int) -> np.ndarray:
    parts = []
    for t, c in zip(target, current, strict=True):
        est = affine_from_moments(polygon_moments(t), polygon_moments(c))
        parts.append(invariants(Affine(est.matrix, est.translation), width))
    return np.concatenate(parts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--amplitude", type=float, default=4.0)
    ap.add_argument("--supersample", type=int, default=2,
                    help="the rig's samples a pixel, per side")
    ap.add_argument("--report", help="also write the table as a Markdown report (.md)")
    args = ap.parse_args()
    table = Table("| frames | tracked | lost | median max abs omega error | 90th percentile | "
                  "largest | frames within 1e-3 |", "|" + " --- |" * 7)
    table.seeds.append("none")
    rig = make(mount="hand", supersample=args.supersample)
    polygons = rig.landmark_outlines()
    target_image, labels = rig.target_view()
    target_px = projected(rig, rig.target_truth()["cam2world"], polygons)
    truths = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cv2.imwrite(str(folder / "target.png"), target_image)
        cv2.imwrite(str(folder / "labels.png"), labels)
        w, h = rig.size
        writer = cv2.VideoWriter(str(folder / "sweep.avi"), cv2.VideoWriter_fourcc(*"FFV1"),
                                 30, (w, h))
        periods = np.array([97.0, 131.0, 71.0, 113.0, 89.0, 149.0])  # frames, incommensurate
        for i in range(args.frames):
            q = rig.target_deg.copy()
            q[list(rig.joint_ids)] += args.amplitude * np.sin(2 * np.pi * i / periods
                                                              + np.arange(6))
            rig._teleport(q)
            writer.write(rig.grab())
            truths.append(true_omega(target_px, projected(rig, rig.cam2world(), polygons), w))
        writer.release()
        log = folder / "track.mcap"
        result = CliRunner().invoke(cli, ["track", str(folder / "sweep.avi"), "--target",
                                          str(folder / "target.png"), "--landmarks",
                                          str(folder / "labels.png"), "--log", str(log)])
        if result.exit_code != 0:
            raise SystemExit(result.output)
        data = read_log(log, keep_images=False)
    rig.close()
    errors = [float(np.abs(m.omega - t).max()) for m, t in zip(data.moves, truths, strict=True)
              if m.omega.size]
    table.add(f"| {len(data.moves)} | {data.result['tracked']} | {data.result['lost']} | "
              f"{np.median(errors):.2g} | {np.percentile(errors, 90):.2g} | {max(errors):.2g} | "
              f"{sum(e <= 1e-3 for e in errors)} |")
    table.report(args.report)


if __name__ == "__main__":
    main()
