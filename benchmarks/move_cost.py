"""Cost of one move split into render, features + controller, and logging; prints medians.

The log share is logging's part of a whole move's time (render + features + servo + log,
including the run's final flush and summary); issue 4 asks for at most a third.

    python benchmarks/move_cost.py [--spec experiments/fig3a.yaml] [--repeats 5]
                                   [--peer /tmp/mvtb/bin/python] [--live]
                                   [--methods broyden] [--compare experiments/X.yaml]
                                   [--report F.md]

``--report`` writes a table of each method's median move split into its stages (the
simulator's frame, the features, the controller's own decision, the simulated robot, the log),
its moves a second and, with ``--peer``, its ratio to the peer's step.

``--compare`` times a second spec interleaved with the first (a continuous-timing spec's
frames against the look-then-move moves of its scene, say) and prints the ratio of a frame's
cost to a move's, for each method.

``--peer`` names a Python with machinevision-toolbox-python (benchmarks/peer_ibvs.py): one
step of Corke's IBVS is timed between this benchmark's own repeats, and each method's logged
move is reported as a ratio against it (absolute times drift on these machines; the ratio of
two costs measured in the same minutes drifts much less).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from uvs.bench.trials import with_method
from uvs.log import RunLog
from uvs.runs.run import Run
from uvs.spec.schema import load_spec

ROOT = Path(__file__).resolve().parents[1]


class Stopwatch:
    """Wraps a callable and adds up the seconds spent in it."""

    def __init__(self, fn):
        self.fn, self.seconds = fn, 0.0

    def __call__(self, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - t0


def once(spec, text, method: str, live=None, annotate: bool = True) -> dict[str, float]:
    """One logged run's stages a move: ``frame_ms`` (the simulator's image that contours are
    measured on: render and noise), ``features_ms`` (omega from it, or from the points),
    ``world_ms`` (the simulated robot's motion), ``render_ms`` (the view rendered for the log
    with points; contours log the frame they measured), ``log_ms`` (the outlines and the MCAP
    write, with the run's final flush), and ``controller_ms``, the rest: the controller's own
    decision (estimation, step, stopping rules, records)."""
    spec = with_method(spec, method)
    run = Run(spec, render=False)
    scene = run.scene
    measure = scene.measure
    frame = scene.frames.frame = Stopwatch(scene.frames.frame)
    scene.measure = Stopwatch(measure)
    world = run.robot.actuate = Stopwatch(run.robot.actuate)
    t_render = t_log = 0.0
    moves = 0
    with tempfile.TemporaryDirectory() as tmp:
        log = RunLog(Path(tmp) / "x.mcap", text, {}, method, run.robot.actuators.names,
                     spec.layout().labels(), live=live, annotate=annotate)
        start = time.perf_counter()
        for move in run.moves():
            t0 = time.perf_counter()
            image = run.scene.last_image if run.scene.contours is not None \
                else run.scene.render(move.cam2world)
            t1 = time.perf_counter()
            # what uvs run logs: the image, and with annotations the regions' outlines
            outlines = tuple(run.scene.contours.outlines()) \
                if annotate and run.scene.contours is not None else ()
            log.write(move.__class__(**{**move.__dict__, "image": image, "outlines": outlines}))
            t2 = time.perf_counter()
            t_render += t1 - t0
            t_log += t2 - t1
            moves += 1
        t0 = time.perf_counter()
        log.close({"status": "done"}, moves)
        t_log += time.perf_counter() - t0
        total = time.perf_counter() - start
        size = (Path(tmp) / "x.mcap").stat().st_size
    rest = total - t_render - t_log
    t_measure = scene.measure.seconds
    controller = rest - t_measure - world.seconds
    return {"moves": moves, "render_ms": 1e3 * t_render / moves, "log_ms": 1e3 * t_log / moves,
            "frame_ms": 1e3 * frame.seconds / moves,
            "features_ms": 1e3 * (t_measure - frame.seconds) / moves,
            "world_ms": 1e3 * world.seconds / moves, "controller_ms": 1e3 * controller / moves,
            "total_ms": 1e3 * total / moves,
            "servo_ms": 1e3 * rest / moves, "log_share": t_log / (total + 1e-12),
            "moves_per_s": moves / (total + 1e-12),
            "bytes_per_move": size / moves}


STAGES = ("frame_ms", "features_ms", "controller_ms", "world_ms", "render_ms", "log_ms")


def report(args, spec, rows: dict[str, dict[str, float]], peer: float | None) -> None:
    from uvs.bench.published import Table

    table = Table(f"| {spec.name}, {spec.features}, logging on (medians of {args.repeats}) | "
                  "moves | frame / features / controller / robot / logged image / log, ms a move | "
                  "ms a move | log share | moves/s |"
                  + (" against the peer's step |" if peer else ""),
                  "| --- | --- | --- | --- | --- | --- |" + (" --- |" if peer else ""),
                  timed=True)
    table.started = STARTED
    table.seeds.append(str(spec.seed))
    for method, v in rows.items():
        table.add(f"| {method} | {v['moves']:.0f} | "
                  + " / ".join(f"{v[k]:.3f}" for k in STAGES)
                  + f" | {v['total_ms']:.3f} | {100 * v['log_share']:.0f}% | "
                  f"{v['moves_per_s']:.0f} |" + (f" {v['ratio']:.2f}x |" if peer else ""))
    if peer:
        table.add(f"| peer: Corke's IBVS.step (RVC3 scene, machinevision-toolbox-python) | | | "
                  f"{peer:.3f} | | | 1.00x |")
    table.report(args.report)


STARTED = time.monotonic()


def peer_step_ms(python: str) -> float:
    out = subprocess.run([python, str(ROOT / "benchmarks/peer_ibvs.py"), "--repeats", "1"],
                         capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


def compare(args) -> None:
    """Both specs' logged moves (frames), interleaved, and the cost ratio per method."""
    specs = [load_spec(args.spec), load_spec(args.compare)]
    print(f"{'method':13} {'spec':28} {'moves':>6} {'ms a move':>9}   (medians of "
          f"{args.repeats} runs, interleaved)")
    for method in args.methods.split(","):
        ms: list[list[float]] = [[], []]
        moves = [0, 0]
        for _ in range(args.repeats):
            for k, (spec, text) in enumerate(specs):
                row = once(spec, text, method)
                ms[k].append(1e3 / row["moves_per_s"])
                moves[k] = int(row["moves"])
        for k, (spec, _text) in enumerate(specs):
            print(f"{method:13} {spec.name:28} {moves[k]:6d} {statistics.median(ms[k]):9.3f}")
        print(f"{'':13} {specs[1][0].name} / {specs[0][0].name}: "
              f"{statistics.median(ms[1]) / statistics.median(ms[0]):.3f}x a move's cost")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--spec", default=str(ROOT / "experiments/fig3a.yaml"))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--features", choices=["points", "contours"], default=None)
    ap.add_argument("--peer", default=None, help="a Python with machinevision-toolbox-python")
    ap.add_argument("--annotations", choices=["on", "off", "compare"], default="on",
                    help="log /camera/annotations (as uvs run does), not, or both interleaved "
                         "with the ratio of a logged move's cost")
    ap.add_argument("--live", action="store_true",
                    help="also serve every run live (uvs run --live), no client connected")
    ap.add_argument("--methods", default="calibration,perturbation,broyden")
    ap.add_argument("--compare", default=None,
                    help="a second spec timed interleaved with --spec, with the cost ratio")
    ap.add_argument("--report", help="write the per-method table as a Markdown report")
    args = ap.parse_args()
    if args.compare:
        compare(args)
        return
    live = None
    if args.live:
        from uvs.log.live import LiveServer

        live = LiveServer(port=0)
    spec, text = load_spec(args.spec)
    if args.features:
        spec = spec.model_copy(update={"features": args.features})
    print(f"{spec.name}: {len(spec.landmarks)} landmark(s), {spec.features}, "
          f"{spec.camera.resolution[0]} x {spec.camera.resolution[1]}, logging on"
          + (", live server on (no client)" if live else ""))
    # with contours the render is part of the measurement (features+servo column)
    print(f"{'method':13} {'moves':>6} {'render ms':>9} {'features+servo ms':>17} "
          f"{'log ms':>7} {'log share':>9} {'moves/s':>8} {'kB/move':>8}   "
          f"(medians of {args.repeats} runs)")
    peer_ms: list[float] = []
    ratios = {}
    reported: dict[str, dict[str, float]] = {}
    kinds = {"on": [True], "off": [False], "compare": [True, False]}[args.annotations]
    for method in args.methods.split(","):
        rows: dict[bool, list[dict[str, float]]] = {k: [] for k in kinds}
        for _ in range(args.repeats):
            for annotate in kinds:  # interleaved: both see the same drift of the machine
                rows[annotate].append(once(spec, text, method, live, annotate))
                if args.peer and annotate == kinds[0]:
                    peer_ms.append(peer_step_ms(args.peer))
                    rows[annotate][-1]["ratio"] = \
                        1e3 / rows[annotate][-1]["moves_per_s"] / peer_ms[-1]
        meds = {}
        for annotate in kinds:
            med = {k: statistics.median(r[k] for r in rows[annotate])
                   for k in rows[annotate][0]}
            meds[annotate] = med
            name = method + ("" if len(kinds) == 1 else " +ann" if annotate else " -ann")
            print(f"{name:13} {med['moves']:6.0f} {med['render_ms']:9.3f} "
                  f"{med['servo_ms']:17.3f} {med['log_ms']:7.3f} "
                  f"{100 * med['log_share']:8.1f}% {med['moves_per_s']:8.0f} "
                  f"{med['bytes_per_move'] / 1e3:8.2f}")
        if len(kinds) == 2:
            print(f"{'':13} an annotated logged move costs "
                  f"{meds[False]['moves_per_s'] / meds[True]['moves_per_s']:.3f}x an "
                  f"unannotated one")
        ratios[method] = meds[kinds[0]].get("ratio")
        reported[method] = meds[kinds[0]]
    if args.report:
        report(args, spec, reported, statistics.median(peer_ms) if peer_ms else None)
    if peer_ms:
        print(f"peer: Corke's IBVS.step (RVC3 scene) {statistics.median(peer_ms):.3f} ms "
              f"(median of {len(peer_ms)}, between the runs above); a logged move costs "
              + ", ".join(f"{m} {r:.2f}x" for m, r in ratios.items()))


if __name__ == "__main__":
    main()
