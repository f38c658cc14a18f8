"""ViSP's photometric scene (experiments/photometric.yaml) from ViSP's own start, every method:
moves, frames and the end pose's errors against the start-target distance.

    python benchmarks/photometric.py [--report F.md]

ViSP's own photometric servo is not run here (it needs Debian's libvisp-dev and a C++ build);
its example stops when the summed squared intensity error falls under 10,000 or after 400
iterations (the ``-n`` default).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from uvs.bench.published import Table
from uvs.bench.trials import with_method
from uvs.runs.run import run_spec
from uvs.spec.schema import load_spec

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--report")
    args = ap.parse_args()
    spec, _ = load_spec(ROOT / "experiments/photometric.yaml")
    table = Table("| photometric, ViSP's start, projective appearance | status | moves | "
                  "frames | position error (of the distance) | orientation error |",
                  "| --- | --- | --- | --- | --- | --- |")
    table.seeds.append(str(spec.seed))
    for method in ("broyden", "calibration", "perturbation"):
        r = run_spec(with_method(spec, method))
        share = r.position_error / r.start_distance
        table.add(f"| {method} | {r.outcome.status} | {r.outcome.moves} | {r.outcome.frames} "
                  f"| {r.position_error:.3g} ({100 * share:.2f}%) | "
                  f"{r.orientation_error:.3g} deg |")
    table.report(args.report)


if __name__ == "__main__":
    main()
