"""Bench results as files: results.csv (one row per run), summary.md, and a terminal table."""

from __future__ import annotations

import csv
from collections import defaultdict
from pathlib import Path

from uvs.bench.trials import Trial, summarise

COLUMNS = ("method", "appearance", "noise", "start", "status", "success", "moves", "path_ratio",
           "position_error", "orientation_error", "steady_position_error",
           "steady_orientation_error", "frames")


def groups(trials: list[Trial]) -> dict[tuple[str, float], list[Trial]]:
    """Trials by (method, noise); with --sweep the method name carries the variant."""
    out: dict[tuple[str, float], list[Trial]] = defaultdict(list)
    for t in trials:
        out[(t.method + (f" [{t.variant}]" if t.sweep else ""), t.noise)].append(t)
    return dict(out)


def method_label(method: str, trials: list[Trial]) -> str:
    """The method as tables and plots name it: ibvs is calibrated, and projective appearance
    is said (affine, the paper's, is the default)."""
    if method.startswith("ibvs"):
        return method.replace("ibvs", "ibvs (calibrated)", 1)
    kinds = {t.appearance for t in trials}
    return method + (" (projective)" if kinds == {"projective"} else "")


def write_csv(trials: list[Trial], path: Path) -> None:
    """One row per run; with --sweep one column per swept key, after appearance."""
    keys = list(dict.fromkeys(k for t in trials for k, _v in t.sweep))
    columns = list(COLUMNS[:2]) + keys + list(COLUMNS[2:])
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns)
        writer.writeheader()
        for t in sorted(trials, key=lambda t: (t.sweep, t.noise, t.method, t.start)):
            writer.writerow({k: v for k, v in t.row().items() if k in columns})


def table(trials: list[Trial], moving: bool = False, markdown: bool = False) -> str:
    head = ["method", "noise px", "runs", "success", "median moves", "p90 moves", "median frames",
            "median path ratio", "median pos. err", "median ori. err (deg)", "stalled",
            "diverged", "lost"]
    if moving:
        head += ["steady pos. err", "steady ori. err (deg)"]
    rows = []
    for (method, noise), ts in sorted(groups(trials).items(), key=lambda kv: (
            kv[1][0].sweep, kv[0][1], kv[0][0])):
        s = summarise(ts)
        row = [method_label(method, ts), f"{noise:g}",
               str(s["runs"]), f"{100 * s['success']:.0f}%", f"{s['median_moves']:.0f}",
               f"{s['p90_moves']:.0f}", f"{s['median_frames']:.0f}",
               f"{s['median_path_ratio']:.3f}",
               f"{s['median_position_error']:.3g}", f"{s['median_orientation_error']:.3g}",
               f"{100 * s['stalled']:.0f}%", f"{100 * s['diverged']:.0f}%",
               f"{100 * s['lost']:.0f}%"]
        if moving:
            row += [f"{s['steady_position_error']:.3g}", f"{s['steady_orientation_error']:.3g}"]
        rows.append(row)
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        return "\n".join(lines)
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h)
              for i, h in enumerate(head)]
    fmt = "  ".join(f"{{:>{w}}}" for w in widths)
    return "\n".join([fmt.format(*head)] + [fmt.format(*r) for r in rows])
