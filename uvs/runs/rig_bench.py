"""``uvs bench`` of a rig: every method from every start, the rig reset to each, one run after
the other in one process (a rig is one piece of hardware), evaluated by the rig's truth."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from uvs.rigs.contract import RigError, RigFault
from uvs.rigs.driver import build_rig
from uvs.runs.rig_run import RigRun
from uvs.spec.rig import RigSpec


def bench_starts(rig: object, spec: RigSpec, count: int) -> list[np.ndarray]:
    """The spec's ``bench.starts``, or the rig's own ``starts(count, seed)``."""
    if spec.bench.starts is not None:
        starts = [np.asarray(q, float) for q in spec.bench.starts][:count]
        if len(starts) < count:
            raise RigError(f"bench.starts: {len(starts)} starts, --starts asks for {count}")
        return starts
    draw = getattr(rig, "starts", None)
    if not callable(draw):
        raise RigError("bench.starts: give the starts to reset the rig to (the rig has no "
                       "starts(count, seed) of its own)")
    try:
        return [np.asarray(q, float) for q in draw(count, spec.seed)]
    except Exception as exc:
        raise RigError(f"rig.starts() raised {type(exc).__name__}: {exc}") from None


def rig_bench(spec: RigSpec, count: int, methods: list[str],
              on_run: Callable[[dict[str, Any]], None] | None = None) -> list[dict[str, Any]]:
    """One row per method and start (results.csv's); the rig made once, closed at the end."""
    rig = build_rig(spec.rig.driver, spec.rig.options, Path("."))
    rows: list[dict[str, Any]] = []
    try:
        if not callable(getattr(rig, "reset", None)):
            raise RigError("rig.reset: uvs bench resets the rig to each start, and this rig "
                           "has no reset(start)")
        starts = bench_starts(rig, spec, count)
        for method in methods:
            one = spec.model_copy(update={"servo": spec.servo.model_copy(
                update={"method": method})})
            for index, start in enumerate(starts):
                try:
                    rig.reset(start)  # type: ignore[attr-defined]
                except Exception as exc:
                    raise RigError(f"rig.reset() raised {type(exc).__name__}: {exc}") from None
                run = RigRun(one, rig=rig)
                try:
                    for _ in run.moves():
                        pass
                    result = run.result
                except RigFault as fault:
                    result = run.interrupt("rig_error", str(fault))
                assert result is not None
                o = result.outcome
                rows.append({"method": method, "start": index, "status": o.status,
                             "success": int(result.success()),  # False without truth (NaN)
                             "moves": o.moves, "frames": o.frames,
                             "path_ratio": result.path_ratio,
                             "position_error": result.position_error,
                             "orientation_error": result.orientation_error,
                             "start_distance": result.start_distance})
                if on_run is not None:
                    on_run(rows[-1])
    finally:
        if hasattr(rig, "close"):
            rig.close()
    return rows


def bench_table(spec: RigSpec, count: int, methods: list[str],
                rows: list[dict[str, Any]]) -> str:
    """The bench's Markdown: a line on what was run, a row per method."""
    lines = [f"{count} starts through rig {spec.rig.driver}, reset to each; success within 1% "
             f"of the start-target distance and 1 degree, by the rig's truth.", "",
             "| method | runs | success | median moves | median frames | median pos. err / "
             "distance | median ori. err (deg) | statuses |", "|" + " --- |" * 8]
    for method in methods:
        mine = [r for r in rows if r["method"] == method]
        rel = [100 * r["position_error"] / r["start_distance"] for r in mine
               if r["start_distance"] > 0]
        statuses: dict[str, int] = {}
        for r in mine:
            statuses[r["status"]] = statuses.get(r["status"], 0) + 1
        lines.append(f"| {method} | {len(mine)} | {100 * np.mean([r['success'] for r in mine]):.0f}"
                     f"% | {np.median([r['moves'] for r in mine]):.0f} | "
                     f"{np.median([r['frames'] for r in mine]):.0f} | "
                     f"{np.median(rel) if rel else float('nan'):.3g}% | "
                     f"{np.median([r['orientation_error'] for r in mine]):.3g} | "
                     + ", ".join(f"{k} {v}" for k, v in sorted(statuses.items())) + " |")
    return "\n".join(lines)
