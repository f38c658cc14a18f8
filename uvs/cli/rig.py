"""``uvs run`` of a rig spec: the rig made, guarded and servoed; every ending stops it."""

from __future__ import annotations

import sys
from pathlib import Path

import click
import numpy as np

from uvs.errors import UvsError
from uvs.spec.rig import RigSpec


def run_rig(spec: RigSpec, text: str, spec_path: str, log_path: str | None, no_log: bool,
            live: bool, host: str, port: int, dry_run: bool) -> None:
    from uvs.cli.bad_input import BadInput
    from uvs.cli.outputs import check_file
    from uvs.rigs.contract import RigFault
    from uvs.runs.rig_run import RigRun, rig_summary
    from uvs.runs.rig_session import logged_rig_run
    from uvs.runs.run import RunResult
    from uvs.runs.session import Interrupts, default_log_path

    path = None
    if not no_log:
        path = check_file("--log" if log_path else "log.dir", log_path or
                          default_log_path(spec), inputs=[spec_path])  # type: ignore[arg-type]

    def show(command: np.ndarray, note: str) -> None:
        if dry_run:
            click.echo("dry run: would move " + " ".join(f"{v:+.4g}" for v in command)
                       + (f" ({note})" if note else ""))

    interrupts = Interrupts().install()
    try:
        run = RigRun(spec, dry_run=dry_run, on_command=show)
    except RigFault as early:  # the rig failed while being set up: nothing was logged
        raise BadInput(str(early)) from None
    except UvsError as exc:
        raise BadInput(str(exc)) from None
    server = None
    fault: RigFault | None = None
    result: RunResult | None = None
    try:
        if live:
            from uvs.log.live import LiveServer

            server = LiveServer(host, port)
            click.echo(f"live: {server.url} (Foxglove: open connection, Foxglove WebSocket)")
        if path is None:
            try:
                for _ in run.moves():
                    if interrupts.requested:
                        break
                result = run.result if run.result is not None else run.interrupt()
            except KeyboardInterrupt:
                result = run.interrupt()
            except RigFault as exc:
                fault = exc
                result = run.interrupt("rig_error", str(exc))
        else:
            try:
                result = logged_rig_run(run, text, Path(path), " ".join(sys.argv),
                                        interrupts=interrupts, live=server)
            except RigFault as exc:
                fault = exc
                result = run.result
    finally:
        run.guard.stop()
        note = run.guard.close()
        if server is not None:
            server.close()
    click.echo(f"{spec.name}: {spec.servo.method} through rig {spec.rig.driver}"
               + (" (dry run: nothing moved)" if dry_run else ""))
    if result is not None:
        click.echo(rig_summary(run, result))
    if note or getattr(run, "stop_note", ""):
        click.echo(f"warning: {note or run.stop_note}", err=True)
    if path is not None:
        click.echo(f"log: {path}")
    if fault is not None:
        click.echo(f"error: {fault} (the rig was stopped; the log is finished)", err=True)
        sys.exit(1)
    if result is not None and result.outcome.status == "interrupted":
        sys.exit(130)


def capture_target(spec: RigSpec) -> list[Path]:
    """The rig's ``target_view()`` (image, labels) written where the spec's target names."""
    import cv2

    from uvs.rigs.contract import RigError, grey_of
    from uvs.rigs.driver import build_rig
    from uvs.rigs.target import masks_of

    rig = build_rig(spec.rig.driver, spec.rig.options, Path("."))
    if not hasattr(rig, "target_view"):
        raise RigError("rig.target_view: the rig has none; take the target image with its "
                       "camera and draw the label image by hand (docs/rigs.md)")
    if not isinstance(spec.target.landmarks, str):
        raise RigError("target.landmarks: polygons; uvs capture writes a label image path")
    try:
        image, labels = rig.target_view()
    except Exception as exc:
        raise RigError(f"rig.target_view() raised {type(exc).__name__}: {exc}") from None
    grey = grey_of(image, "rig.target_view")
    labels = np.asarray(labels, np.uint16)
    if labels.shape != grey.shape:
        raise RigError(f"rig.target_view: labels {labels.shape}, image {grey.shape}")
    masks_of(labels, "rig.target_view")
    out = []
    for name, data in ((spec.target.image, image),
                       (spec.target.landmarks, labels.astype(np.uint8 if labels.max() < 256
                                                             else np.uint16))):
        path = Path(name)
        path.parent.mkdir(parents=True, exist_ok=True)
        if not cv2.imwrite(str(path), np.asarray(data)):
            raise RigError(f"{path}: could not be written")
        out.append(path)
    if hasattr(rig, "close"):
        rig.close()
    return out


def track_source(source: str, target: str, landmarks: str, log_path: str | None,
                 max_frames: int | None) -> None:
    """``uvs track``: the summary of frames tracked and lost; the log where asked."""
    from uvs.cli.bad_input import BadInput
    from uvs.cli.outputs import check_file
    from uvs.log import RunLog
    from uvs.rigs.target import label_png, read_grey, read_labels
    from uvs.runs.session import Interrupts, drive
    from uvs.runs.track import Track, frames_of, track_metadata

    try:
        image = read_grey(Path(target), "--target")
        masks = read_labels(Path(landmarks), image.shape, "--landmarks")
    except UvsError as exc:
        raise BadInput(str(exc)) from None
    job = Track(image, masks)
    frames = frames_of(source, max_frames)
    try:
        first = next(frames)
    except StopIteration:
        raise BadInput(f"SOURCE: {source}: no frame") from None
    except UvsError as exc:
        raise BadInput(str(exc)) from None

    def all_frames():
        yield first
        yield from frames

    moves = job.moves(all_frames())
    interrupts = Interrupts().install()
    interrupted = False
    try:
        if log_path is None:
            for _ in moves:
                if interrupts.requested:
                    interrupted = True
                    break
        else:
            path = check_file("--log", log_path, inputs=[target, landmarks])
            spec_text = (f"# uvs track\nsource: {source}\ntarget: {target}\n"
                         f"landmarks: {landmarks}\n")
            log = RunLog(path, spec_text, track_metadata(source, target, landmarks,
                                                        " ".join(sys.argv)),
                         "track", (), job.layout.labels(), annotate=True)
            status = "tracked"
            try:
                log.write_scene([], image, None, job.target_outlines())
                log.attach("target_labels.png", "image/png", label_png(job.masks))
                drive(moves, log, interrupts, None)
                interrupted = interrupts.requested
            except KeyboardInterrupt:
                interrupted = True
            finally:
                s = job.summary
                status = "interrupted" if interrupted else status
                log.close({"status": status, "reason": s.text(), "moves": str(s.frames),
                           "frames": str(s.frames), "tracked": str(s.tracked),
                           "lost": str(s.lost)}, s.frames)
    except KeyboardInterrupt:
        interrupted = True
    except UvsError as exc:
        raise BadInput(str(exc)) from None
    click.echo(job.summary.text())
    if log_path is not None:
        click.echo(f"log: {log_path}")
    if interrupted:
        sys.exit(130)


def bench_rig(spec: RigSpec, spec_path: str, count: int, methods: list[str], out: Path,
              report_path: str | None, started: float) -> None:
    """``uvs bench`` of a rig spec (:mod:`uvs.runs.rig_bench`): the table, results.csv and,
    with ``--report``, a report."""
    import csv
    import time

    from uvs.bench.published import argv, write_report
    from uvs.runs.rig_bench import bench_table, rig_bench

    rows = rig_bench(spec, count, methods,
                     lambda row: click.echo(f"{row['method']} start {row['start']}: "
                                            f"{row['status']}, {row['moves']} moves", err=True))
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "results.csv", "w", newline="", encoding="utf-8") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    body = bench_table(spec, count, methods, rows)
    click.echo(body)
    click.echo(f"results: {out / 'results.csv'}")
    if report_path:
        write_report(report_path, argv("uvs", sys.argv[1:]), str(spec.seed), body,
                     time.monotonic() - started)
