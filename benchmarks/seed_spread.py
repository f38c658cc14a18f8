"""Does a noisy bench row hang on the spec's seed? One row (spec, method, noise) under several
spec seeds: each seed's success rate with its 95% Wilson interval, and whether every rate lies
inside every other seed's interval.

    python benchmarks/seed_spread.py [--spec experiments/fig3a.yaml] [--method broyden]
        [--noise 2] [--starts 60] [--seeds 0,1,2,3,4] [--jobs 2] [--report docs/reports/N.md]

The seconds each seed took go to stderr, not into the table: a report says what the code gives.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from uvs.bench.executors import run_jobs
from uvs.bench.intervals import median_interval, wilson
from uvs.bench.published import Table
from uvs.bench.trials import make_jobs
from uvs.spec.schema import load_spec

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--spec", default=str(ROOT / "experiments/fig3a.yaml"))
    ap.add_argument("--method", default="broyden")
    ap.add_argument("--noise", type=float, default=2.0)
    ap.add_argument("--starts", type=int, default=60)
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--report", help="write the table to this Markdown report as well")
    args = ap.parse_args()
    spec, _ = load_spec(args.spec)
    print(f"{Path(args.spec).name}, {args.method}, {args.noise:g} px, {args.starts} starts; "
          f"success within 2% of the start-target distance and 1 deg")
    table = Table("| spec seed | success (95% Wilson) | median moves (95% bootstrap) |",
                  "| --- | --- | --- |")
    rates = {}
    for seed in (int(s) for s in args.seeds.split(",")):
        t0 = time.perf_counter()
        seeded = spec.model_copy(update={"seed": seed})
        trials = run_jobs(make_jobs(seeded, [args.method], [args.noise], args.starts),
                          jobs=args.jobs)
        ok = sum(t.success for t in trials)
        low, high = wilson(ok, len(trials))
        m_low, m_high = median_interval([t.moves for t in trials])
        rates[seed] = (ok / len(trials), low, high)
        table.seeds.append(str(seed))
        table.add(f"| {seed} | {100 * ok / len(trials):.0f}% ({100 * low:.0f}-{100 * high:.0f})"
                  f" | {np.median([t.moves for t in trials]):.0f} ({m_low:.0f}-{m_high:.0f}) |")
        print(f"seed {seed}: {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    outside = [(a, b) for a, (r, _lo, _hi) in rates.items()
               for b, (_r, lo, hi) in rates.items() if not lo <= r <= hi]
    table.add("\n" + ("Every rate lies inside every other seed's interval." if not outside else
                       "Rates outside another seed's interval (seed, interval's seed): "
                       + ", ".join(f"{a} in {b}'s" for a, b in outside) + "."))
    table.report(args.report)


if __name__ == "__main__":
    main()
