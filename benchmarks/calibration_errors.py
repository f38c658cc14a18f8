"""What "uncalibrated" buys: every method, and the calibrated IBVS baseline, under lens
distortion, an unknown camera mounting, actuator errors and wrong calibration beliefs.

    python benchmarks/calibration_errors.py [--spec experiments/fig3a.yaml] [--starts 100]
                                            [--jobs 2] [--report docs/reports/NAME.md]

Each row is one change to the spec (a ``uvs bench --sweep`` value), run from the same seeded
starts for broyden, calibration, perturbation and ibvs, noise-free; prints a Markdown table of
success (within 1% of the start-target distance and 1 degree), median moves and median final
position error (fraction of the start-target distance) and orientation error; ``--report``
writes it for the documentation.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from uvs.bench.executors import run_jobs
from uvs.bench.published import Table
from uvs.bench.trials import make_jobs, random_starts
from uvs.spec.schema import load_spec
from uvs.spec.variants import variants

ROOT = Path(__file__).resolve().parents[1]
METHODS = ["broyden", "calibration", "perturbation", "ibvs"]
# a mounting rotation about one seeded axis (0.57, -0.62, 0.54), as XYZ Euler degrees
MOUNT = {5: [2.777, -3.163, 2.623], 15: [7.938, -9.839, 7.445], 30: [14.855, -20.552, 13.751]}
ROWS = [
    ("calibrated truth (no error)", None, None),
    ("distortion k1 = -0.15", "camera.distortion", [-0.15, 0, 0, 0, 0]),
    ("distortion k1 = -0.3", "camera.distortion", [-0.3, 0, 0, 0, 0]),
    ("mount rotated 5 deg", "robot.mount_rotation", MOUNT[5]),
    ("mount rotated 15 deg", "robot.mount_rotation", MOUNT[15]),
    ("mount rotated 30 deg", "robot.mount_rotation", MOUNT[30]),
    ("actuator scale errors 10%", "robot.actuation.scale_error",
     [0.1, -0.1, 0.1, -0.1, 0.1, -0.1]),
    ("actuator scale errors 30%", "robot.actuation.scale_error",
     [0.3, -0.3, 0.3, -0.3, 0.3, -0.3]),
    ("actuation noise 2%", "robot.actuation.noise", 0.02),
    ("actuation noise 5%", "robot.actuation.noise", 0.05),
    ("backlash 1% of the step limit", "robot.actuation.backlash",
     [0.01, 0.01, 0.01, 0.1, 0.1, 0.1]),
    ("ibvs believes f 20% long", "servo.ibvs.focal_length", 960.0),
    ("ibvs believes f 50% long", "servo.ibvs.focal_length", 1200.0),
    ("ibvs with target-view depths", "servo.ibvs.depth", "target"),
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=str(ROOT / "experiments/fig3a.yaml"))
    ap.add_argument("--starts", type=int, default=100)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--report", help="write the table to this Markdown report as well")
    args = ap.parse_args()
    base, _ = load_spec(args.spec)
    print(f"{base.name}, {args.starts} starts, noise-free; success (median moves, median "
          f"position error / distance, median orientation error deg)\n")
    table = Table("| condition | " + " | ".join(m + (" (calibrated)" if m == "ibvs" else "")
                                                for m in METHODS) + " |",
                  "|" + " --- |" * (len(METHODS) + 1))
    table.seeds.append(str(base.seed))
    for name, key, value in ROWS:
        spec = base if key is None else variants(base, [(key, [value])])[0][1]
        methods = ["ibvs"] if key is not None and key.startswith("servo.ibvs") else METHODS
        trials = run_jobs(make_jobs(spec, methods, [0.0], args.starts), jobs=args.jobs)
        target = spec.cam2world("target")[:3, 3]
        distance = np.array([np.linalg.norm(p[:3, 3] - target)
                             for p in random_starts(spec, args.starts, rng=spec.seed)])
        cells = []
        for m in METHODS:
            ts = [t for t in trials if t.method == m]
            if not ts:
                cells.append("")
                continue
            rel = np.array([t.position_error for t in ts]) / distance[[t.start for t in ts]]
            cells.append(f"{100 * np.mean([t.success for t in ts]):.0f}% "
                         f"({np.median([t.moves for t in ts]):.0f}, {np.median(rel):.1e}, "
                         f"{np.median([t.orientation_error for t in ts]):.2g})")
        table.add(f"| {name} | " + " | ".join(cells) + " |")
    table.report(args.report)


if __name__ == "__main__":
    main()
