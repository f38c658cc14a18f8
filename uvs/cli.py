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


@main.command()
@click.argument("spec", default=DEFAULT_SPEC, type=click.Path(dir_okay=False))
def run(spec: str) -> None:
    """Run the experiment SPEC (default: experiments/default.yaml) and print a summary."""
    from uvs.run import run_spec

    loaded, _text = _load(spec)
    try:
        result = run_spec(loaded)
    except UvsError as exc:
        raise click.ClickException(str(exc)) from None
    click.echo(f"{loaded.name}: {loaded.servo.method}")
    click.echo(result.summary())


@main.command()
@click.argument("spec", type=click.Path(dir_okay=False))
def validate(spec: str) -> None:
    """Check SPEC and report the first problem (exit 2) or 'ok'."""
    loaded, _text = _load(spec)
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
