"""A large bench's wall time on each executor: in this process, ``--jobs 2`` local processes,
and a Dask LocalCluster of two single-threaded worker processes (``--scheduler local``), on the
same jobs, with a check that all give the same trials. Prints medians of ``--repeats`` runs,
interleaved so that the machine's drift falls on every executor alike.

    python benchmarks/bench_scale.py [--starts 10000] [--repeats 3] [--serial]
                                     [--spec experiments/fig3a.yaml] [--report F.md]

The times include what ``uvs bench`` spends around the jobs (making them, starting workers or
the cluster), not the table and plots.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from uvs.bench.executors import run_jobs
from uvs.bench.published import Table
from uvs.bench.trials import make_jobs
from uvs.spec.schema import load_spec

ROOT = Path(__file__).resolve().parents[1]


def timed(spec, starts: int, **where) -> tuple[float, list]:
    start = time.perf_counter()
    work = make_jobs(spec, ["broyden"], [0.0], starts)
    trials = run_jobs(work, **where)
    return time.perf_counter() - start, trials


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default="experiments/fig3a.yaml")
    ap.add_argument("--starts", type=int, default=10_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--serial", action="store_true", help="time one process as well")
    ap.add_argument("--report")
    args = ap.parse_args()
    spec, _ = load_spec(ROOT / args.spec)
    executors = {"--jobs 2": {"jobs": 2}, "--scheduler local (Dask, 2 workers)":
                 {"scheduler": "local"}}
    if args.serial:
        executors = {"one process": {"jobs": 1}, **executors}
    table = Table(f"| {args.spec}, broyden, noise-free, {args.starts} starts "
                  f"(median of {args.repeats}) | wall time | against --jobs 2 | trials/s |",
                  "| --- | --- | --- | --- |", timed=True)
    table.seeds.append(str(spec.seed))
    times: dict[str, list[float]] = {name: [] for name in executors}
    reference = None
    for _ in range(args.repeats):
        for name, where in executors.items():
            seconds, trials = timed(spec, args.starts, **where)
            times[name].append(seconds)
            rows = list(map(repr, trials))
            if reference is None:
                reference = rows
            elif rows != reference:
                raise SystemExit(f"{name}: trials differ from the first executor's")
    base = statistics.median(times["--jobs 2"])
    for name, values in times.items():
        t = statistics.median(values)
        table.add(f"| {name} | {t:.1f} s ({min(values):.1f}-{max(values):.1f}) | "
                  f"{t / base:.2f}x | {args.starts / t:.0f} |")
    table.add(f"| the same trials from every executor | yes ({args.starts} x "
              f"{args.repeats * len(executors)} runs) | | |")
    table.report(args.report)


if __name__ == "__main__":
    main()
