"""How fast uvs is on this machine now: a realistic camera frame (render and track), a
realistic run as a whole process, and logged moves a second with contours and with points.
Medians of several runs; a report of times (``--report``), measured again when written and
never compared, since times differ from one run and machine to the next.

    python benchmarks/speed.py [--repeats 3] [--report docs/reports/NAME.md]

Rows: ``frame_profile.timed_run`` over the whole fig3a-realistic run (each frame's render +
track, no profiler); ``uvs run SPEC --no-log`` as a child process, start-up included;
``move_cost.once`` (render, features, servo and the MCAP log) for each method, the range over
the methods of their medians, and each method's move split into its stages (the simulator's
frame, the features, the controller's own decision, the simulated robot, the log; medians).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from frame_profile import timed_run  # noqa: E402
from move_cost import once  # noqa: E402

from uvs.bench.published import Table  # noqa: E402
from uvs.spec.schema import load_spec  # noqa: E402

METHODS = ("calibration", "perturbation", "broyden")


def frame_ms(repeats: int) -> tuple[float, int, int]:
    """Median ms of a fig3a-realistic frame's render + track, over ``repeats`` whole runs."""
    spec, _ = load_spec(ROOT / "experiments/fig3a-realistic.yaml")
    spec = spec.model_copy(update={"servo": spec.servo.model_copy(update={"max_moves": 3000})})
    medians, moves, frames = [], 0, 0
    for _ in range(repeats):
        times, _seconds, moves, frames = timed_run(spec)
        medians.append(1e3 * statistics.median(times))
    return statistics.median(medians), moves, frames


def process_seconds(spec: str, repeats: int) -> float:
    """Median wall time of ``uvs run SPEC --no-log`` as a child process."""
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "uvs.cli.commands", "run", str(ROOT / spec),
                        "--no-log"], check=True, capture_output=True, cwd=ROOT)
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


STAGES = ("frame_ms", "features_ms", "controller_ms", "world_ms", "render_ms", "log_ms")


def logged_moves(spec_path: str, repeats: int) -> dict[str, dict[str, float]]:
    """Per method, the median over ``repeats`` runs of each of ``move_cost.once``'s figures."""
    spec, text = load_spec(ROOT / spec_path)
    out = {}
    for m in METHODS:
        rows = [once(spec, text, m) for _ in range(repeats)]
        out[m] = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--report", help="write the table to this Markdown report as well")
    args = ap.parse_args()
    r = args.repeats
    table = Table(f"| measured (medians of {r} runs) | now |", "| --- | --- |", timed=True)
    ms, moves, frames = frame_ms(r)
    table.add(f"| a fig3a-realistic frame, render + track | {ms:.2f} ms ({moves} moves, "
              f"{frames} frames) |")
    for spec in ("experiments/fig3a-realistic.yaml", "experiments/fig4-realistic.yaml"):
        table.add(f"| `uvs run {spec} --no-log`, whole process | "
                  f"{process_seconds(spec, r):.2f} s |")
    split = []
    for label, spec in (("contours", "experiments/fig3a-contours.yaml"),
                        ("points", "experiments/fig3a.yaml")):
        per = logged_moves(spec, r)
        rates = [v["moves_per_s"] for v in per.values()]
        table.add(f"| {label}, logging on (`{spec}`, {', '.join(METHODS)}) | "
                  f"{min(rates):.0f}-{max(rates):.0f} moves/s |")
        for m, v in per.items():
            split.append(f"| {label}, {m}: frame / features / controller / robot / "
                         f"logged image / log, ms a move | "
                         + " / ".join(f"{v[k]:.3f}" for k in STAGES)
                         + f" (of {v['total_ms']:.3f}; logging "
                         f"{100 * (v['log_ms'] + v['render_ms']) / v['total_ms']:.0f}%) |")
    for line in split:
        table.add(line)
    table.seeds.append(", ".join(sorted({str(load_spec(ROOT / s)[0].seed) for s in (
        "experiments/fig3a-realistic.yaml", "experiments/fig4-realistic.yaml",
        "experiments/fig3a-contours.yaml", "experiments/fig3a.yaml")})))
    table.report(args.report)


if __name__ == "__main__":
    main()
