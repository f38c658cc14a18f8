"""How well can any controller end, given the frames it looks at? The Cramer-Rao bound of the
camera pose at the target from point features, turned into the success rate of a bench.

At the target pose the appearance omega (affine or projective, as the spec has it) is measured
with pixel noise: its covariance ``S`` comes from ``--samples`` noisy frames, its Jacobian ``J``
with respect to the camera's own motion (tx, ty, tz in scene units, rx, ry, rz in degrees)
from central differences of the noise-free projection. One frame's Fisher information is
``J^T S^-1 J``; N frames averaged give ``C / N`` with ``C`` its inverse. An unbiased
estimator that ends at the target after looking at N frames there cannot do better.

The success rate is the bench's (position error within 2% of the start-target distance and
orientation error under 1 degree) over the bench's own seeded starts (``--starts`` of them),
with the pose error drawn from ``N(0, C / N)``: the best any controller could score from N
frames. Ground truth (the scene's geometry) is used throughout: this is evaluation, never
control.

    python benchmarks/precision_bound.py [--spec experiments/fig3a.yaml ...]
        [--appearance affine,projective] [--noise 0.5,1,2] [--frames 1,64,512] [--starts 200]
        [--report docs/reports/N.md]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from uvs.bench.published import Table
from uvs.bench.trials import random_starts
from uvs.geometry import motion
from uvs.runs.run import make_scene
from uvs.spec.schema import load_spec, with_appearance

ROOT = Path(__file__).resolve().parents[1]
STEPS = np.array([1e-5] * 3 + [1e-4] * 3)  # central-difference steps: units, degrees
RATES = (0.90, 0.98, 0.99)


def one_frame_covariance(spec, pixel_noise: float,
                         samples: int) -> tuple[np.ndarray, np.ndarray, float]:
    """(6, 6) ``C``, the pose covariance of one frame's efficient estimate at the target; the
    singular values of the Jacobian in axis units of the spec's perturbation sizes (omega's
    change in a perturbation-sized move, as the servo scales it); one frame's noise in
    |omega| (the norm of its rows' standard deviations, as the servo measures it). omega is
    the scene's own measurement (uvs.world.sim.Scene.measure), noise-free for the Jacobian."""
    target = spec.cam2world("target")
    clean, noisy = make_scene(spec, pixel_noise=0.0), make_scene(spec, pixel_noise=pixel_noise)
    jac = np.column_stack([
        (clean.measure(target @ motion(*np.split(h * e, 2))).omega
         - clean.measure(target @ motion(*np.split(-h * e, 2))).omega) / (2 * h)
        for h, e in zip(STEPS, np.eye(6), strict=True)])
    draws = np.array([noisy.measure(target).omega for _ in range(samples)])
    cov = np.cov(draws.T)
    fisher = jac.T @ np.linalg.solve(cov, jac)
    p = spec.servo.perturbation
    scaled = jac * np.r_[[p.translation] * 3, [p.rotation] * 3]
    return (np.linalg.inv(fisher), np.linalg.svd(scaled, compute_uv=False),
            float(np.sqrt(np.trace(cov))))


def success(errors: np.ndarray, distances: np.ndarray, frames: float) -> float:
    """The share of (start, error draw) pairs within the bench's tolerances after ``frames``."""
    position = np.linalg.norm(errors[:, :3], axis=1) / np.sqrt(frames)
    angle = np.linalg.norm(errors[:, 3:], axis=1) / np.sqrt(frames)
    within = (position[None, :] <= 0.02 * distances[:, None]) & (angle[None, :] < 1.0)
    return float(within.mean())


def frames_for(rate: float, errors: np.ndarray, distances: np.ndarray) -> float:
    """The fewest frames (bisection on a continuous N) whose bound reaches ``rate``."""
    lo, hi = 1.0, 1.0
    while success(errors, distances, hi) < rate:
        lo, hi = hi, hi * 2
        if hi > 1e7:
            return float("inf")
    if success(errors, distances, lo) >= rate:
        return lo
    for _ in range(40):
        mid = np.sqrt(lo * hi)
        lo, hi = (lo, mid) if success(errors, distances, mid) >= rate else (mid, hi)
    return hi


def add_bound_options(ap: argparse.ArgumentParser) -> None:
    """The bound's sampling options, and --report (this script's and frames_bound.py's)."""
    ap.add_argument("--samples", type=int, default=4000, help="noisy frames for omega's "
                    "covariance at each noise level")
    ap.add_argument("--draws", type=int, default=4000, help="pose-error draws per start")
    ap.add_argument("--report", help="write the table to this Markdown report as well")


def start_distances(spec, starts: int) -> np.ndarray:
    """The start-target distances of the bench's first ``starts`` seeded starts."""
    target = spec.cam2world("target")[:3, 3]
    return np.array([np.linalg.norm(p[:3, 3] - target)
                     for p in random_starts(spec, starts, rng=spec.seed)])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    # fig3b is fig3a's landmark, target and starts with fixation: the frames tell the same
    ap.add_argument("--spec", nargs="+", default=[str(ROOT / "experiments/fig3a.yaml")])
    ap.add_argument("--appearance", default="affine,projective",
                    help="appearances, comma-separated (affine, projective)")
    ap.add_argument("--noise", default="0.5,1,2")
    ap.add_argument("--frames", default="1,64,512", help="frames whose bound success is shown")
    ap.add_argument("--starts", type=int, default=200)
    add_bound_options(ap)
    args = ap.parse_args()
    frames = [int(f) for f in args.frames.split(",")]
    table = Table(
        "| spec | appearance | noise px | one frame: position std | one frame: orientation std "
        "(deg) | one frame: noise in abs(omega) | Jacobian's singular values a perturbation | "
        + " | ".join(f"bound success, {n} frames" for n in frames) + " | "
        + " | ".join(f"frames for {100 * r:.0f}%" for r in RATES) + " |",
        "| --- " * (7 + len(frames) + len(RATES)) + "|")
    for path, appearance in ((p, a) for p in args.spec for a in args.appearance.split(",")):
        spec, _ = load_spec(path)
        spec = with_appearance(spec, appearance, path)
        table.seeds.append(f"{spec.seed} ({spec.name}, {appearance})")
        rng = np.random.default_rng(spec.seed)
        distances = start_distances(spec, args.starts)
        for noise in (float(v) for v in args.noise.split(",")):
            cov, sv, noise_norm = one_frame_covariance(spec, noise, args.samples)
            errors = rng.multivariate_normal(np.zeros(6), cov, args.draws)
            table.add(
                f"| {spec.name} | {spec.appearance} | {noise:g} | "
                f"{np.sqrt(np.trace(cov[:3, :3])):.3g} | {np.sqrt(np.trace(cov[3:, 3:])):.3g} | "
                f"{noise_norm:.3g} | {sv.min():.2g}-{sv.max():.2g} | "
                + " | ".join(f"{100 * success(errors, distances, n):.0f}%" for n in frames)
                + " | " + " | ".join(f"{frames_for(r, errors, distances):.0f}" for r in RATES)
                + " |")
    table.add(f"\nStart-target distances: the bench's {args.starts} seeded starts of each spec; "
              f"omega's covariance from {args.samples} noisy frames at the target; "
              f"{args.draws} pose-error draws per start.")
    table.report(args.report)


if __name__ == "__main__":
    main()
