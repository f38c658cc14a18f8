"""``make figures``: regenerate docs/figures/*.png from the shipped specs.

Runs fig3a and fig3b (the paper's Figure 3, without and with fixation), fig4 (the Scorbot,
Figure 4), the fig6a and fig6b movement fields (Figure 6), one camera frame of each realistic
scene (fig3a-realistic, fig4-realistic) and a small fig3a bench, in a temporary folder, and
writes the figures the README and the documentation show. Seeded: the same code gives the same
figures (palette PNGs, Pillow comes with matplotlib). Each PNG is checked to stay under 200 kB.

    python tools/figures.py [--out docs/figures] [--starts 30] [--jobs 2]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LIMIT = 200_000  # bytes per PNG


def run_log(name: str, tmp: Path):
    from uvs.log import read_log
    from uvs.runs.session import logged_run
    from uvs.spec.schema import load_spec

    spec, text = load_spec(ROOT / "experiments" / f"{name}.yaml")
    path = tmp / f"{name}.mcap"
    logged_run(spec, text, path)
    return read_log(path, keep_images=False)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs/figures"))
    ap.add_argument("--starts", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    from uvs.bench.executors import run_jobs
    from uvs.bench.trials import make_jobs
    from uvs.plots import figures as plots
    from uvs.runs.quiver import FieldSpec, compute_field
    from uvs.spec.schema import load_spec

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    made: list[Path] = []
    with tempfile.TemporaryDirectory() as name:
        tmp = Path(name)

        def keep(path: Path, as_name: str, colours: int = 128) -> None:
            """Copy a figure into docs as a palette PNG (a third of the size)."""
            from PIL import Image

            dst = out / as_name
            with Image.open(path) as img:
                img.convert("RGB").quantize(colors=colours, method=Image.Quantize.MEDIANCUT) \
                    .save(dst, optimize=True)
            made.append(dst)

        fig3a, fig3b = run_log("fig3a", tmp), run_log("fig3b", tmp)
        keep(plots.trajectories([("fig3a: no fixation", fig3a), ("fig3b: fixation", fig3b)],
                                tmp / "f3"), "fig3-trajectories.png")
        fig4 = run_log("fig4", tmp)
        keep(plots.trajectory(fig4, tmp / "f4"), "fig4-arm.png")
        keep(plots.errors(fig4, tmp / "f4"), "fig4-errors.png")
        keep(plots.omega(fig4, tmp / "f4"), "fig4-omega.png")
        for fig in ("fig6a", "fig6b"):
            spec, _ = load_spec(ROOT / "experiments" / f"{fig}.yaml")
            field = FieldSpec((-5.0, -10.0, -15.0), 21, 10.0, "fixate")
            result, _samples = compute_field(spec, field, jobs=args.jobs)
            path = plots.quiver_figure(result.positions, result.movement, result.away,
                                       field.depths, result.target, result.ambiguous,
                                       tmp / f"{fig}.png")
            keep(path, f"{fig}-quiver.png")
        from uvs.runs.run import make_scene

        for fig in ("fig3a-realistic", "fig4-realistic"):  # one camera frame at the start
            import cv2

            spec, _ = load_spec(ROOT / "experiments" / f"{fig}.yaml")
            scene = make_scene(spec)
            scene.measure(spec.cam2world("start"))
            assert scene.last_image is not None
            frame = cv2.resize(scene.last_image, None, fx=0.75, fy=0.75,
                               interpolation=cv2.INTER_AREA)  # camera noise does not compress
            cv2.imwrite(str(tmp / f"{fig}.png"), frame)
            keep(tmp / f"{fig}.png", f"{fig}-frame.png", colours=48)
        spec, _ = load_spec(ROOT / "experiments/fig3a.yaml")
        trials = run_jobs(make_jobs(spec, ["perturbation", "calibration", "broyden", "ibvs"],
                                    [0.0, 0.5, 1.0], args.starts), jobs=args.jobs)
        paths = plots.bench_figures(trials, tmp / "bench")
        keep(next(p for p in paths if p.stem == "success_vs_noise"), "bench-success.png")
    too_big = [p for p in made if p.stat().st_size > LIMIT]
    for p in made:
        print(f"{p.relative_to(ROOT) if p.is_relative_to(ROOT) else p}: "
              f"{p.stat().st_size / 1e3:.0f} kB")
    if too_big:
        sys.exit(f"over {LIMIT // 1000} kB: {', '.join(map(str, too_big))}")


if __name__ == "__main__":
    main()
