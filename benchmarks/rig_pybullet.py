"""The PyBullet arm rig (uvs.rigs.pybullet_arm) from seeded starts, and the same scene in uvs's
own simulator side by side: the rig's report of docs/rigs.md.

    python benchmarks/rig_pybullet.py [--spec experiments/rigs/pybullet-hand.yaml]
                                      [--starts 50] [--half-width 6] [--times]
                                      [--report FILE.md]

Starts: each servoed joint uniform within +-half-width degrees of the target's, seeded by the
spec's seed, redrawn until both landmarks lie whole in the start image (the same starts for
both sides). The rig side servoes through the rig with PyBullet's physics and renderer; the
uvs side builds the same arm from the same URDF (PyBullet's copy of the iiwa's), the same
camera (its field of view as a focal length), landmarks, target and starts as a uvs spec with
contours and a bounded field of view (so the view-keeping step is on, as in a rig run), and
runs uvs's simulator (exact moves, exact-coverage rendering). Success: within 1%
of the start-target distance and 1 degree, from each side's truth. ``--times`` adds each side's
median seconds a run and what uvs adds to a rig run: its own time (the run's wall time less
the rig's grab and move) over the rig's: a report of times, measured again when written, never
compared.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from uvs.bench.published import Table
from uvs.rigs.pybullet_arm import LIFT, board_outlines
from uvs.runs.rig_run import RigRun
from uvs.runs.run import run_spec
from uvs.spec.rig import load_rig_spec
from uvs.spec.schema import spec_from_mapping

ROOT = Path(__file__).resolve().parents[1]


def uvs_spec(rig, rig_spec, start: np.ndarray) -> dict:
    """The rig's scene as a uvs spec (a mapping): the arm from the same URDF."""
    import pybullet_data

    w, h = rig.size
    focal = (h / 2) / np.tan(np.radians(rig.fov / 2))
    bx, by, _bz = rig.board2world[:3, 3]
    landmarks = [{"vertices": [[float(x), float(y)] for x, y in outline],
                  "position": [float(bx), float(by), LIFT], "rotation": [0, 0, 0]}
                 for outline in board_outlines()]
    servo = rig_spec.servo.model_dump(mode="json", exclude_defaults=True)
    return {
        "name": f"{rig_spec.name}-uvs", "seed": rig_spec.seed,
        # a real camera's bounded view, and the view-keeping step on, as the rig run has it
        "camera": {"resolution": [w, h], "focal_length": float(focal),
                   "field_of_view": "bounded"},
        "landmarks": landmarks,
        "robot": {"model": "urdf", "urdf": str(Path(pybullet_data.getDataPath())
                                               / "kuka_iiwa" / "model.urdf"),
                  "base_link": "lbr_iiwa_link_0", "end_link": "lbr_iiwa_link_7",
                  "camera_mount": {"position": [0, 0, 0.03], "rotation": [0, 0, 0]}},
        "target": {"joints": [float(v) for v in rig.target_deg]},
        "start": {"joints": [float(v) for v in start]},
        "features": "contours", "servo": servo,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default="experiments/rigs/pybullet-hand.yaml")
    ap.add_argument("--starts", type=int, default=50)
    ap.add_argument("--half-width", type=float, default=6.0)
    ap.add_argument("--times", action="store_true", help="add the time columns")
    ap.add_argument("--report", help="also write the table as a Markdown report (.md)")
    args = ap.parse_args()
    spec, _ = load_rig_spec(ROOT / args.spec)
    head = "| side | starts | success | median moves | median frames | median pos. err / " \
           "distance | median ori. err (deg) |"
    if args.times:
        head += " median s a run | uvs's time over the rig's |"
    table = Table(head, "|" + " --- |" * head.count(" |"), timed=args.times)
    table.seeds.append(str(spec.seed))
    from uvs.rigs.driver import build_rig

    rig = build_rig(spec.rig.driver, spec.rig.options, ROOT)
    chosen = rig.starts(args.starts, spec.seed, args.half_width)
    results: dict[str, list] = {"rig (PyBullet)": [], "uvs simulator": []}
    overhead = []
    for n, q in enumerate(chosen, start=1):
        rig.reset(q)
        started = time.perf_counter()
        run = RigRun(spec, rig=rig)
        for _ in run.moves():
            pass
        wall = time.perf_counter() - started
        grab, move, _ = run.overhead()
        overhead.append((wall - grab - move) / (grab + move))
        assert run.result is not None
        results["rig (PyBullet)"].append((run.result, wall))
        started = time.perf_counter()
        sim = spec_from_mapping(uvs_spec(rig, spec, q), "uvs-side")
        r = run_spec(sim)
        results["uvs simulator"].append((r, time.perf_counter() - started))
        mine = run.result
        print(f"start {n}: rig {mine.outcome.status} {mine.outcome.moves} moves "
              f"{100 * mine.position_error / mine.start_distance:.3g}%; uvs {r.outcome.status} "
              f"{r.outcome.moves} moves {100 * r.position_error / r.start_distance:.3g}%",
              file=sys.stderr, flush=True)
    for side, rows in results.items():
        ok = [r.success() for r, _ in rows]
        moves = [r.outcome.moves for r, _ in rows]
        frames = [r.outcome.frames for r, _ in rows]
        rel = [100 * r.position_error / r.start_distance for r, _ in rows]
        ori = [r.orientation_error for r, _ in rows]
        secs = [s for _, s in rows]
        share = f"{100 * np.median(overhead):.1f}%" if side.startswith("rig") else "-"
        line = (f"| {side} | {len(rows)} | {100 * np.mean(ok):.0f}% | {np.median(moves):.0f} "
                f"| {np.median(frames):.0f} | {np.median(rel):.3g}% | {np.median(ori):.3g} |")
        if args.times:
            line += f" {np.median(secs):.3g} | {share} |"
        table.add(line)
    rig.close()
    table.report(args.report)


if __name__ == "__main__":
    main()
