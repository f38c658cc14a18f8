"""The shipped textures of experiments/textures/ (seeded, deterministic): a poster-like image
of soft blobs, stripes, rings and fine grain at several scales, as a printed photograph has
structure at every scale, and a second one for the backdrop.

    python tools/textures.py     # writes experiments/textures/*.png
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def poster(size: tuple[int, int], seed: int) -> np.ndarray:
    """(rows, cols) uint8: noise at four scales, a few discs and bars, a gentle gradient."""
    rows, cols = size
    rng = np.random.default_rng(seed)
    image = np.zeros(size, np.float64)
    for sigma, weight in ((40, 1.0), (12, 0.7), (4, 0.5), (1.2, 0.25)):
        image += weight * cv2.GaussianBlur(rng.normal(size=size), (0, 0), sigma) * sigma ** 0.5
    image = (image - image.mean()) / image.std()
    yy, xx = np.mgrid[0:rows, 0:cols] / max(rows, cols)
    for _ in range(6):
        cx, cy, r = rng.uniform(0.1, 0.9), rng.uniform(0.1, 0.9), rng.uniform(0.04, 0.12)
        image += rng.choice([-1.5, 1.5]) * (np.hypot(xx - cx, yy - cy) < r)
    angle = rng.uniform(0, np.pi)
    image += 0.6 * np.sin(40 * (np.cos(angle) * xx + np.sin(angle) * yy))
    image += 1.2 * (xx - 0.5)
    image = cv2.GaussianBlur(image, (0, 0), 0.7)
    lo, hi = np.percentile(image, [1, 99])
    return np.clip((image - lo) / (hi - lo) * 215 + 20, 0, 255).astype(np.uint8)


def main() -> None:
    out = ROOT / "experiments" / "textures"
    out.mkdir(parents=True, exist_ok=True)
    for name, size, seed in (("poster.png", (480, 560), 1), ("backdrop.png", (600, 800), 2)):
        cv2.imwrite(str(out / name), poster(size, seed))
        print(f"wrote {out / name}")


if __name__ == "__main__":
    main()
