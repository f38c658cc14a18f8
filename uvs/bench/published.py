"""Measured tables for the documentation, written by the command that measures them.

A report is a Markdown file (``docs/reports/NAME.md``, included into a page) that says which
command wrote it, with which seed and at which commit, and then holds the table the command
measured. ``tests/test_reports.py`` re-runs the cheap, seeded ones and fails when a page no longer
says what the code gives; nobody types a measured figure by hand.

    <!-- uvs report: written by the command below; run it again instead of editing. -->
    *Written by `uvs quiver experiments/fig6a.yaml --report docs/reports/quiver-fig6a.md`; seed 0;
    commit a1ead10.*

    | z | positions | away from the target |
    ...
"""

from __future__ import annotations

import shlex
import subprocess
from dataclasses import dataclass
from pathlib import Path

MARK = "<!-- uvs report: written by the command below; run it again instead of editing. -->"
ROOT = Path(__file__).resolve().parents[2]
CODE = ("uvs", "benchmarks", "experiments", "pyproject.toml")  # what a figure depends on


@dataclass(frozen=True)
class Report:
    command: list[str]  # argv as typed, the program first (``uvs`` or ``python SCRIPT``)
    seed: str
    commit: str
    body: str
    seconds: float | None = None  # the wall time it took to measure, when recorded
    timed: bool = False  # it holds times, which differ from run to run: not compared


def commit_of(root: Path = ROOT) -> str:
    """HEAD's short hash, ``+changes`` when the code a figure depends on differs from it, or
    ``unknown`` outside a git checkout."""
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, timeout=10, check=True).stdout
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--", *CODE],
                               capture_output=True, text=True, timeout=10, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head.strip() + (" with uncommitted changes" if dirty.strip() else "")


TIMED = "times measured on this machine, not compared"


def render(command: list[str], seed: str, body: str, commit: str,
           seconds: float | None = None, timed: bool = False) -> str:
    """The report's text (see the module's docstring)."""
    took = "" if seconds is None else f"; took {seconds:.0f} s"
    times = f"; {TIMED}" if timed else ""
    return (f"{MARK}\n*Written by `{shlex.join(command)}`; seed {seed}; commit {commit}{took}"
            f"{times}.*\n\n{body.strip()}\n")


def write_report(path: str | Path, command: list[str], seed: str, body: str,
                 seconds: float | None = None, timed: bool = False) -> None:
    """Write ``body`` (Markdown) as the report of ``command`` at this checkout's commit, which
    took ``seconds`` of wall time to measure (tells ``tools/reports.py`` which are cheap)."""
    Path(path).write_text(render(command, seed, body, commit_of(), seconds, timed),
                          encoding="utf-8")


def read_report(path: str | Path) -> Report:
    """A report's parts; ValueError when ``path`` is not a report."""
    lines = Path(path).read_text(encoding="utf-8").split("\n")
    if len(lines) < 4 or lines[0] != MARK or not lines[1].startswith("*Written by `"):
        raise ValueError(f"{path}: not a uvs report (its first line must be {MARK})")
    head = lines[1]
    command, _, rest = head[len("*Written by `"):].partition("`; seed ")
    seed, _, commit = rest.partition("; commit ")
    commit = commit.removesuffix(".*")
    timed = commit.endswith(f"; {TIMED}")
    commit, _, took = commit.removesuffix(f"; {TIMED}").partition("; took ")
    return Report(shlex.split(command), seed, commit, "\n".join(lines[3:]).strip(),
                  float(took.removesuffix(" s")) if took else None, timed)


def argv(program: str, args: list[str]) -> list[str]:
    """The command as typed: ``uvs ARGS`` for the CLI, ``python benchmarks/X.py ARGS`` for a
    script (its path relative to the checkout when it lies in it)."""
    path = Path(program)
    if path.suffix == ".py":
        try:
            program = str(path.resolve().relative_to(ROOT))
        except ValueError:
            program = str(path)
        return ["python", program, *args]
    return ["uvs", *args]


class Table:
    """A benchmark script's Markdown table: each row printed as it is measured, and the whole
    written as a report of the script's own command line when ``--report`` asks for one."""

    def __init__(self, *head: str, timed: bool = False):
        import time

        self.started, self.timed = time.monotonic(), timed
        self.lines = list(head)
        self.seeds: list[str] = []
        print("\n".join(self.lines), flush=True)

    def add(self, line: str) -> None:
        self.lines.append(line)
        print(line, flush=True)

    def report(self, path: str | None) -> None:
        """Write the table to ``path`` (none: nothing) as the report of ``sys.argv``."""
        import sys
        import time

        if path:
            write_report(path, argv(sys.argv[0], sys.argv[1:]), ", ".join(self.seeds),
                         "\n".join(self.lines), time.monotonic() - self.started, self.timed)
