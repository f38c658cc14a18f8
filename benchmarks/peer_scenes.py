"""The published peer scenes side by side: every method, the calibrated IBVS baseline included,
from each spec's own start, at the spec's tolerance and at a tight one.

    python benchmarks/peer_scenes.py [--specs experiments/rvc3.yaml,experiments/visp-4pts.yaml]
                                     [--tight 1e-8] [--appearance projective]
                                     [--field-of-view bounded] [--methods perturbation,...]
                                     [--report docs/reports/peer-scenes.md]

Prints moves, path ratio, final position error (fraction of the start-target distance) and
orientation error per scene, method and tolerance. Noise-free runs: one run each is the figure.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from uvs.bench.published import Table
from uvs.bench.trials import run_baseline, with_method
from uvs.runs.run import Start, run_spec
from uvs.spec.schema import load_spec, with_appearance

ROOT = Path(__file__).resolve().parents[1]
METHODS = ("broyden", "calibration", "perturbation", "ibvs")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--specs", default="experiments/rvc3.yaml,experiments/visp-4pts.yaml")
    ap.add_argument("--tight", type=float, default=1e-8)
    ap.add_argument("--appearance", choices=["affine", "projective"], default=None,
                    help="override the specs' appearance for the uncalibrated methods")
    ap.add_argument("--field-of-view", choices=["unbounded", "bounded"], default=None,
                    help="override the specs' field of view (bounded: landmarks must stay in "
                    "the image, and the uncalibrated methods keep them in view)")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--report", help="also write the table as a Markdown report (.md)")
    args = ap.parse_args()
    table = Table("| scene | method | tolerance | status | moves | path ratio | pos. err / "
                  "distance | ori. err (deg) |", "|" + " --- |" * 8)
    for path in args.specs.split(","):
        spec, _ = load_spec(ROOT / path)
        table.seeds.append(f"{spec.seed} ({spec.name})")
        spec = with_appearance(spec, args.appearance)
        if args.field_of_view:
            spec = spec.model_copy(update={"camera": spec.camera.model_copy(
                update={"field_of_view": args.field_of_view})})
        for tolerance in (spec.servo.tolerance, args.tight):
            for method in args.methods.split(","):
                tuned = with_method(spec, method, tolerance=tolerance, max_moves=3000)
                if method == "ibvs":
                    result = run_baseline(tuned, Start(spec.cam2world("start"), pixel_noise=0.0))
                else:
                    result = run_spec(tuned)
                label = "ibvs (calibrated)" if method == "ibvs" else method
                table.add(f"| {spec.name} | {label} | {tolerance:g} | "
                          f"{result.outcome.status} | {result.outcome.moves} | "
                          f"{result.path_ratio:.3f} | "
                          f"{result.position_error / result.start_distance:.2e} | "
                          f"{result.orientation_error:.3g} |")
    table.report(args.report)


if __name__ == "__main__":
    main()
