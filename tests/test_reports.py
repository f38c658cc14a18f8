"""The measured tables of the documentation (docs/reports/*.md) are written by the commands that
measure them; the cheap, seeded ones are measured again here and must say the same."""

from __future__ import annotations

import difflib
import re
from pathlib import Path

import pytest

from uvs.bench.published import read_report, render, write_report
from uvs.cli.reports import rerun

ROOT = Path(__file__).resolve().parents[1]
REPORTS = ROOT / "docs" / "reports"
# Re-run on every test, a second or a few each; `python tools/reports.py --check` (in .ci/run)
# re-runs them all.
CHEAP = ["quiver-fig6a-grid7", "quiver-fig6a-projective-grid7", "peer-scenes",
         "bench-fig3a-10"]


@pytest.mark.parametrize("name", CHEAP)
def test_a_cheap_report_says_what_the_code_gives(name, tmp_path, monkeypatch):
    published = read_report(REPORTS / f"{name}.md")
    measured = rerun(published, tmp_path)
    assert measured.body == published.body, (
        f"docs/reports/{name}.md differs from what `{' '.join(published.command)}` gives now; "
        "run it again and commit the report:\n" + "\n".join(difflib.unified_diff(
            published.body.splitlines(), measured.body.splitlines(), "published", "now",
            lineterm="")))


def test_every_report_is_well_formed_and_shown_on_a_page():
    pages = "\n".join(p.read_text() for p in (ROOT / "docs").glob("*.md"))
    shown = set(re.findall(r'^--8<-- "reports/([^"]+)\.md"$', pages, re.M))
    names = {p.stem for p in REPORTS.glob("*.md")}
    assert set(CHEAP) <= names and names == shown, (names - shown, shown - names)
    for name in names:
        report = read_report(REPORTS / f"{name}.md")
        assert report.command[0] in ("uvs", "python") and "--report" in report.command
        assert report.commit and report.seed and report.body.count("\n|") >= 2, name
        program = report.command[1] if report.command[0] == "python" else None
        assert program is None or (ROOT / program).is_file(), program


def test_a_report_round_trips_and_refuses_other_files(tmp_path):
    path = tmp_path / "r.md"
    write_report(path, ["uvs", "bench", "a b.yaml", "--sweep", "x=1;2"], "7", "| a |\n| --- |")
    report = read_report(path)
    assert report.command == ["uvs", "bench", "a b.yaml", "--sweep", "x=1;2"]
    assert (report.seed, report.body) == ("7", "| a |\n| --- |") and report.commit
    assert path.read_text() == render(report.command, "7", report.body, report.commit)
    assert report.seconds is None
    write_report(path, ["uvs", "quiver", "f.yaml", "--report", "r.md"], "0", "| a |", 61.4)
    assert read_report(path).seconds == 61 and "; took 61 s.*" in path.read_text()
    write_report(path, ["python", "benchmarks/x.py", "--report", "r.md"], "0", "| a |", 2.0,
                 timed=True)
    timed = read_report(path)
    assert timed.timed and timed.seconds == 2 and timed.commit and not report.timed
    (tmp_path / "page.md").write_text("# a page\n\n| a |\n| --- |\n| 1 |\n")
    with pytest.raises(ValueError, match="not a uvs report"):
        read_report(tmp_path / "page.md")


def test_a_report_path_that_cannot_be_written_exits_2(tmp_path):
    from click.testing import CliRunner

    from uvs.cli.commands import main

    spec = str(ROOT / "experiments" / "fig6a.yaml")
    for command in (["quiver", spec, "--grid", "2"], ["bench", spec, "--starts", "1"]):
        out = CliRunner().invoke(main, [*command, "--out", str(tmp_path / "o.png"
                                                                   if command[0] == "quiver"
                                                                   else tmp_path / "o"),
                                        "--report", str(tmp_path / "r.txt")])
        assert out.exit_code == 2 and "--report" in out.output and ".md" in out.output, \
            out.output
        assert not (tmp_path / "r.txt").exists()
