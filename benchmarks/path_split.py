"""Where a noisy run's path goes: each start's camera path split by the kind of move that made it
(the calibration sweep's deliberate moves, broyden's exciting perturbations, steps, fixation,
settling's averaging moves, the moves back after a lost frame), and by phase (before |omega|
first falls under the run's tolerance, and after), as shares of the whole path and as the
path ratio each part adds; and the frames each part measured (a move averaged at rest counts
all its frames), as shares of all the frames and as each part's frames a run.

    python benchmarks/path_split.py [--spec experiments/fig3a.yaml] [--starts 50]
        [--noise 2] [--method broyden] [--set servo.damping=measured] [--report F.md]

Evaluation only: the camera's true positions, as ``uvs bench`` measures the path ratio.
"""

from __future__ import annotations

import argparse
import statistics
from collections import defaultdict
from pathlib import Path

import numpy as np
import yaml

from uvs.bench.published import Table
from uvs.bench.trials import make_jobs, with_method
from uvs.runs.run import Run, Start
from uvs.spec.schema import load_spec, spec_from_mapping

ROOT = Path(__file__).resolve().parents[1]


def split(run: Run) -> tuple[dict[str, float], dict[str, int], float, float]:
    """Path length and frames per move kind and phase of one run; the start distance; its
    success."""
    by: dict[str, float] = defaultdict(float)
    frames: dict[str, int] = defaultdict(int)
    last = run.pose()[:3, 3].copy()
    reached = False
    tolerance = None
    for move in run.moves():
        here = run.pose()[:3, 3].copy()
        length = float(np.linalg.norm(here - last))
        last = here
        tolerance = getattr(run.controller, "tolerance", tolerance)
        label = move.kind if move.kind != "step" or not move.note else f"step ({move.note})"
        key = f"{'after' if reached else 'before'} the floor: {label}"
        by[key] += length
        frames[key] += move.frames
        if tolerance is not None and move.omega_norm < tolerance:
            reached = True
    result = run.result
    assert result is not None
    return by, frames, result.start_distance, float(result.success(0.02))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default="experiments/fig3a.yaml")
    ap.add_argument("--starts", type=int, default=50)
    ap.add_argument("--noise", type=float, default=2.0)
    ap.add_argument("--method", default="broyden")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a spec key (dotted) set to a YAML value, repeatable")
    ap.add_argument("--report")
    args = ap.parse_args()
    spec, _ = load_spec(ROOT / args.spec)
    if args.set:
        raw = spec.model_dump(mode="json", exclude_none=True)
        for item in args.set:
            key, value = item.split("=", 1)
            *parents, leaf = key.split(".")
            node = raw
            for part in parents:
                node = node.setdefault(part, {})
            node[leaf] = yaml.safe_load(value)
        spec = spec_from_mapping(raw, args.spec)
    table = Table(f"| {args.spec}, {args.method}, {args.noise:g} px, {args.starts} starts"
                  + "".join(f", {s}" for s in args.set)
                  + " | share of the path | path ratio it adds (median) | share of the frames"
                  " | frames a run (median) |",
                  "| --- | --- | --- | --- | --- |")
    table.seeds.append(str(spec.seed))
    parts: list[dict[str, float]] = []
    counts: list[dict[str, int]] = []
    ratios, wins = [], []
    for job in make_jobs(spec, [args.method], [args.noise], args.starts):
        run = Run(with_method(spec, args.method), render=False,
                  start=Start(np.array(job.start2world), pixel_noise=job.noise, stream=job.start))
        by, frames, distance, win = split(run)
        parts.append({k: v / distance for k, v in by.items()})
        counts.append(frames)
        ratios.append(sum(by.values()) / distance)
        wins.append(win)
    total = sum(sum(p.values()) for p in parts)
    all_frames = sum(sum(c.values()) for c in counts)
    for key in sorted({k for p in parts for k in p}):
        share = sum(p.get(key, 0.0) for p in parts) / total
        framed = sum(c.get(key, 0) for c in counts) / all_frames
        table.add(f"| {key} | {100 * share:.1f}% | "
                  f"{statistics.median(p.get(key, 0.0) for p in parts):.3f} | "
                  f"{100 * framed:.1f}% | {statistics.median(c.get(key, 0) for c in counts):.0f} |")
    table.add(f"| the whole path (success within 2% and 1 deg: {100 * np.mean(wins):.0f}%) | "
              f"100% | {statistics.median(ratios):.3f} | 100% | "
              f"{statistics.median(sum(c.values()) for c in counts):.0f} |")
    table.report(args.report)


if __name__ == "__main__":
    main()
