"""The ``uvs`` command line: thin commands that parse, call the library and report."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from uvs import __version__
from uvs.errors import SpecError, UvsError

DEFAULT_SPEC = "experiments/default.yaml"


class BadInput(click.ClickException):
    """A user's mistake: one message, exit status 2, no traceback."""

    exit_code = 2


def _load(path: str):
    from uvs.spec import load_spec

    try:
        return load_spec(path)
    except SpecError as exc:
        raise BadInput(str(exc)) from None


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="uvs")
def main() -> None:
    """uvs: uncalibrated visual servoing experiments (Spratling & Cipolla)."""


def _sigterm_as_interrupt() -> None:
    import signal

    def handler(signum, frame):  # noqa: ARG001
        raise KeyboardInterrupt

    try:
        signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread (e.g. inside a test runner's thread)
        pass


@main.command()
@click.argument("spec", default=DEFAULT_SPEC, type=click.Path(dir_okay=False))
@click.option("--log", "log_path", type=click.Path(dir_okay=False),
              help="Write the MCAP log here (default: <log.dir>/<name>-<UTC time>.mcap).")
@click.option("--no-log", is_flag=True, help="Run without writing a log.")
def run(spec: str, log_path: str | None, no_log: bool) -> None:
    """Run the experiment SPEC (default: experiments/default.yaml) and print a summary."""
    from uvs.run import run_spec
    from uvs.session import default_log_path, logged_run

    loaded, text = _load(spec)
    try:
        if no_log:
            result = run_spec(loaded)
            path = None
        else:
            path = Path(log_path) if log_path else default_log_path(loaded)
            _sigterm_as_interrupt()
            result = logged_run(loaded, text, path, " ".join(sys.argv))
    except UvsError as exc:
        raise click.ClickException(str(exc)) from None
    click.echo(f"{loaded.name}: {loaded.servo.method}")
    click.echo(result.summary())
    if path is not None:
        click.echo(f"log: {path}")
    if result.outcome.status == "interrupted":
        sys.exit(130)


@main.command()
@click.argument("log", type=click.Path(dir_okay=False, exists=True))
@click.option("--out", "out_dir", type=click.Path(file_okay=False),
              help="Folder for the figures (default: next to the log, <log stem>-figures).")
@click.option("--format", "fmt", type=click.Choice(["png", "svg", "pdf"]), default="png",
              show_default=True)
@click.option("--verify", is_flag=True,
              help="Recompute omega from the recorded images and points; report the difference.")
@click.option("--repair", "repair_to", type=click.Path(dir_okay=False),
              help="Write a complete, indexed copy of the log here.")
def replay(log: str, out_dir: str | None, fmt: str, verify: bool,
           repair_to: str | None) -> None:
    """Summarise a run log and regenerate its figures from the log alone."""
    from uvs.log import NotMcap, read_log, repair

    try:
        data = read_log(log)
    except NotMcap as exc:
        raise BadInput(str(exc)) from None
    if data.truncated:
        click.echo(f"warning: {log} is truncated (the run did not finish it); "
                   f"recovered {len(data.moves)} moves", err=True)
    res = data.result
    click.echo(f"spec: {data.run.get('spec_name', '?')}  method: {data.method or '?'}")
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
        from uvs.verify import verify_log

        click.echo(verify_log(data))
    if not data.moves:
        click.echo("no moves recovered: no figures")
        return
    from uvs.plots import replay_figures

    target = Path(out_dir) if out_dir else Path(log).with_name(Path(log).stem + "-figures")
    for path in replay_figures(data, target, fmt):
        click.echo(f"figure: {path}")


@main.command()
@click.argument("spec", type=click.Path(dir_okay=False))
def validate(spec: str) -> None:
    """Check SPEC and report the first problem (exit 2) or 'ok'."""
    loaded, _text = _load(spec)
    for warning in loaded.warnings():
        click.echo(f"warning: {spec}: {warning}", err=True)
    click.echo(f"{spec}: ok ({loaded.name}, {len(loaded.landmarks)} landmark(s), "
               f"{loaded.robot.model}, {loaded.servo.method})")


@main.command()
def schema() -> None:
    """Print the JSON Schema of experiment specs (for editors)."""
    from uvs.spec import Spec

    json.dump(Spec.model_json_schema(), sys.stdout, indent=2)
    click.echo()


if __name__ == "__main__":  # pragma: no cover
    main()
