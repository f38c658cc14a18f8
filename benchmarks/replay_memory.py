"""Peak memory of ``uvs replay`` on a long log: issue 16 asks for a 30,000-move log under 1 GB.

A real run's moves (fig3a-perturbation, rendered images) are written again and again with
increasing move numbers until the log holds ``--moves`` moves; ``uvs replay`` (with and
without ``--verify``) then runs in a child process whose peak resident memory is printed.

    python benchmarks/replay_memory.py [--moves 30000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from uvs.log import RunLog
from uvs.runs.run import Run
from uvs.spec.schema import load_spec

ROOT = Path(__file__).resolve().parents[1]


def write_long_log(path: Path, moves: int) -> None:
    spec, text = load_spec(ROOT / "experiments/fig3a-perturbation.yaml")
    run = Run(spec, render=True)
    recorded = list(run.moves())
    log = RunLog(path, text, {"spec_name": spec.name, "method": spec.servo.method},
                 spec.servo.method, run.robot.actuators.names, spec.layout().labels())
    scene = run.scene
    log.write_scene([lm.world_vertices() for lm in scene.landmarks],
                    scene.render(run.target2world), scene.target_points)
    for n in range(moves + 1):
        log.write(dataclasses.replace(recorded[n % len(recorded)], move=n))
    log.close({"status": "max_moves", "reason": "synthetic"}, moves)


def peak_rss_mb(args: list[str]) -> tuple[float, float]:
    """(peak resident MB, seconds) of one child process."""
    code = ("import resource, sys; from uvs.cli.commands import main\n"
            "try:\n    main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)")
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                         check=True, env={"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"})
    seconds = time.perf_counter() - start
    return int(out.stderr.strip().splitlines()[-1]) / 1024, seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=30_000)
    parser.add_argument("--repeats", type=int, default=3)
    opts = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "long.mcap"
        write_long_log(log, opts.moves)
        print(f"log: {opts.moves} moves, {log.stat().st_size / 1e6:.1f} MB")
        for extra in ([], ["--verify"]):
            runs = [peak_rss_mb(["replay", str(log), "--out", str(Path(tmp) / "fig"), *extra])
                    for _ in range(opts.repeats)]
            mb = statistics.median(r[0] for r in runs)
            s = statistics.median(r[1] for r in runs)
            print(f"uvs replay {' '.join(extra) or '(figures)'}: peak {mb:.0f} MB, {s:.1f} s "
                  f"(median of {opts.repeats})")


if __name__ == "__main__":
    main()
