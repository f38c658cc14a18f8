"""No precision floor: each method to ``tolerance: 1e-8`` from each spec's own start, noise-free
points; prints the moves per method and the worst pose error over the methods (the table in
docs/servo.md, "Precision"; tests/test_servo_methods.py::test_no_precision_floor asserts it).

    python benchmarks/precision.py [--tolerance 1e-8] [--spec experiments/fig3a.yaml ...]
                                   [--report docs/reports/precision.md]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from uvs.bench.published import Table
from uvs.bench.trials import with_method
from uvs.runs.run import run_spec
from uvs.spec.schema import load_spec

ROOT = Path(__file__).resolve().parents[1]
METHODS = ("calibration", "perturbation", "broyden")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--spec", nargs="+", default=[
        str(ROOT / f"experiments/{name}.yaml")
        for name in ("fig3a", "fig3b", "fig3-two-landmarks")])
    ap.add_argument("--tolerance", type=float, default=1e-8)
    ap.add_argument("--report", help="also write the table as a Markdown report (.md)")
    args = ap.parse_args()
    table = Table("| spec | " + " | ".join(f"{m} moves" for m in METHODS)
                  + " | worst pose error |", "| --- | " + " | ".join("---" for _ in METHODS)
                  + " | --- |")
    for path in args.spec:
        spec, _ = load_spec(path)
        table.seeds.append(f"{spec.seed} ({spec.name})")
        moves, position, orientation = [], 0.0, 0.0
        for method in METHODS:
            result = run_spec(with_method(spec, method, tolerance=args.tolerance))
            o = result.outcome
            moves.append(f"{o.moves}" + ("" if o.status == "converged" else f" ({o.status})"))
            position = max(position, result.position_error / result.start_distance)
            orientation = max(orientation, result.orientation_error)
        table.add(f"| {spec.name} | " + " | ".join(moves)
                  + f" | {position:.2g} of the distance, {orientation:.2g} deg |")
    table.report(args.report)


if __name__ == "__main__":
    main()
