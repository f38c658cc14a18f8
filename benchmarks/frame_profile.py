"""Where a camera frame's time goes: one seeded run timed (each frame's render + track, no
profiler), then the same run profiled (cProfile), its time split into the stages of the
pipeline, per camera frame.

    python benchmarks/frame_profile.py [--spec experiments/fig3a-realistic.yaml]
                                       [--moves 8] [--log] [--report docs/reports/NAME.md]

Stages (by the functions that own the time): clean images (the backdrop warped in; the
landmarks, shading, distractors and blur: made once per pose, reused while the camera rests),
grey noise (drawn on the pixels the features read), the frame completed for viewing (with
--log: the rest of the frame's noise), tracking and contours, moments, log (encoding and
writing, with --log), and the rest (servo, simulator).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# stage: the functions whose cumulative time it is, as (file name, function name); a cv2 or
# numpy builtin is named "<GaussianBlur>" with file "~"
STAGES = [
    ("clean images: backdrop warped in", (("scene_render", "_draw_backdrop"),)),
    ("grey noise drawn and added (pixels read)", (("frames", "_noisy"),)),
    ("frame completed for viewing (--log)", (("frames", "complete"),)),
    ("moments", (("moments", "image_moments"),)),
    ("tracking and contours (less moments)", (("tracking", "measure"),
                                                ("contours", "measure"))),
    ("log", (("writer", "write"),)),
]


def cumulative(stats: pstats.Stats, keys: tuple[tuple[str, str], ...]) -> float:
    """Cumulative seconds of the functions named by ``keys`` (file stem, function name)."""
    out = 0.0
    for (file, _line, name), (_cc, _nc, _tt, ct, _callers) in stats.stats.items():  # type: ignore[attr-defined]
        if (Path(file).stem if file != "~" else "~", name) in keys:
            out += ct
    return out


def timed_run(spec) -> tuple[list[float], float, int, int]:
    """One run without the profiler: each frame's render + track time (s), the run's time,
    its moves and camera frames."""
    from uvs.runs.run import Run

    start = time.perf_counter()
    run = Run(spec, render=False)
    scene, times = run.scene, []
    measure = scene.measure

    def timed(cam2world):
        t0 = time.perf_counter()
        out = measure(cam2world)
        times.append(time.perf_counter() - t0)
        return out

    scene.measure = timed  # type: ignore[method-assign]
    for _ in run.moves():
        pass
    assert run.result is not None
    return times, time.perf_counter() - start, run.result.outcome.moves, \
        run.result.outcome.frames


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--spec", default=str(ROOT / "experiments/fig3a-realistic.yaml"))
    ap.add_argument("--moves", type=int, default=8)
    ap.add_argument("--log", action="store_true", help="write the run's log as uvs run does")
    ap.add_argument("--report", help="write the stages' table to this Markdown report (times)")
    args = ap.parse_args()
    from uvs.bench.published import Table
    from uvs.runs.run import Run
    from uvs.runs.session import logged_run
    from uvs.spec.schema import load_spec

    started = time.monotonic()
    spec, text = load_spec(args.spec)
    spec = spec.model_copy(update={"servo": spec.servo.model_copy(
        update={"max_moves": args.moves})})
    times, seconds, moves, frames = timed_run(spec)
    print(f"{spec.name}, no profiler: {moves} moves, {frames} camera frames in {seconds:.2f} s "
          f"(set-up included); a frame's render + track: median "
          f"{1e3 * statistics.median(times):.2f} ms, mean {1e3 * statistics.fmean(times):.2f} "
          f"ms over {len(times)} frames")
    profile = cProfile.Profile()
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        profile.enable()
        if args.log:
            result = logged_run(spec, text, Path(tmp) / "x.mcap")
        else:
            run = Run(spec, render=False)
            for _ in run.moves():
                pass
            result = run.result
        profile.disable()
        total = time.perf_counter() - start
    assert result is not None
    frames, moves = result.outcome.frames, result.outcome.moves
    stats = pstats.Stats(profile)
    parts = {name: cumulative(stats, keys) for name, keys in STAGES}
    parts["tracking and contours (less moments)"] -= parts["moments"]
    # complete() draws its noise through _noisy too
    parts["grey noise drawn and added (pixels read)"] -= parts[
        "frame completed for viewing (--log)"]
    clean = cumulative(stats, (("sim", "_clean"),))
    parts["clean images: landmarks, shading, distractors, blur"] = clean - parts[
        "clean images: backdrop warped in"]
    parts["servo, simulator and the rest"] = total - sum(parts.values())
    calls = {name: nc for (file, _l, name), (_cc, nc, _tt, _ct, _c) in stats.stats.items()  # type: ignore[attr-defined]
             if Path(file).stem in ("frames", "sim")}
    images = calls.get("frame", 0)
    print(f"profiled: {moves} moves, {frames} camera frames measured after moves, {images} "
          f"frames made (the noise samples at the start included; the target view's mean is "
          f"one), {calls.get('_clean', 0)} clean images, {total:.2f} s in all")
    table = Table("| stage | s | share | ms per frame made |", "| --- | --- | --- | --- |",
                  timed=True)
    table.started = started  # the report took both runs
    for stage, secs in sorted(parts.items(), key=lambda kv: -kv[1]):
        table.add(f"| {stage} | {secs:.2f} | {100 * secs / total:.1f}% | "
                  f"{1e3 * secs / max(images, 1):.2f} |")
    table.add(f"\nUnder cProfile: {moves} moves, {frames} camera frames measured after moves, "
              f"{images} frames made, {calls.get('_clean', 0)} clean images, {total:.2f} s.")
    table.seeds.append(str(spec.seed))
    table.report(args.report)


if __name__ == "__main__":
    main()
