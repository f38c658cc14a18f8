"""Servo methods from the same seeded start poses around the fig3 target: prints a table.

    python benchmarks/servo_methods.py [--starts 50] [--spec experiments/fig3a.yaml ...]
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from uvs.bench.trials import random_starts, summarise, trial
from uvs.spec.schema import load_spec

ROOT = Path(__file__).resolve().parents[1]


def _job(args):
    spec_path, method, index, start, noise, tol, features = args
    spec, _ = load_spec(spec_path)
    if features:
        spec = spec.model_copy(update={"features": features})
    return trial(spec, method, index, start, noise, tol)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--spec", nargs="+", default=[str(ROOT / "experiments/fig3a.yaml"),
                                                  str(ROOT / "experiments/fig3b.yaml")])
    ap.add_argument("--starts", type=int, default=50)
    ap.add_argument("--methods", default="calibration,perturbation,broyden")
    ap.add_argument("--noise", default="0")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--features", choices=["points", "contours"], default=None,
                    help="override the specs' features")
    ap.add_argument("--aim", type=float, default=0.5,
                    help="the start camera looks at the landmarks +- this much per axis")
    args = ap.parse_args()
    print(f"features: {args.features or 'as in the specs'}; success within 1% of the "
          f"start-target distance noise-free, 2% with noise, and under 1 degree")
    print(f"{'spec':8} {'method':13} {'noise':>5} {'success':>8} {'med moves':>9} "
          f"{'p90':>6} {'path':>6} {'pos err':>9} {'ori err':>8} {'time s':>7}")
    with ProcessPoolExecutor(args.jobs) as pool:
        for spec_path in args.spec:
            spec, _ = load_spec(spec_path)
            starts = random_starts(spec, args.starts, aim=args.aim, rng=spec.seed)
            for noise in [float(n) for n in args.noise.split(",")]:
                tol = 0.01 if noise == 0 else 0.02
                for method in args.methods.split(","):
                    t0 = time.perf_counter()
                    jobs = [(spec_path, method, i, s, noise, tol, args.features)
                            for i, s in enumerate(starts)]
                    trials = list(pool.map(_job, jobs))
                    s = summarise(trials)
                    print(f"{spec.name:8} {method:13} {noise:5.2g} {s['success']:8.0%} "
                          f"{s['median_moves']:9.0f} {s['p90_moves']:6.0f} "
                          f"{s['median_path_ratio']:6.3f} {s['median_position_error']:9.2g} "
                          f"{s['median_orientation_error']:8.2g} "
                          f"{time.perf_counter() - t0:7.1f}", flush=True)


if __name__ == "__main__":
    main()
