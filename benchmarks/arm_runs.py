"""The arms' own experiments, one run each from the spec's start, for every method: the table
of the arm page (docs/arms.md).

    python benchmarks/arm_runs.py [--specs experiments/fig4.yaml,...] [--methods broyden,...]
                                  [--report docs/reports/scorbot.md]

Prints status, moves, position error (in the spec's length unit and as a share of the
start-target distance) and orientation error per spec and method. Noise-free runs from the
spec's own start: one run each is the figure.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from uvs.bench.published import Table
from uvs.bench.trials import with_method
from uvs.runs.run import run_spec
from uvs.spec.schema import load_spec

ROOT = Path(__file__).resolve().parents[1]
SCORBOT = ",".join(f"experiments/{n}.yaml" for n in
                   ("fig4", "fig4-cartesian", "fig5a", "fig5a-cartesian", "fig5b",
                    "fig5b-cartesian"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--specs", default=SCORBOT)
    ap.add_argument("--methods", default="broyden,calibration,perturbation")
    ap.add_argument("--report", help="also write the table as a Markdown report (.md)")
    args = ap.parse_args()
    table = Table("| spec | method | status | moves | position error | / distance "
                  "| orientation (deg) |", "|" + " --- |" * 7)
    for path in args.specs.split(","):
        spec, _ = load_spec(ROOT / path)
        table.seeds.append(f"{spec.seed} ({spec.name})")
        for method in args.methods.split(","):
            r = run_spec(with_method(spec, method))
            table.add(f"| {spec.name} | {method} | {r.outcome.status} | {r.outcome.moves} | "
                      f"{r.position_error:.3g} | {100 * r.position_error / r.start_distance:.3g}%"
                      f" | {r.orientation_error:.3g} |")
    table.report(args.report)


if __name__ == "__main__":
    main()
