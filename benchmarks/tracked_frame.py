"""What one tracked realistic frame costs, step by step, and how far the landmark moves between
frames (what the tracker's window must allow for); prints figures, no report.

    python benchmarks/tracked_frame.py [--repeats 200]

Steps: a seeded fig3a-realistic run is made to its last frame (near the target, where the
landmark is largest); on that frame and the tracker's window, each step of a tracked frame is
timed alone, the best of ``--repeats``: the grey noise drawn on the window, the smoothing,
Otsu's threshold, the labelling and counting, the candidates' extraction as a whole (which
includes the three before it), and the first frame's search of the whole image. Shifts: for
fig3a-realistic and fig4-realistic, each tracked frame's largest change of a box edge, as a
fraction of the box's size.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import cv2
import numpy as np

from uvs.runs.run import Run
from uvs.spec.schema import load_spec
from uvs.vision import tracking
from uvs.vision.contours import label

ROOT = Path(__file__).resolve().parents[1]


def best_ms(f, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return 1e3 * min(times)


def recorded_run(spec_path: str) -> tuple[list[float], np.ndarray, tracking.TrackedContours]:
    """Every tracked frame's box shift / size, the last frame, and the run's tracker."""
    spec, _ = load_spec(ROOT / spec_path)
    run = Run(spec, render=False)
    tracker = run.scene.contours
    assert isinstance(tracker, tracking.TrackedContours)
    measure, shifts, last = tracker.measure, [], [None]

    def recorded(image):
        before = [t.previous for t in tracker.tracks]
        out = measure(image)
        last[0] = image.copy()
        for p, t in zip(before, tracker.tracks, strict=True):
            if out and p is not None:
                size = max(p.box[2] - p.box[0], p.box[3] - p.box[1])
                shifts.append(float(np.abs(np.subtract(t.previous.box, p.box)).max()) / size)
        return out

    tracker.measure = recorded  # type: ignore[method-assign]
    for _ in run.moves():
        pass
    return shifts, last[0], tracker


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=200)
    args = ap.parse_args()
    r = args.repeats
    shifts, image, tracker = recorded_run("experiments/fig3a-realistic.yaml")
    track = tracker.tracks[0]
    assert track.previous is not None
    box = tracker._grow(track.previous.box, image.shape, tracking.MARGIN_FRACTION,
                        tracking.MARGIN_PX)
    x0, y0, x1, y1 = box
    crop = image[y0:y1, x0:x1]
    smooth = cv2.GaussianBlur(crop, (0, 0), 1.0)
    level = cv2.threshold(smooth, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)[0]
    mask = tracking._above(smooth, level) if track.bright else tracking._below(smooth, level)
    noise = np.empty(crop.shape, np.float32)
    area = track.previous.moments.area
    b = track.previous.box
    print(f"fig3a-realistic, last frame: the landmark's box {b[2] - b[0]} x {b[3] - b[1]} px, "
          f"the tracker's window {x1 - x0} x {y1 - y0} px (best of {r}, ms)")
    steps = {
        "grey noise drawn on the window (cv2.randn)":
            lambda: cv2.randn(noise, np.array([0.0]), np.array([2.0])),
        "smoothing": lambda: cv2.GaussianBlur(crop, (0, 0), 1.0),
        "Otsu's threshold":
            lambda: cv2.threshold(smooth, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU),
        "labelling and counting": lambda: label(mask),
        "candidates as a whole (the three above, then each candidate)":
            lambda: tracking._candidates(image, box, track.bright, tracker.frame,
                                         (area / 3.0, area * 3.0)),
    }
    for name, f in steps.items():
        print(f"  {name:62} {best_ms(f, r):7.3f}")
    kept = [t.previous for t in tracker.tracks]

    def measured(search: bool):
        for t, p in zip(tracker.tracks, kept, strict=True):
            t.previous = None if search else p
        tracker.measure(image)

    print(f"  {'a tracked measurement as a whole':62} {best_ms(lambda: measured(False), r):7.3f}")
    print(f"  {'the first frame: a search of the whole image':62} "
          f"{best_ms(lambda: measured(True), max(r // 20, 3)):7.3f}")
    for spec, s in (("fig3a-realistic", shifts),
                    ("fig4-realistic", recorded_run("experiments/fig4-realistic.yaml")[0])):
        a = np.array(s)
        print(f"{spec}: {len(a)} tracked frames, a box edge's change between frames / the box's "
              f"size: median {np.median(a):.3f}, max {a.max():.3f}, over 0.3 in {(a > 0.3).sum()}")


if __name__ == "__main__":
    main()
