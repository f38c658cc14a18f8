"""Frames a run spends against the frames the information bound needs for the same success.

For each noise level the bench's own seeded starts are servoed (``--method``, with
``servo.damping`` as ``--damping`` says), and the median camera frames a run measured (every
frame it looked at: sweeps, steps, settling, averaged frames) is set beside the fewest frames
at the target with which an unbiased estimator reaches the same success rate, by the
Cramer-Rao bound of ``benchmarks/precision_bound.py`` (the bench's tolerances, its starts'
distances; a measured 100% against the bound's 99%). The ratio says how far a run is from
using its frames as well as they can be used. Ground truth is used for the bound only
(evaluation, never control).

    python benchmarks/frames_bound.py [--spec experiments/fig3a.yaml] [--appearance affine]
        [--noise 0.5,1,2] [--starts 100] [--method broyden] [--damping measured] [--jobs 2]
        [--report docs/reports/N.md]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from uvs.bench.executors import run_jobs
from uvs.bench.intervals import wilson
from uvs.bench.published import Table
from uvs.bench.trials import make_jobs, with_method
from uvs.spec.schema import load_spec, with_appearance

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))  # run by path, or again by tools/reports.py

from precision_bound import (  # noqa: E402
    add_bound_options,
    frames_for,
    one_frame_covariance,
    start_distances,
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=str(ROOT / "experiments/fig3a.yaml"))
    ap.add_argument("--appearance", default="affine")
    ap.add_argument("--noise", default="0.5,1,2")
    ap.add_argument("--starts", type=int, default=100)
    ap.add_argument("--method", default="broyden")
    ap.add_argument("--damping", default="measured", choices=("frame", "measured"))
    ap.add_argument("--jobs", type=int, default=1)
    add_bound_options(ap)
    args = ap.parse_args()
    spec, _ = load_spec(args.spec)
    spec = with_method(with_appearance(spec, args.appearance, args.spec), args.method,
                       damping=args.damping)
    table = Table("| spec | appearance | method | damping | noise px | runs | success | median "
                  "frames a run | bound frames for that success | ratio |",
                  "| --- " * 10 + "|")
    table.seeds.append(f"{spec.seed} ({spec.name}, {args.appearance})")
    rng = np.random.default_rng(spec.seed)
    distances = start_distances(spec, args.starts)
    for noise in (float(v) for v in args.noise.split(",")):
        trials = run_jobs(make_jobs(spec, [args.method], [noise], args.starts), jobs=args.jobs)
        ok = sum(t.success for t in trials)
        low, high = wilson(ok, len(trials))
        frames = float(np.median([t.frames for t in trials]))
        cov, _sv, _norm = one_frame_covariance(spec, noise, args.samples)
        errors = rng.multivariate_normal(np.zeros(6), cov, args.draws)
        # a measured 100% is set against the bound's 99%: its 100% is the far tail of the draws
        bound = frames_for(min(ok / len(trials), 0.99), errors, distances)
        table.add(f"| {spec.name} | {args.appearance} | {args.method} | {args.damping} | "
                  f"{noise:g} | {len(trials)} | {100 * ok / len(trials):.0f}% "
                  f"({100 * low:.0f}-{100 * high:.0f}) | {frames:.0f} | {bound:.0f} | "
                  f"{frames / bound:.1f}x |")
    table.add(f"\nA run's frames: every camera frame it measured, the median over the "
              f"{args.starts} seeded starts; the bound's: the fewest frames at the target whose "
              f"Cramer-Rao pose error reaches the run's success rate over the same starts' "
              f"distances (omega's covariance from {args.samples} noisy frames, {args.draws} "
              f"pose-error draws per start).")
    table.report(args.report)


if __name__ == "__main__":
    main()
