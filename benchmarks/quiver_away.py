"""Why positions of fig6a's projective movement field point away from the target: the shares at
a perspective gain, and at the positions of z = -5 that point away, the size of px, py beside
|omega| and the direction of three steps (from the six affine rows alone, from all eight, and
with px, py weighted three times).

    python benchmarks/quiver_away.py [--gain 1] [--perturbation-scale 0.1] [--report F.md]

``--gain`` sets px, py's gain (the spec's ``perspective_gain``, by default 2.5);
``--perturbation-scale`` scales the calibration moves, to show whether their size matters.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from uvs.bench.published import Table
from uvs.layout import PERSPECTIVE_GAIN
from uvs.runs.quiver import FieldSpec, compute_field
from uvs.spec.schema import load_spec, with_appearance

ROOT = Path(__file__).resolve().parents[1]


def cosines(samples, field, depth: int) -> list[tuple[float, ...]]:
    """Per away position at ``depth``: |px, py|, |omega|, its x and y, and the three steps'
    cosines to the direction of the target."""
    out: list[tuple[float, ...]] = []
    for s in samples:
        if s.index[0] != depth or not field.away[s.index]:
            continue
        jac, omega = s.jacobian, s.omega
        rot, to = s.cam2world[:3, :3], field.target - s.cam2world[:3, 3]

        def cos(step: np.ndarray, rot=rot, to=to) -> float:
            move = rot @ step[:3]
            return float(move @ to / np.linalg.norm(move) / np.linalg.norm(to))

        six = np.arange(6)
        weights = np.r_[np.ones(6), 3.0, 3.0]
        out.append((float(np.linalg.norm(omega[6:8])), float(np.linalg.norm(omega)),
                    float(s.cam2world[0, 3]), float(s.cam2world[1, 3]),
                    cos(-np.linalg.pinv(jac[six]) @ omega[six]),
                    cos(-np.linalg.pinv(jac) @ omega),
                    cos(-np.linalg.pinv(jac * weights[:, None]) @ (omega * weights))))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gain", type=float, default=PERSPECTIVE_GAIN)
    ap.add_argument("--perturbation-scale", type=float, default=1.0)
    ap.add_argument("--report", help="write the table to this Markdown report as well")
    measure(ap.parse_args())


def measure(args: argparse.Namespace) -> None:
    spec, _ = load_spec(ROOT / "experiments/fig6a.yaml")
    spec = with_appearance(spec, "projective").model_copy(update={"perspective_gain": args.gain})
    p = spec.servo.perturbation
    spec = spec.model_copy(update={"servo": spec.servo.model_copy(update={
        "perturbation": p.model_copy(update={
            "translation": p.translation * args.perturbation_scale,
            "rotation": p.rotation * args.perturbation_scale})})})
    field_spec = FieldSpec()
    table = Table(f"| fig6a, projective: gain {args.gain:g}, calibration moves x "
                  f"{args.perturbation_scale:g} | |", "| --- | --- |")
    field, samples = compute_field(spec, field_spec)
    table.seeds.append(str(spec.seed))
    for z, share in zip(field_spec.depths, field.away_fraction(), strict=True):
        table.add(f"| positions pointing away at z = {z:g} | {100 * share:.1f}% |")
    rows = cosines(samples, field, 0)
    if rows:
        a = np.array(rows)
        z = field_spec.depths[0]
        table.add(f"| where those of z = {z:g} are | x in [{a[:, 2].min():g}, "
                  f"{a[:, 2].max():g}], y in [{a[:, 3].min():g}, {a[:, 3].max():g}] |")
        table.add(f"| ... \\|px, py\\| | {a[:, 0].min():.2f}-{a[:, 0].max():.2f} |")
        table.add(f"| ... \\|omega\\| | {a[:, 1].min():.2f}-{a[:, 1].max():.2f} |")
        for k, name in ((4, "from the six affine rows"), (5, "from all eight rows"),
                        (6, "with px, py weighted 3x")):
            table.add(f"| ... cosine to the target of the step {name} | {a[:, k].min():+.2f} "
                      f"to {a[:, k].max():+.2f} |")
    table.report(args.report)

if __name__ == "__main__":
    main()
