"""Cost of the view-keeping step (servo.visibility) against a whole move; prints medians.

    python benchmarks/visibility_cost.py [--spec experiments/close-range.yaml] [--repeats 5]

Runs the spec (no log) with each of ``--features`` and ``--methods``, times every call of the
view-keeping code (the prediction and the shortening or bending of a move, the check of a
deliberate move, the coasting check, the judgement of the last prediction, the staleness of
the estimate) and prints, per feature kind and method, the median over the repeats of the
microseconds those calls cost a move and their share of the move's whole time (render,
features, servo).
"""

from __future__ import annotations

import argparse
import functools
import statistics
import time
from pathlib import Path

from uvs.bench.trials import with_method
from uvs.runs.run import run_spec
from uvs.servo.loop import ServoLoop
from uvs.spec.schema import load_spec

ROOT = Path(__file__).resolve().parents[1]
TIMED = ("keep_in_view", "deliberate", "coasts_in_view", "_judge_view", "staleness",
         "note_estimate")


def timed(spent: list[float]) -> None:
    """Wrap the view-keeping methods of ServoLoop so that their time adds up in ``spent``
    (the outermost call only: some call others)."""
    depth = [0]
    for name in TIMED:
        inner = getattr(ServoLoop, name)

        @functools.wraps(inner)
        def wrapper(*args, _inner=inner, **kwargs):
            depth[0] += 1
            t0 = time.perf_counter()
            try:
                return _inner(*args, **kwargs)
            finally:
                depth[0] -= 1
                if depth[0] == 0:
                    spent[0] += time.perf_counter() - t0

        setattr(ServoLoop, name, wrapper)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--spec", default=str(ROOT / "experiments/close-range.yaml"))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--features", default="points,contours")
    ap.add_argument("--methods", default="broyden,calibration,perturbation")
    args = ap.parse_args()
    spent = [0.0]
    timed(spent)
    base, _ = load_spec(args.spec)
    print("| features | method | moves | move (ms) | view-keeping (us a move) | share |")
    print("|" + " --- |" * 6)
    for features in args.features.split(","):
        for method in args.methods.split(","):
            spec = with_method(base.model_copy(update={"features": features}), method)
            per_move, share, moves = [], [], 0
            for _ in range(args.repeats):
                spent[0] = 0.0
                t0 = time.perf_counter()
                result = run_spec(spec)
                total = time.perf_counter() - t0
                moves = max(result.outcome.moves, 1)
                per_move.append(total / moves)
                share.append(spent[0] / total)
            print(f"| {features} | {method} | {moves} | "
                  f"{1e3 * statistics.median(per_move):.2f} | "
                  f"{1e6 * statistics.median(per_move) * statistics.median(share):.0f} | "
                  f"{100 * statistics.median(share):.1f}% |", flush=True)


if __name__ == "__main__":
    main()
