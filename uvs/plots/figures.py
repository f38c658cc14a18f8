"""Figures from a run log (the only matplotlib import; imported lazily by the CLI)."""

from __future__ import annotations

from pathlib import Path

import cv2
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from uvs.log import LogData  # noqa: E402

FIGSIZE = (8.0, 6.0)
DPI = 100  # every figure is 800 x 600 px as PNG


# Vector output that a paper can include and a repository can diff: text as text, no date, a
# fixed id salt (the same log gives the same bytes).
plt.rcParams.update({"svg.fonttype": "none", "svg.hashsalt": "uvs", "pdf.fonttype": 42})
_METADATA = {"svg": {"Date": None}, "pdf": {"CreationDate": None, "ModDate": None},
             "png": {"Software": None}}


def _note(data: LogData) -> str:
    """Every figure of the calibrated baseline says so."""
    return "CALIBRATED baseline (ibvs: told the focal length and depths)" \
        if data.method == "ibvs" else ""


def _save(fig, out: Path, name: str, fmt: str, note: str = "") -> Path:
    if note:
        fig.text(0.01, 0.01, note, fontsize=8, color="tab:red")
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name}.{fmt}"
    fig.savefig(path, dpi=DPI, format=fmt, metadata=_METADATA.get(fmt),
                bbox_inches="tight" if fmt != "png" else None)
    plt.close(fig)
    return path


def _draw_run(ax, data: LogData, colour: str = "k", label: str | None = None,
              view: str = "tab:red", landmarks: bool = True) -> None:
    """One run into a 3-D axes: landmarks, the optical centre '*' and a short line along the
    view at each move (the paper's Figure 3), start and target marked."""
    poses = [m.cam2world for m in data.moves if m.cam2world is not None]
    if landmarks:
        for lm in data.landmarks:
            loop = np.vstack([lm, lm[:1]])
            ax.plot(loop[:, 0], loop[:, 1], loop[:, 2], color="tab:blue", lw=1.5)
    if not poses:
        return
    centres = np.array([p[:3, 3] for p in poses])
    extent = np.ptp(np.vstack([centres] + list(data.landmarks)), axis=0).max()
    scale = 0.08 * max(float(extent), 1e-9)
    ax.plot(centres[:, 0], centres[:, 1], centres[:, 2], color=colour, lw=0.6, alpha=0.5)
    ax.scatter(centres[:, 0], centres[:, 1], centres[:, 2], marker="*", s=14, color=colour,
               label=label or "optical centre")
    ends = centres + scale * np.array([p[:3, 2] for p in poses])
    for c, e in zip(centres, ends, strict=True):
        ax.plot(*np.column_stack([c, e]), color=view, lw=0.6)
    ax.scatter(*centres[0], marker="s", s=50, color="tab:green",
               label="start" if landmarks else None)
    target = next((m.target2world for m in data.moves if m.target2world is not None), None)
    if target is not None and landmarks:
        ax.scatter(*target[:3, 3], marker="o", s=70, facecolors="none", edgecolors="k",
                   label="target")


def _finish_3d(ax, title: str) -> None:
    """Equal scales on a cube: the limits are widened to the same range on every axis (a
    plain ``set_aspect('equal')`` shrinks the box to a sliver when one axis dominates)."""
    from matplotlib.ticker import MaxNLocator

    lims = np.array([ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()])
    centre, half = lims.mean(axis=1), 0.5 * float(np.ptp(lims, axis=1).max())
    ax.set_xlim3d(centre[0] - half, centre[0] + half)
    ax.set_ylim3d(centre[1] - half, centre[1] + half)
    ax.set_zlim3d(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(5))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    ax.view_init(elev=20, azim=-60)
    ax.legend(loc="upper right", fontsize=8, framealpha=0.8)
    ax.set_title(title)


def trajectory(data: LogData, out: Path, fmt: str = "png") -> Path:
    """Camera trajectory in 3-D with equal axis scales: the optical centre '*' and a line
    along the view direction at each move, the landmarks, start and target (Fig. 3)."""
    fig = plt.figure(figsize=FIGSIZE)
    ax = fig.add_subplot(projection="3d")
    _draw_run(ax, data)
    # the arm as a stick drawing at target, start and final configurations (Fig. 4a-c)
    if data.links:
        first, last = min(data.links), max(data.links)
        for key, colour, label in ((first, "tab:green", "arm at start"),
                                   (last, "tab:red", "arm at final")):
            pts = data.links[key]
            ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "-o", color=colour, lw=2, ms=3,
                    label=label)
        if data.target_links is not None:
            pts = data.target_links
            ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "--o", color="k", lw=1.5, ms=3,
                    label="arm at target")
        for m in data.moves[1::max(len(data.moves) // 12, 1)]:
            if m.cam2world is not None:
                ax.text(*m.cam2world[:3, 3], str(m.move), fontsize=6)
    _finish_3d(ax, "camera trajectory")
    return _save(fig, out, "trajectory", fmt, _note(data))


RUN_COLOURS = ("k", "tab:purple", "tab:orange", "tab:cyan", "tab:olive", "tab:brown")


def trajectories(runs: list[tuple[str, LogData]], out: Path, fmt: str = "png") -> Path:
    """Several runs' trajectories in one figure (Figure 3's without and with fixation)."""
    fig = plt.figure(figsize=FIGSIZE)
    ax = fig.add_subplot(projection="3d")
    for i, (name, data) in enumerate(runs):
        colour = RUN_COLOURS[i % len(RUN_COLOURS)]
        _draw_run(ax, data, colour, name, view=colour, landmarks=i == 0)
    _finish_3d(ax, "camera trajectories")
    return _save(fig, out, "trajectories", fmt)


def _clock(data: LogData) -> tuple[np.ndarray, np.ndarray] | None:
    """(moves, seconds) of a run in continuous timing; None look-then-move (0.1 s a move)."""
    times = np.array([(m.move, m.time) for m in data.moves if m.time is not None], float)
    if len(times) < 2 or np.allclose(times[:, 1], 0.1 * times[:, 0], rtol=0, atol=1e-9):
        return None
    return times[:, 0], times[:, 1]


def errors(data: LogData, out: Path, fmt: str = "png") -> Path:
    """Position and orientation error against moves (the paper's Figure 4e), from the
    ground truth the log records for evaluation."""
    from uvs.geometry import position_error, rotation_angle_deg

    rows = [(m.move, position_error(m.cam2world, m.target2world),
             rotation_angle_deg(m.cam2world, m.target2world)) for m in data.moves
            if m.cam2world is not None and m.target2world is not None]
    # eye-to-hand: the end link, which carries the landmarks, against its target
    rows += [(m.move, position_error(m.end2world, m.target_end2world),
              rotation_angle_deg(m.end2world, m.target_end2world)) for m in data.moves
             if m.end2world is not None and m.target_end2world is not None]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=FIGSIZE, sharex=True)
    if rows:
        arr = np.array(rows)
        top.semilogy(arr[:, 0], np.maximum(arr[:, 1], 1e-12), color="k", lw=1)
        bottom.semilogy(arr[:, 0], np.maximum(arr[:, 2], 1e-12), color="k", lw=1)
    top.set_ylabel("position error")
    bottom.set_ylabel("orientation error (deg)")
    bottom.set_xlabel("move")
    top.set_title("error against moves")
    clock = _clock(data)
    if clock is not None:  # continuous timing: the robot's seconds along the top
        frame, seconds = clock
        top.secondary_xaxis("top", functions=(lambda x: np.interp(x, frame, seconds),
                                              lambda s: np.interp(s, seconds, frame))
                            ).set_xlabel("robot time (s)")
        top.set_title("error against frames and seconds")
    for ax in (top, bottom):
        ax.grid(True, which="major", lw=0.3)
    return _save(fig, out, "errors", fmt, _note(data))


def omega(data: LogData, out: Path, fmt: str = "png") -> Path:
    """The appearance parameters against moves (the paper's Figure 4f)."""
    fig, ax = plt.subplots(figsize=FIGSIZE)
    moves = np.array([m.move for m in data.moves])
    values = np.array([m.omega for m in data.moves if m.omega.size]) if data.moves else None
    if values is not None and values.size:
        for i, label in enumerate(data.labels[: values.shape[1]]):
            ax.plot(moves[: len(values)], values[:, i], label=label, lw=1)
        ax.legend(ncol=3, fontsize=7)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("move")
    ax.set_ylabel("appearance parameter")
    ax.set_title("omega against moves")
    return _save(fig, out, "omega", fmt, _note(data))


def _contours(image: np.ndarray) -> list[np.ndarray]:
    mask = (image >= 128).astype(np.uint8)
    found, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    return [c[:, 0, :] for c in found if len(c) >= 3]


def contour_views(data: LogData) -> tuple[list[tuple[str, list[np.ndarray], str]], str]:
    """What the contours figure draws, (name, outlines, colour) per view, and its title: the
    outlines the contour extractor took, as the log recorded them (``/camera/annotations``),
    at the target, the first and the last move that has them; for a log without recorded
    outlines, re-extracted from its images by a threshold (right for plain scenes only)."""
    drawn = [m for m in data.moves if m.outlines]
    if data.target_outlines and drawn:
        return [("target", data.target_outlines, "k"),
                ("start", list(drawn[0].outlines), "tab:green"),
                ("final", list(drawn[-1].outlines), "tab:red")], "landmark contours (as tracked)"
    views = [(name, _contours(image), colour) for name, image, colour in (
        ("target", data.target_image, "k"), ("start", data.start_image, "tab:green"),
        ("final", data.final_image, "tab:red")) if image is not None]
    return views, ("landmark contours (from the recorded images)"
                   if data.counts.get("/camera/annotations") else
                   "landmark contours (re-extracted: a log written before outlines were "
                   "recorded)")


def contours(data: LogData, out: Path, fmt: str = "png") -> Path:
    """Landmark contours at target, start and final pose (Fig. 4d), see :func:`contour_views`."""
    fig, ax = plt.subplots(figsize=FIGSIZE)
    views, title = contour_views(data)
    for name, outlines, colour in views:
        for i, c in enumerate(outlines):
            loop = np.vstack([c, c[:1]])
            ax.plot(loop[:, 0], loop[:, 1], color=colour, lw=1.2, label=name if i == 0 else None)
    shape = next((im.shape for im in (data.target_image, data.start_image)
                  if im is not None), None)
    if shape is not None:
        ax.set_xlim(0, shape[1])
        ax.set_ylim(shape[0], 0)
    ax.set_aspect("equal")
    if ax.get_legend_handles_labels()[0]:  # nothing found above the threshold: no legend
        ax.legend()
    ax.set_title(title)
    return _save(fig, out, "contours", fmt, _note(data))


def step_limits(data: LogData, out: Path, fmt: str = "png") -> Path:
    """Step limits per axis and the deliberate (calibration / perturbation) moves over time."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=FIGSIZE, sharex=True)
    moves = np.array([m.move for m in data.moves])
    if len(moves):
        limits = np.array([m.step_limit for m in data.moves])
        for i, name in enumerate(data.actuator_names[: limits.shape[1]]):
            top.plot(moves, limits[:, i], label=name, lw=1)
        top.legend(ncol=3, fontsize=7)
        for kind, marker in (("calibration", "o"), ("perturbation", "x"), ("fixation", "^"),
                             ("step", "."), ("pulse", "o"), ("frame", ".")):
            sel = [m for m in data.moves if m.kind == kind]
            if sel:
                bottom.scatter([m.move for m in sel],
                               [float(np.abs(m.command).max()) for m in sel],
                               marker=marker, s=10, label=kind)
        bottom.legend(fontsize=7)
    top.set_ylabel("step limit")
    bottom.set_ylabel("largest |command|")
    bottom.set_xlabel("move")
    top.set_title("step limits and deliberate moves")
    return _save(fig, out, "step_limits", fmt, _note(data))


def joint_errors(data: LogData, out: Path, fmt: str = "png") -> Path:
    """Target joint angles minus those at each move (the paper's Figure 4e)."""
    fig, ax = plt.subplots(figsize=FIGSIZE)
    sel = [m for m in data.moves if m.joints is not None and m.target_joints is not None]
    if sel:
        err = np.array([np.asarray(m.target_joints) - np.asarray(m.joints) for m in sel])
        for i, name in enumerate(data.joint_names or range(err.shape[1])):
            ax.plot([m.move for m in sel], err[:, i], label=str(name), lw=1)
        ax.legend()
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("move")
    ax.set_ylabel("target - joint angle (deg)")
    ax.set_title("joint angle errors")
    return _save(fig, out, "joint_errors", fmt, _note(data))


def joint_limits(data: LogData, out: Path, fmt: str = "png") -> Path:
    """Each joint's value against moves between its limits (dashed), one panel a joint."""
    sel = [m for m in data.moves if m.joints is not None]
    first = sel[0].joints if sel else None
    n = 1 if first is None else len(first)
    cols = min(n, 4)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.4 * rows), squeeze=False)
    values = np.array([m.joints for m in sel]) if sel else np.zeros((0, n))
    for i, ax in enumerate(axes.ravel()):
        if i >= n:
            ax.axis("off")
            continue
        ax.plot([m.move for m in sel], values[:, i], lw=1)
        if data.joint_limits is not None:
            for v in data.joint_limits[i]:
                if np.isfinite(v):
                    ax.axhline(v, color="r", ls="--", lw=0.8)
        name = data.joint_names[i] if i < len(data.joint_names) else f"joint {i + 1}"
        ax.set_title(name, fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle("joints against their limits (dashed)")
    fig.supxlabel("move")
    return _save(fig, out, "joint_limits", fmt, _note(data))


def replay_figures(data: LogData, out: Path, fmt: str = "png") -> list[Path]:
    """The figures a log can give: no trajectory or pose errors without poses (a rig that
    gives no truth), no step limits without commands (``uvs track``)."""
    posed = any(m.cam2world is not None for m in data.moves)
    commanded = any(m.command.size for m in data.moves)
    figures = ([trajectory, errors] if posed else []) + [omega, contours] \
        + ([step_limits] if commanded else [])
    if any(m.joints is not None for m in data.moves):
        figures += [joint_errors, joint_limits]
    return [f(data, out, fmt) for f in figures]


def quiver_figure(positions: np.ndarray, movement: np.ndarray, away: np.ndarray,
                  depths: tuple[float, ...] | np.ndarray, target: np.ndarray,
                  ambiguous: np.ndarray, path: Path, log_scale: bool = True) -> Path:
    """The x, y components of the commanded movement, one panel per depth (Figure 6).

    Arrows away from the target are red. With ``log_scale`` an arrow's length grows with
    log(1 + |m| / median |m|), so small and huge movements both show; lengths are capped at
    1.5 grid spacings; directions are exact.
    """
    n = len(depths)
    fig, axes = plt.subplots(1, n, figsize=(5.0 * n, 5.2), squeeze=False)
    mxy = movement[..., :2]
    mag = np.linalg.norm(mxy, axis=-1)
    finite = np.isfinite(mag) & (mag > 0)
    ref = float(np.median(mag[finite])) if finite.any() else 1.0
    spacing = float(np.ptp(positions[0, :, :, 0])) / max(positions.shape[2] - 1, 1)
    # lengths scaled so that the 90th percentile is 0.9 grid spacings, capped at 1.5 spacings
    length = np.log1p(mag / ref) if log_scale else mag.copy()
    top = float(np.percentile(length[finite], 90)) if finite.any() else 1.0
    length = np.minimum(length * 0.9 * spacing / max(top, 1e-12), 1.5 * spacing)
    with np.errstate(invalid="ignore", divide="ignore"):
        uv = mxy / mag[..., None] * length[..., None]
    for d, ax in enumerate(axes[0]):
        p = positions[d]
        good, bad = ~away[d], away[d]
        for sel, colour in ((good, "tab:blue"), (bad, "tab:red")):
            ax.quiver(p[..., 0][sel], p[..., 1][sel], uv[d][..., 0][sel], uv[d][..., 1][sel],
                      color=colour, angles="xy", scale_units="xy", scale=1.0, width=0.004)
        ax.scatter(p[..., 0], p[..., 1], marker="*", s=4, color="0.5")
        ax.scatter([target[0]], [target[1]], marker="o", s=80, facecolors="none",
                   edgecolors="k", label="target")
        for i, amb in enumerate(ambiguous):
            ax.scatter([amb[0]], [amb[1]], marker="x", s=80, color="tab:purple",
                       label=f"ambiguous viewpoint L{i} (z = {amb[2]:.1f})")
        share = bad[np.isfinite(mag[d])].mean() if np.isfinite(mag[d]).any() else 0.0
        ax.set_title(f"z = {depths[d]:g}: {100 * share:.1f}% move away")
        ax.set_aspect("equal")
        ax.set_xlabel("x")
        ax.set_ylabel("y")
    axes[0][0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fmt = path.suffix.lstrip(".") or "png"
    fig.savefig(path, dpi=DPI, format=fmt)
    plt.close(fig)
    return path


def bench_figures(trials, out: Path, fmt: str = "png") -> list[Path]:
    """Success against noise, the distribution of moves, and path ratios, per method."""
    from uvs.bench.intervals import wilson
    from uvs.bench.report import groups

    by = groups(trials)
    methods = sorted({m for m, _ in by})
    noises = sorted({n for _, n in by})
    paths = []
    fig, ax = plt.subplots(figsize=FIGSIZE)
    for m in methods:
        rates, low, high = [], [], []
        for n in noises:
            ts = by.get((m, n), [])
            ok = sum(t.success for t in ts)
            lo, hi = wilson(ok, len(ts))
            rates.append(100 * ok / len(ts) if ts else np.nan)
            low.append(100 * lo)
            high.append(100 * hi)
        r = np.array(rates)
        below = np.maximum(r - np.array(low), 0.0)  # rounding must not make a bar negative
        above = np.maximum(np.array(high) - r, 0.0)
        ax.errorbar(noises, r, yerr=[below, above], fmt="-o",
                    capsize=3, label=m)
    ax.set_xlabel("pixel noise (px)")
    ax.set_ylabel("success (%), 95% Wilson interval")
    ax.set_ylim(-5, 105)
    ax.legend()
    ax.set_title("success against noise")
    paths.append(_save(fig, out, "success_vs_noise", fmt))
    for key, name, label in (("moves", "moves", "moves"),
                             ("path_ratio", "path_ratios", "path length / straight distance")):
        fig, ax = plt.subplots(figsize=FIGSIZE)
        data = [[getattr(t, key) for t in by[(m, noises[0])]] for m in methods
                if (m, noises[0]) in by]
        ax.boxplot(data, tick_labels=[m for m in methods if (m, noises[0]) in by])
        ax.set_ylabel(label)
        ax.set_title(f"{label} at noise {noises[0]:g} px")
        if key == "moves":
            ax.set_yscale("log")
        paths.append(_save(fig, out, name, fmt))
    return paths
