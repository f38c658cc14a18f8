"""Time a 3 x 21 x 21 movement field (points and contours), medians of several runs.

    python benchmarks/quiver_speed.py [--repeats 3] [--jobs 2]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from uvs.runs.quiver import FieldSpec, compute_field
from uvs.spec.schema import load_spec

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    spec, _ = load_spec(ROOT / "experiments/fig6a.yaml")
    for features in ("points", "contours"):
        s = spec.model_copy(update={"features": features})
        times, fractions = [], None
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            field, _ = compute_field(s, FieldSpec(), jobs=args.jobs)
            times.append(time.perf_counter() - t0)
            fractions = field.away_fraction()
        med = statistics.median(times)
        print(f"{features:9} 3 x 21 x 21, --jobs {args.jobs}: median {med:.2f} s "
              f"of {args.repeats} (min {min(times):.2f}); away per depth "
              f"{', '.join(f'{100 * f:.1f}%' for f in fractions)}")


if __name__ == "__main__":
    main()
