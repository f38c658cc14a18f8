"""uvs against ViSP's photometric visual servoing on the same scene, side by side: the picture,
plane, camera, target and start of experiments/photometric.yaml, ViSP's servo built from
Debian's ``libvisp-dev`` (``benchmarks/peer_photometric.cpp``), uvs's broyden from its spec.
For each: the iterations (ViSP, one velocity command an image) or moves (uvs, look-then-move)
until the camera is first within 1% of the start-target distance and 1 degree of the target,
and the wall time of one.

    apt-get install libvisp-dev visp-images-data   # ViSP 3.5 and its images, Debian 12
    python benchmarks/peer_photometric.py [--iterations 3000] [--report F.md]

Scenes: uvs's (its poster on the plane's central 0.3 x 0.215 m); with ViSP's images, ViSP's
Klimt on that patch, and ViSP's own example (the Klimt on the whole plane, filling the image,
where uvs, which aligns whole patches, is not run). Without ViSP (no ``pkg-config visp``) it
says so and exits 0: the peer is optional.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from uvs.bench.published import Table
from uvs.runs.run import Run
from uvs.spec.schema import load_spec

ROOT = Path(__file__).resolve().parents[1]


def build(tmp: Path) -> Path | None:
    """The peer's binary, compiled against ViSP (None: no ViSP here)."""
    if shutil.which("pkg-config") is None or subprocess.run(
            ["pkg-config", "--exists", "visp"]).returncode != 0:
        return None
    flags = subprocess.run(["pkg-config", "--cflags", "--libs", "visp"], capture_output=True,
                           text=True, check=True).stdout.split()
    out = tmp / "peer_photometric"
    subprocess.run(["g++", "-O2", "-std=c++17", str(ROOT / "benchmarks/peer_photometric.cpp"),
                    "-o", str(out), *flags], check=True)
    return out


def uvs_run(spec) -> tuple[int, int, float, float, float]:
    """uvs's broyden from the spec's start: the move first within 1% and 1 deg (-1: never),
    the moves made, the end's errors and the median ms a move."""
    from uvs.geometry import position_error, rotation_angle_deg

    run = Run(spec, render=False)
    distance = position_error(run.start2world, run.target2world)
    reached, times = -1, []
    t0 = time.perf_counter()
    for move in run.moves():
        times.append(1e3 * (time.perf_counter() - t0))
        t0 = time.perf_counter()
        if reached < 0 and move.move > 0 and \
                position_error(run.pose(), run.target2world) < 0.01 * distance and \
                rotation_angle_deg(run.pose(), run.target2world) < 1.0:
            reached = move.move
    assert run.result is not None
    return (reached, run.result.outcome.moves, run.result.position_error,
            run.result.orientation_error, float(np.median(times[1:])))


KLIMT = Path("/usr/share/visp-images-data/ViSP-images/Klimt/Klimt.pgm")  # visp-images-data


def peer(binary: Path, texture: str, half: tuple[float, float], iterations: int,
         tmp: Path) -> list[str]:
    """ViSP's servo on ``texture`` spanning a plane of half sizes ``half``: reached, made,
    position error, orientation error, ms an iteration."""
    pgm = tmp / "texture.pgm"
    cv2.imwrite(str(pgm), cv2.imread(texture, cv2.IMREAD_GRAYSCALE))
    out = subprocess.run([str(binary), str(pgm), f"{half[0]:.6g}", f"{half[1]:.6g}",
                          str(iterations)], capture_output=True, text=True, check=True)
    return out.stdout.split()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=3000)
    ap.add_argument("--report")
    args = ap.parse_args()
    spec, _ = load_spec(ROOT / "experiments/photometric.yaml")
    xy = np.array(spec.landmarks[0].vertices, float)
    centre = tuple(float(v) for v in np.abs(xy).max(axis=0))
    poster = spec.landmarks[0].texture
    assert poster is not None
    scenes = [("uvs's: its poster on the plane's central 0.3 x 0.215 m", poster, centre)]
    if KLIMT.is_file():  # ViSP's own picture (Debian's visp-images-data)
        scenes += [("ViSP's Klimt on the central 0.3 x 0.215 m", str(KLIMT), centre),
                   ("ViSP's own: its Klimt on the whole 0.6 x 0.43 m plane", str(KLIMT),
                    (0.3, 0.215))]
    table = Table("| photometric scene, from ViSP's start | servo | first within 1% and 1 deg "
                  "| made | end position error | end orientation error | ms each |",
                  "| --- | --- | --- | --- | --- | --- | --- |", timed=True)
    table.seeds.append(str(spec.seed))
    with tempfile.TemporaryDirectory() as tmp:
        binary = build(Path(tmp))
        if binary is None:
            print("no ViSP here (pkg-config visp): apt-get install libvisp-dev")
            return
        for label, texture, half in scenes:
            reached, made, pos, ori, ms = peer(binary, texture, half, args.iterations,
                                               Path(tmp))
            table.add(f"| {label} | ViSP 3.5 photometric (calibrated), iterations | "
                      f"{reached if int(reached) > 0 else 'never'} | {made} | "
                      f"{float(pos):.3g} m | {float(ori):.3g} deg | {float(ms):.2f} |")
            if half != centre:
                table.add(f"| {label} | uvs: not run (the picture fills the image and leaves "
                          f"it from the start; uvs aligns whole patches) | | | | | |")
                continue
            lm = spec.landmarks[0].model_copy(update={"texture": texture})
            u = uvs_run(spec.model_copy(update={"landmarks": [lm]}))
            table.add(f"| {label} | uvs broyden, features: texture (blind), moves | "
                      f"{u[0] if u[0] > 0 else 'never'} | {u[1]} | {u[2]:.3g} m | "
                      f"{u[3]:.3g} deg | {u[4]:.2f} |")
    table.report(args.report)


if __name__ == "__main__":
    sys.exit(main())
