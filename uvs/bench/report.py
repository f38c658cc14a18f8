"""Bench results as files: results.csv (one row per run), summary.csv and summary.md (one row
per method and noise level, with 95% intervals), and a terminal table."""

from __future__ import annotations

import csv
from collections import defaultdict
from pathlib import Path

import numpy as np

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
    if any(t.joints_at_limit >= 0 for t in trials):  # arms: joints at a limit at the end
        columns.append("joints_at_limit")
    if any(np.isfinite(t.seconds) for t in trials):  # continuous timing: robot time
        columns.append("seconds")
    if keys:  # --sweep: how much of the image a landmark fills at the target
        columns.append("target_fill")
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns)
        writer.writeheader()
        for t in sorted(trials, key=lambda t: (t.sweep, t.noise, t.method, t.start)):
            writer.writerow({k: v for k, v in t.row().items() if k in columns})


def _with_interval(value: str, low: float, high: float, fmt: str) -> str:
    """``value (low-high)``: a figure with its 95% interval."""
    if np.isnan(low) or np.isnan(high):
        return value
    return f"{value} ({format(low, fmt)}-{format(high, fmt)})"


Summary = tuple[str, float, list[Trial], dict[str, float]]  # label, noise, runs, figures


def summaries(trials: list[Trial]) -> list[Summary]:
    """Each (method, noise) group in table order with its :func:`summarise` figures: computed
    once (the bootstrap intervals) for the terminal table, summary.md and summary.csv."""
    return [(method, noise, ts, summarise(ts)) for (method, noise), ts in sorted(
        groups(trials).items(), key=lambda kv: (kv[1][0].sweep, kv[0][1], kv[0][0]))]


def table(trials: list[Trial], moving: bool = False, markdown: bool = False,
          summary: list[Summary] | None = None) -> str:
    """One row per (method, noise): each rate and median with its 95% interval in brackets
    (Wilson's for the success rate, a seeded bootstrap for the medians); ``summary`` is
    :func:`summaries` of ``trials`` where the caller has it."""
    head = ["method", "noise px", "runs", "success", "median moves", "p90 moves", "median frames",
            "median path ratio", "median pos. err", "median ori. err (deg)", "stalled",
            "diverged", "lost"]
    if moving:
        head += ["steady pos. err", "steady ori. err (deg)"]
    timed = any(np.isfinite(t.seconds) for t in trials)
    at = head.index("median frames") + 1  # continuous timing: the robot time a run took
    if timed:
        head.insert(at, "median robot s")
    swept = any(t.sweep for t in trials)
    if swept:  # how much of the image a landmark fills at the target, per variant
        head.insert(1, "target fill")
    rows = []
    for method, noise, ts, s in summaries(trials) if summary is None else summary:

        def median(key: str, fmt: str, s=s) -> str:
            m = f"median_{key}"
            return _with_interval(format(s[m], fmt), s[f"{m}_low"], s[f"{m}_high"], fmt)

        row = [method_label(method, ts), f"{noise:g}", str(s["runs"]),
               _with_interval(f"{100 * s['success']:.0f}%", 100 * s["success_low"],
                              100 * s["success_high"], ".0f"),
               median("moves", ".0f"), f"{s['p90_moves']:.0f}", f"{s['median_frames']:.0f}",
               median("path_ratio", ".3f"), median("position_error", ".3g"),
               median("orientation_error", ".3g"),
               f"{100 * s['stalled']:.0f}%", f"{100 * s['diverged']:.0f}%",
               f"{100 * s['lost']:.0f}%"]
        if moving:
            row += [f"{s['steady_position_error']:.3g}", f"{s['steady_orientation_error']:.3g}"]
        if timed:
            row.insert(at, f"{s.get('median_seconds', float('nan')):.2f}")
        if swept:
            row.insert(1, f"{100 * ts[0].target_fill:.0f}%")
        rows.append(row)
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        return "\n".join(lines)
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h)
              for i, h in enumerate(head)]
    fmt = "  ".join(f"{{:>{w}}}" for w in widths)
    return "\n".join([fmt.format(*head)] + [fmt.format(*r) for r in rows])


def write_summary_csv(trials: list[Trial], path: Path,
                      summary: list[Summary] | None = None) -> None:
    """One row per (variant, method, noise): every figure of :func:`summarise` with the 95%
    intervals (``*_low``, ``*_high``)."""
    rows = [{"method": method_label(method, ts), "noise": noise, **s}
            for method, noise, ts, s in (summaries(trials) if summary is None else summary)]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]) if rows else ["method", "noise"])
        writer.writeheader()
        for row in rows:
            writer.writerow({k: f"{v:.6g}" if isinstance(v, float) else v
                             for k, v in row.items()})
