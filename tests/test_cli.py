import re
from pathlib import Path

from click.testing import CliRunner

from uvs import __version__
from uvs.cli.commands import main

README = Path(__file__).resolve().parents[1] / "README.md"


def test_help_and_version():
    runner = CliRunner()
    out = runner.invoke(main, ["--help"])
    assert out.exit_code == 0 and "run" in out.output and "validate" in out.output
    out = runner.invoke(main, ["--version"])
    assert __version__ in out.output


def test_every_command_has_help_and_is_in_readme():
    text = README.read_text()
    reference = (README.parent / "docs/commands.md").read_text()
    for name, command in main.commands.items():
        assert command.help, name
        assert re.search(rf"uvs {name}\b", text), f"README does not list 'uvs {name}'"
        assert re.search(rf"`uvs {name}\b", reference), f"docs/commands.md: no 'uvs {name}'"


def test_validate_and_run(experiments, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the default log dir is relative: never the repository's logs/
    runner = CliRunner()
    out = runner.invoke(main, ["validate", str(experiments / "default.yaml")])
    assert out.exit_code == 0 and "ok" in out.output
    out = runner.invoke(main, ["run", str(experiments / "default.yaml")])
    assert out.exit_code == 0, out.output
    assert "status: converged" in out.output
    assert len(list((tmp_path / "logs").glob("default-*.mcap"))) == 1
