"""The ``uvs`` command line: thin commands that parse, call the library and report."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from uvs import __version__
from uvs.cli.bad_input import BadInput
from uvs.errors import SpecError, UvsError

DEFAULT_SPEC = "experiments/default.yaml"




def _load(path: str, rigs: bool = False):
    """A spec and its text; a rig spec only where the command takes one (``rigs``)."""
    from uvs.spec.rig import RigSpec, load_any

    try:
        loaded, text = load_any(path)
    except SpecError as exc:
        raise BadInput(str(exc)) from None
    if isinstance(loaded, RigSpec) and not rigs:
        command = click.get_current_context().info_name
        raise BadInput(f"{path}: rig: a rig spec (rig.driver) runs with uvs run and uvs "
                       f"validate; uvs {command} needs a simulated spec")
    return loaded, text


class _Commands(click.Group):
    """Every command: errors uvs raises on purpose and failed reads or writes end with exit 2
    and one line, never a traceback."""

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except UvsError as exc:
            raise BadInput(str(exc)) from None
        except OSError as exc:
            where = f"{exc.filename}: " if exc.filename else ""
            raise BadInput(f"{where}{exc.strerror or exc}") from None


def _terminate_as_interrupt() -> None:
    """SIGTERM ends a bench or a field like Ctrl-C: queued work is dropped, workers stop."""
    import signal

    def handler(signum, frame):  # noqa: ARG001
        raise KeyboardInterrupt

    try:
        signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        pass


def _numbers(option: str, text: str, low: float, high: float, most: int) -> tuple[float, ...]:
    """A comma-separated list of distinct finite numbers in [low, high]."""
    import math

    items = [v.strip() for v in text.split(",")]
    if not text.strip() or any(not v for v in items):
        raise BadInput(f"{option}: expected numbers separated by commas, got {text!r}")
    out: list[float] = []
    for v in items:
        try:
            x = float(v)
        except ValueError:
            raise BadInput(f"{option}: {v!r} is not a number") from None
        if not math.isfinite(x) or not low <= x <= high:
            raise BadInput(f"{option}: {v} is outside [{low:g}, {high:g}]")
        if x in out:
            raise BadInput(f"{option}: {v} is given twice")
        out.append(x)
    if len(out) > most:
        raise BadInput(f"{option}: at most {most} values, got {len(out)}")
    return tuple(out)


class _Finite(click.ParamType):
    """A finite float in (low, high]."""

    name = "number"

    def __init__(self, low: float, high: float):
        self.low, self.high = low, high

    def convert(self, value, param, ctx):
        import math

        try:
            x = float(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r} is not a number", param, ctx)
        if not math.isfinite(x) or not self.low < x <= self.high:
            self.fail(f"{value} is outside ({self.low:g}, {self.high:g}]", param, ctx)
        return x


class _Pace(_Finite):
    """Seconds to wait after each move, or ``realtime``: the simulated time's own pace."""

    name = "seconds|realtime"

    def convert(self, value, param, ctx):
        if isinstance(value, str) and value.strip().lower() == "realtime":
            return "realtime"
        return super().convert(value, param, ctx)


@click.group(cls=_Commands, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="uvs")
def main() -> None:
    """uvs: uncalibrated visual servoing experiments (Spratling & Cipolla)."""


def _replay_field(field, log: str, out_dir: str | None, fmt: str) -> None:
    """Redraw a quiver figure from a field log alone."""
    import numpy as np

    from uvs.plots.figures import quiver_figure
    from uvs.runs.quiver import FieldSpec, Sample, assemble
    from uvs.spec.schema import parse_spec, with_appearance

    if field.state != "complete":
        click.echo(f"warning: {log} is {field.state} ("
                   f"{'; '.join(field.problems) or 'the quiver run did not finish it'}); "
                   f"recovered {len(field.samples)} grid poses", err=True)
    meta = field.meta
    spec = with_appearance(parse_spec(field.spec_text, f"{log}: spec.yaml"),
                           meta.get("appearance"), f"{log}: uvs.field appearance")
    try:
        fs = FieldSpec(_numbers("depths", meta["depths"], -1e4, 1e4, 10), int(meta["grid"]),
                       float(meta["extent"]), meta["orientation"])
        samples = [Sample((int(d["index"][0]), int(d["index"][1]), int(d["index"][2])),
                          d["cam2world"],
                          np.array(d["omega"], float),
                          np.array(d["jacobian"], float).reshape(d["rows"], d["cols"]),
                          np.array(d["movement"], float)) for d in field.samples]
        result = assemble(spec, fs, samples)
    except (KeyError, ValueError, TypeError, IndexError) as exc:
        raise BadInput(f"{log}: a uvs field log with damaged records ({type(exc).__name__}: "
                       f"{exc})") from None
    total = len(fs.depths) * fs.grid ** 2
    if not samples:
        raise BadInput(f"{log}: no grid pose recovered of {total} (the log is {field.state}): "
                       f"nothing to draw")
    click.echo(f"field: {meta.get('spec_name')} ({len(samples)} of {total} grid poses"
               f"{'' if len(samples) == total else ': the log is truncated'}, "
               f"{meta.get('projection')}, {meta.get('appearance', 'affine')} appearance)")
    counts = np.isfinite(result.movement).all(axis=-1).sum(axis=(1, 2))
    for z, share, n in zip(fs.depths, result.away_fraction(), counts, strict=True):
        if n == 0:
            click.echo(f"z = {z:g}: no grid pose recovered")
        else:
            click.echo(f"z = {z:g}: {100 * share:.1f}% of {n} positions command a movement "
                       f"away from the target")
    target = Path(out_dir) if out_dir else Path(log).with_name(Path(log).stem + "-figures")
    path = quiver_figure(result.positions, result.movement, result.away, fs.depths,
                         result.target, result.ambiguous, target / f"quiver.{fmt}")
    click.echo(f"figure: {path}")


@main.command()
@click.argument("spec", default=DEFAULT_SPEC, type=click.Path(dir_okay=False))
@click.option("--log", "log_path", type=click.Path(dir_okay=False),
              help="Write the MCAP log here (default: <log.dir>/<name>-<UTC time>.mcap).")
@click.option("--no-log", is_flag=True, help="Run without writing a log.")
@click.option("--live", is_flag=True,
              help="Serve the run to Foxglove over WebSocket while it goes (foxglove-sdk).")
@click.option("--host", default="127.0.0.1", show_default=True, help="--live: address.")
@click.option("--port", type=click.IntRange(0, 65535), default=8765, show_default=True,
              help="--live: port (0: any free one).")
@click.option("--pace", type=_Pace(-1e-9, 60), default=0.0, show_default=True,
              help="--live: seconds to wait after each move, so that it can be watched; "
                   "realtime: at the simulated time's pace (continuous timing: the frame "
                   "rate; look-then-move: 0.1 s a move).")
@click.option("--dry-run", is_flag=True,
              help="A rig spec: measure and print each command, never move the rig.")
def run(spec: str, log_path: str | None, no_log: bool, live: bool, host: str, port: int,
        pace: float | str, dry_run: bool) -> None:
    """Run the experiment SPEC (default: experiments/default.yaml) and print a summary.

    A rig spec (one with rig.driver) servos your own camera and robot (docs/rigs.md)."""
    from uvs.cli.outputs import check_file
    from uvs.runs.run import run_spec
    from uvs.runs.session import Interrupts, default_log_path, logged_run

    if no_log and log_path:
        raise BadInput("--log and --no-log: give one of them")
    if live and no_log:
        raise BadInput("--live and --no-log: live viewing serves what the log records")
    if pace and not live:
        raise BadInput("--pace: only with --live")
    from uvs.spec.rig import RigSpec

    loaded, text = _load(spec, rigs=True)
    if isinstance(loaded, RigSpec):
        from uvs.cli.rig import run_rig

        return run_rig(loaded, text, spec, log_path, no_log, live, host, port, dry_run)
    if dry_run:
        raise BadInput("--dry-run: only with a rig spec (rig.driver); a simulated run moves "
                       "nothing real")
    path = None
    if not no_log:
        path = check_file("--log" if log_path else "log.dir", log_path or
                          default_log_path(loaded), inputs=[spec])
    server = None
    if live:
        from uvs.log.live import LiveServer

        server = LiveServer(host, port)
        click.echo(f"live: {server.url} (Foxglove: open connection, Foxglove WebSocket)")
    if path is None:
        result = run_spec(loaded)
    else:
        import time

        start = time.monotonic()

        def wait(move) -> None:
            """--pace: a fixed wait after each move, or until the wall clock reaches the
            move's simulated time (realtime)."""
            if pace == "realtime":
                due = move.time if move.time is not None else 0.1 * move.move
                time.sleep(max(0.0, start + due - time.monotonic()))
            else:
                time.sleep(float(pace))

        try:
            result = logged_run(loaded, text, path, " ".join(sys.argv),
                                interrupts=Interrupts().install(), live=server,
                                on_move=wait if pace else None)
        except OSError as exc:
            raise BadInput(f"{path}: the log could not be written ({exc.strerror or exc}); "
                           f"what was written before is kept (uvs replay {path})") from None
        finally:
            if server is not None:
                server.close()
    click.echo(f"{loaded.name}: {loaded.servo.method}"
               + (" (CALIBRATED baseline: told the focal length and depths)"
                  if loaded.servo.method == "ibvs" else "")
               + (" (projective appearance)" if loaded.appearance == "projective"
                  and loaded.servo.method != "ibvs" else ""))
    click.echo(result.summary())
    if path is not None:
        click.echo(f"log: {path}")
    if result.outcome.status == "interrupted":
        sys.exit(130)


@main.command()
@click.argument("logs", nargs=-1, required=True, type=click.Path(dir_okay=False, exists=True))
@click.option("--out", "out_dir", type=click.Path(file_okay=False),
              help="Folder for the figures (default: next to the (first) log, "
                   "<log stem>-figures).")
@click.option("--format", "fmt", type=click.Choice(["png", "svg", "pdf"]), default="png",
              show_default=True)
@click.option("--verify", is_flag=True,
              help="Recompute omega from the recorded images and points; report the difference.")
@click.option("--repair", "repair_to", type=click.Path(dir_okay=False),
              help="Write a complete, indexed copy of the log here.")
def replay(logs: tuple[str, ...], out_dir: str | None, fmt: str, verify: bool,
           repair_to: str | None) -> None:
    """Summarise a run log and regenerate its figures from the log alone; with several run
    logs, summarise each and draw their trajectories in one figure."""
    if len(logs) > 1:
        _replay_several(logs, out_dir, fmt, verify, repair_to)
        return
    _replay_one(logs[0], out_dir, fmt, verify, repair_to)


def _replay_several(logs: tuple[str, ...], out_dir: str | None, fmt: str, verify: bool,
                    repair_to: str | None) -> None:
    from uvs.cli.outputs import check_folder
    from uvs.log import log_kind, read_log
    from uvs.plots.figures import trajectories

    if repair_to:
        raise BadInput("--repair: give one log to repair")
    if verify:
        raise BadInput("--verify: give one log to verify")
    for log in logs:
        if log_kind(log) != "run":
            raise BadInput(f"{log}: a field log; several logs are compared as run logs only")
    target = check_folder("--out" if out_dir else "LOG", out_dir or Path(logs[0]).with_name(
        Path(logs[0]).stem + "-figures"))
    runs: list = []
    for log in logs:
        data = read_log(log, keep_images=False)
        res = data.result
        name = f"{data.run.get('spec_name', Path(log).stem)} ({data.method or '?'})"
        if any(n.startswith(name) for n, _d in runs):
            name += f" [{Path(log).name}]"
        click.echo(f"{log}: {name}: {res.get('status', 'unknown')}, "
                   f"{sum(1 for m in data.moves if m.move > 0)} moves"
                   + (f", position error {res['position_error']}" if "position_error" in res
                      else "") + ("" if data.state == "complete" else f" ({data.state})"))
        runs.append((name, data))
    click.echo(f"figure: {trajectories(runs, target, fmt)}")


def _replay_one(log: str, out_dir: str | None, fmt: str, verify: bool,
                repair_to: str | None) -> None:
    from uvs.cli.outputs import check_file, check_folder
    from uvs.log import log_kind, read_field, read_log, repair

    if repair_to:
        check_file("--repair", repair_to, inputs=[log])
    if out_dir:
        check_folder("--out", out_dir)
    if log_kind(log) == "field":
        field = read_field(log)
        if repair_to:
            click.echo(f"repaired: {repair_to} ({repair(log, repair_to)} messages)")
        _replay_field(field, log, out_dir, fmt)
        return
    verifier = None
    if verify:
        from uvs.runs.verify import Verifier

        def check(move, data) -> None:
            nonlocal verifier
            if verifier is None:
                verifier = Verifier(data)
            verifier.add(move)

    data = read_log(log, keep_images=False, on_move=check if verify else None)
    if data.state == "truncated":
        click.echo(f"warning: {log} is truncated (the run did not finish it); "
                   f"recovered {len(data.moves)} moves", err=True)
    elif data.state == "corrupt":
        click.echo(f"warning: {log} is corrupt: {'; '.join(data.problems[:3])}"
                   f"{' ...' if len(data.problems) > 3 else ''}; recovered "
                   f"{len(data.moves)} moves from the intact parts", err=True)
    res = data.result
    click.echo(f"spec: {data.run.get('spec_name', '?')}  method: {data.method or '?'}  "
               + ("(CALIBRATED baseline)" if data.method == "ibvs" else
                  f"appearance: {data.run.get('appearance', 'affine')}"))
    click.echo(f"status: {res.get('status', 'unknown (no result recorded)')}"
               + (f" ({res['reason']})" if "reason" in res else ""))
    moves = sum(1 for m in data.moves if m.move > 0)
    click.echo(f"moves: {moves}"
               + (f"  final position error: {res['position_error']}  orientation error: "
                  f"{res['orientation_error_deg']} deg" if "position_error" in res else ""))
    if repair_to:
        count = repair(log, repair_to)
        click.echo(f"repaired: {repair_to} ({count} messages)")
    if verify:
        from uvs.runs.verify import Verifier

        click.echo((verifier or Verifier(data)).report())
    if not data.moves:
        click.echo("no moves recovered: no figures")
        return
    from uvs.plots.figures import replay_figures

    target = Path(out_dir) if out_dir else Path(log).with_name(Path(log).stem + "-figures")
    for path in replay_figures(data, target, fmt):
        click.echo(f"figure: {path}")


@main.command()
@click.argument("source")
@click.option("--target", "target", required=True, type=click.Path(dir_okay=False),
              help="The target image (what the camera sees at the target).")
@click.option("--landmarks", "landmarks", required=True, type=click.Path(dir_okay=False),
              help="Its label image: 0 nothing, k landmark k.")
@click.option("--log", "log_path", type=click.Path(dir_okay=False),
              help="Write every frame, omega and the outlines to this MCAP log.")
@click.option("--max-frames", type=click.IntRange(1, 10_000_000), default=None,
              help="Stop after this many frames (a camera runs until Ctrl-C otherwise).")
def track(source: str, target: str, landmarks: str, log_path: str | None,
          max_frames: int | None) -> None:
    """omega of the landmarks of a target image in every frame of SOURCE: a video file, a
    folder of images, or a camera index."""
    from uvs.cli.rig import track_source

    track_source(source, target, landmarks, log_path, max_frames)


@main.command()
@click.argument("spec", type=click.Path(dir_okay=False))
def capture(spec: str) -> None:
    """Write a rig spec's target image and label image from its rig's target_view()."""
    from uvs.cli.rig import capture_target
    from uvs.spec.rig import load_rig_spec

    try:
        loaded, _text = load_rig_spec(spec, target=False)
    except SpecError as exc:
        raise BadInput(str(exc)) from None
    for path in capture_target(loaded):
        click.echo(f"wrote {path}")


@main.command()
@click.argument("spec", type=click.Path(dir_okay=False))
def validate(spec: str) -> None:
    """Check SPEC and report the first problem (exit 2) or 'ok'."""
    from uvs.spec.rig import RigSpec

    loaded, _text = _load(spec, rigs=True)
    if isinstance(loaded, RigSpec):
        click.echo(f"{spec}: ok ({loaded.name}, rig {loaded.rig.driver}, "
                   f"{loaded.servo.method}; the rig itself is checked by uvs run)")
        return
    for warning in loaded.warnings():
        click.echo(f"warning: {spec}: {warning}", err=True)
    click.echo(f"{spec}: ok ({loaded.name}, {len(loaded.landmarks)} landmark(s), "
               f"{loaded.robot.model}, {loaded.servo.method})")


@main.command()
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("--depths", default="-5,-10,-15", show_default=True,
              help="Camera z of each panel, comma-separated.")
@click.option("--grid", type=click.IntRange(2, 201), default=21, show_default=True,
              help="Grid positions per side.")
@click.option("--extent", type=_Finite(0, 1e4), default=10.0,
              show_default=True, help="The grid spans +-extent around the target in x and y.")
@click.option("--orientation", type=click.Choice(["fixate", "target"]), default="fixate",
              show_default=True, help="Camera orientation at each grid position.")
@click.option("--projection", type=click.Choice(["perspective", "weak_perspective"]),
              default=None, help="Override the spec's projection.")
@click.option("--appearance", type=click.Choice(["affine", "projective"]), default=None,
              help="Override the spec's appearance (affine: 6, projective: 8 per landmark).")
@click.option("--out", "out_path", type=click.Path(dir_okay=False), default=None,
              help="Figure file (.png, .svg, .pdf); default <name>-quiver.png in log.dir.")
@click.option("--data", "data_path", type=click.Path(dir_okay=False), default=None,
              help="Write the field as .csv or .npz.")
@click.option("--log", "log_path", type=click.Path(dir_okay=False), default=None,
              help="Record the field to an MCAP log that `uvs replay` redraws.")
@click.option("--linear", is_flag=True, help="Arrow length proportional to |movement|.")
@click.option("--jobs", type=click.IntRange(1, 64), default=2, show_default=True,
              help="Processes to compute the field with.")
@click.option("--report", "report_path", type=click.Path(dir_okay=False), default=None,
              help="Write the shares as a Markdown report for the documentation (.md).")
def quiver(spec: str, depths: str, grid: int, extent: float, orientation: str,
           projection: str | None, appearance: str | None, out_path: str | None,
           data_path: str | None, log_path: str | None, linear: bool, jobs: int,
           report_path: str | None) -> None:
    """Draw the movement field of the full estimated Jacobian (the paper's Figure 6)."""
    import time

    started = time.monotonic()
    from uvs.cli.outputs import check_file
    from uvs.plots.figures import quiver_figure
    from uvs.runs.quiver import FieldSpec, compute_field, depth_problem, save_data
    from uvs.spec.schema import with_appearance

    z = _numbers("--depths", depths, -1e4, 1e4, 10)
    loaded, text = _load(spec)
    loaded = with_appearance(loaded, appearance, "--appearance")
    if loaded.robot.model != "free_flyer":
        raise BadInput(f"{spec}: robot.model: quiver places a free-flying camera on the grid "
                       f"(got {loaded.robot.model})")
    problem = depth_problem(loaded, z)
    if problem:
        raise BadInput(f"--depths: {problem}")
    path = Path(out_path) if out_path else Path(loaded.log.dir) / f"{loaded.name}-quiver.png"
    given = [(opt, p) for opt, p in (("--data", data_path), ("--log", log_path),
                                     ("--report", report_path)) if p]
    for opt, p in [("--out" if out_path else "log.dir", str(path))] + given:
        if sum(Path(p).resolve() == Path(q).resolve() for _o, q in given + [("", str(path))]) > 1:
            raise BadInput(f"{opt} {p}: the same file is given for two outputs")
    check_file("--out" if out_path else "log.dir", path, [spec], (".png", ".svg", ".pdf"))
    if data_path:
        check_file("--data", data_path, [spec], (".csv", ".npz"))
    if log_path:
        check_file("--log", log_path, [spec])
    if report_path:
        check_file("--report", report_path, [spec], (".md",))
    field = FieldSpec(z, grid, extent, orientation)
    _terminate_as_interrupt()
    total = len(field.depths) * grid * grid
    keep = log_path is not None and loaded.features == "contours"
    with click.progressbar(length=total, label="field", file=sys.stderr,
                           hidden=not sys.stderr.isatty()) as bar:
        result, samples = compute_field(loaded, field, projection, jobs, keep, bar.update)
    fractions = result.away_fraction()
    for depth, share in zip(field.depths, fractions, strict=True):
        click.echo(f"z = {depth:g}: {100 * share:.1f}% of {grid * grid} positions command a "
                   f"movement away from the target")
    for i, amb in enumerate(result.ambiguous):
        click.echo(f"landmark {i}: weak-perspective ambiguous viewpoint at "
                   f"({amb[0]:.2f}, {amb[1]:.2f}, {amb[2]:.2f})")
    quiver_figure(result.positions, result.movement, result.away, field.depths,
                  result.target, result.ambiguous, path, log_scale=not linear)
    click.echo(f"figure: {path}")
    if data_path:
        save_data(result, data_path)
        click.echo(f"data: {data_path}")
    if report_path:
        from uvs.bench.published import argv, write_report
        from uvs.runs.quiver import shares_table

        write_report(report_path, argv("uvs", sys.argv[1:]), str(loaded.seed),
                     shares_table(result, field), time.monotonic() - started)
        click.echo(f"report: {report_path}")
    if log_path:
        from uvs.log import FieldLog

        meta = {"uvs_version": __version__, "spec_name": loaded.name,
                "depths": ",".join(f"{z:g}" for z in field.depths), "grid": str(grid),
                "extent": f"{extent:g}", "orientation": orientation,
                "projection": projection or loaded.camera.projection,
                "appearance": loaded.appearance, "command_line": " ".join(sys.argv)}
        log = FieldLog(log_path, text, meta)
        for s in sorted(samples, key=lambda s: s.index):
            log.write(s.index, s.cam2world, s.omega, s.jacobian, s.movement, s.image)
        log.close()
        click.echo(f"log: {log_path}")


@main.command()
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("--starts", type=click.IntRange(1, 100_000), default=200, show_default=True,
              help="Seeded start poses from the spec's bench.start_region.")
@click.option("--methods", default="perturbation,calibration,broyden,ibvs", show_default=True,
              help="Comma-separated; ibvs is the calibrated baseline (true depths).")
@click.option("--noise", default="0,0.5,1", show_default=True,
              help="Pixel noise levels, comma-separated.")
@click.option("--moving", is_flag=True,
              help="Track the spec's target_motion and report steady-state errors.")
@click.option("--appearance", type=click.Choice(["affine", "projective"]), default=None,
              help="Override the spec's appearance (6 affine or 8 projective parameters per "
                   "landmark) for the uncalibrated methods.")
@click.option("--sweep", "sweeps", multiple=True, metavar="KEY=V1;V2;...",
              help="Run every value of a spec key (dotted path, YAML flow values), e.g. "
                   "\"robot.mount_rotation=[0,0,0];[15,0,0]\"; repeat for a grid of "
                   "combinations. --noise stays a shorthand for camera.pixel_noise.")
@click.option("--jobs", type=click.IntRange(1, 256), default=1, show_default=True,
              help="Local processes.")
@click.option("--scheduler", default=None,
              help="Dask scheduler address (tcp://...) or 'local' for a LocalCluster; needs "
                   "pip install uvs[cluster].")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Folder for results.csv, summary.md and plots (default: log.dir/bench-<name>).")
@click.option("--logs", is_flag=True,
              help="Also write every run's MCAP log to <out>/logs (uncalibrated methods).")
@click.option("--report", "report_path", type=click.Path(dir_okay=False), default=None,
              help="Also write the table as a Markdown report for the documentation (.md).")
def bench(spec: str, starts: int, methods: str, noise: str, moving: bool,
          appearance: str | None, sweeps: tuple[str, ...], jobs: int, scheduler: str | None,
          out_dir: str | None, logs: bool, report_path: str | None) -> None:
    """Monte-Carlo comparison of the methods from the same seeded starts, with noise."""
    import time

    started = time.monotonic()
    from uvs.bench.executors import run_jobs
    from uvs.bench.intervals import RESAMPLES
    from uvs.bench.report import summaries, table, write_csv, write_summary_csv
    from uvs.bench.trials import METHODS, make_jobs
    from uvs.cli.outputs import check_folder
    from uvs.plots.figures import bench_figures

    names = [m.strip() for m in methods.split(",")]
    if not methods.strip() or any(not m for m in names):
        raise BadInput(f"--methods: expected method names separated by commas, got {methods!r}")
    bad = [m for m in names if m not in METHODS]
    if bad:
        raise BadInput(f"--methods: unknown method {bad[0]!r}; choose from {', '.join(METHODS)}")
    twice = [m for i, m in enumerate(names) if m in names[:i]]
    if twice:
        raise BadInput(f"--methods: {twice[0]} is given twice")
    from uvs.spec.schema import with_appearance

    levels = _numbers("--noise", noise, 0.0, 100.0, 20)
    loaded, _text = _load(spec, rigs=True)
    from uvs.spec.rig import RigSpec

    if isinstance(loaded, RigSpec):
        given = [name for name, on in (("--noise", noise != "0,0.5,1" and levels != (0.0,)),
                                       ("--moving", moving), ("--appearance", appearance),
                                       ("--sweep", sweeps), ("--jobs", jobs > 1),
                                       ("--scheduler", scheduler), ("--logs", logs)) if on]
        if given:
            raise BadInput(f"{given[0]}: a rig bench runs the rig's own frames, one run after "
                           f"the other; it takes --starts, --methods, --out and --report")
        if methods == "perturbation,calibration,broyden,ibvs":  # the default: the blind ones
            names = [m for m in names if m != "ibvs"]
        if "ibvs" in names:
            raise BadInput("--methods: ibvs is the calibrated baseline, which a rig cannot run "
                           "(give --methods calibration,perturbation,broyden or fewer)")
        from uvs.cli.outputs import check_folder as folder
        from uvs.cli.rig import bench_rig

        if report_path:
            from uvs.cli.outputs import check_file

            check_file("--report", report_path, [spec], (".md",))
        bench_rig(loaded, spec, starts, names, folder("--out" if out_dir else "log.dir",
                  out_dir or Path(loaded.log.dir) / f"bench-{loaded.name}"), report_path,
                  started)
        return
    loaded = with_appearance(loaded, appearance, "--appearance")
    if moving and loaded.target_motion is None:
        raise BadInput(f"{spec}: target_motion: --moving needs a target_motion in the spec")
    out = check_folder("--out" if out_dir else "log.dir", out_dir or
                       Path(loaded.log.dir) / f"bench-{loaded.name}")
    if report_path:
        from uvs.cli.outputs import check_file

        check_file("--report", report_path, [spec], (".md",))
    log_dir = str((out / "logs").resolve()) if logs and not moving else ""
    from uvs.spec.variants import parse_sweep, variants

    combos = variants(loaded, [parse_sweep(text) for text in sweeps]) if sweeps \
        else [((), loaded)]
    if len(combos) * len(names) * len(levels) * starts > 1_000_000:
        raise BadInput(f"--sweep: {len(combos)} variants x {len(names)} methods x "
                       f"{len(levels)} noise levels x {starts} starts is over a million runs")
    _terminate_as_interrupt()
    work = [job for labels, variant in combos
            for job in make_jobs(variant, names, list(levels), starts, moving, log_dir,
                                 labels)]
    with click.progressbar(length=len(work), label="bench", file=sys.stderr,
                           hidden=not sys.stderr.isatty()) as bar:
        trials = run_jobs(work, jobs=jobs, scheduler=scheduler, progress=bar.update)
    summary = summaries(trials)  # the intervals' bootstrap, once for all three reports
    click.echo(table(trials, moving, summary=summary))
    out.mkdir(parents=True, exist_ok=True)
    write_csv(trials, out / "results.csv")
    write_summary_csv(trials, out / "summary.csv", summary)
    about = (f"{starts} starts; appearance {loaded.appearance} "
             f"({loaded.layout().block} parameters per landmark); success within 1% of the "
             f"start-target distance noise-free (2% with noise) and 1 degree; ibvs is the "
             f"calibrated baseline (true depths). In brackets: 95% intervals (Wilson's for the "
             f"success rate, a seeded bootstrap of {RESAMPLES} resamples for the medians); each "
             f"start draws its noise from its own stream (spec seed {loaded.seed}, spawned by the "
             f"start's index), shared by the methods at that start.\n\n"
             f"{table(trials, moving, markdown=True, summary=summary)}\n")
    (out / "summary.md").write_text(f"# uvs bench: {loaded.name}\n\n{about}", encoding="utf-8")
    if report_path:
        from uvs.bench.published import argv, write_report

        write_report(report_path, argv("uvs", sys.argv[1:]), str(loaded.seed), about,
                     time.monotonic() - started)
        click.echo(f"report: {report_path}")
    for path in bench_figures(trials, out):
        click.echo(f"figure: {path}")
    click.echo(f"results: {out / 'results.csv'}, {out / 'summary.csv'}, {out / 'summary.md'}")


@main.command()
@click.option("--ranges", is_flag=True,
              help="Print every key's type, allowed range and default as a Markdown table.")
def schema(ranges: bool) -> None:
    """Print the JSON Schema of experiment specs (for editors)."""
    if ranges:
        from uvs.spec.ranges import ranges_table

        click.echo(ranges_table())
        return
    from uvs.spec.schema import Spec

    json.dump(Spec.model_json_schema(), sys.stdout, indent=2)
    click.echo()


if __name__ == "__main__":  # pragma: no cover
    main()
