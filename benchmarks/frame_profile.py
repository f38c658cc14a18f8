"""Where a camera frame's time goes: one seeded run profiled (cProfile), its time split into
the stages of the pipeline, per camera frame and per move.

    python benchmarks/frame_profile.py [--spec experiments/fig3a-realistic.yaml]
                                       [--moves 8] [--log]

Stages (by the functions that own the time): backdrop (the background plane warped into the
image), landmarks (polygons, exact coverage, shading, distractors), blur, noise (grey noise),
tracking (thresholds, regions, the search and the shape check), moments, alignment, servo
(the controller's own arithmetic), log (encoding and writing, with --log), other.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# stage: the functions whose cumulative time it is, as (file name, function name); a cv2 or
# numpy builtin is named "<GaussianBlur>" with file "~"
STAGES = [
    ("backdrop (background plane warped in)", (("scene_render", "_draw_backdrop"),)),
    ("blur", (("~", "<GaussianBlur>"),)),
    ("grey noise drawn", (("~", "<randn>"),)),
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--spec", default=str(ROOT / "experiments/fig3a-realistic.yaml"))
    ap.add_argument("--moves", type=int, default=8)
    ap.add_argument("--log", action="store_true", help="write the run's log as uvs run does")
    args = ap.parse_args()
    from uvs.runs.run import Run
    from uvs.runs.session import logged_run
    from uvs.spec.schema import load_spec

    spec, text = load_spec(args.spec)
    spec = spec.model_copy(update={"servo": spec.servo.model_copy(
        update={"max_moves": args.moves})})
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
    compose = cumulative(stats, (("scene_render", "compose"), ("render", "render")))
    parts["landmarks, shading, distractors (less backdrop)"] = compose - parts[
        "backdrop (background plane warped in)"]
    degrade = cumulative(stats, (("render", "degrade"),))
    parts["noise added and clipped (less the draw, blur)"] = degrade - parts["blur"] - parts[
        "grey noise drawn"]
    parts["servo, simulator and the rest"] = total - sum(parts.values())
    images = sum(nc for (file, _l, name), (_cc, nc, _tt, _ct, _c) in stats.stats.items()  # type: ignore[attr-defined]
                 if Path(file).stem == "sim" and name == "camera_image")
    print(f"{spec.name}: {moves} moves, {frames} camera frames measured after moves, "
          f"{images} images rendered (the target view and the noise samples at the start "
          f"included), {total:.2f} s in all")
    print("| stage | s | share | ms per image rendered |")
    print("| --- | --- | --- | --- |")
    for stage, seconds in sorted(parts.items(), key=lambda kv: -kv[1]):
        print(f"| {stage} | {seconds:.2f} | {100 * seconds / total:.1f}% | "
              f"{1e3 * seconds / max(images, 1):.2f} |")


if __name__ == "__main__":
    main()
