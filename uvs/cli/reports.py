"""Measure a documentation report again: run the command it names, from the checkout's root,
with its outputs in a folder of the caller's (``tools/reports.py``, ``tests/test_reports.py``).

In-process: a ``uvs`` command through click's test runner, a ``python benchmarks/X.py`` script
through :mod:`runpy` with its own ``sys.argv``.
"""

from __future__ import annotations

import contextlib
import io
import os
import runpy
import sys
from pathlib import Path

from uvs.bench.published import ROOT, Report, read_report

OUTPUTS = {"--out", "--report", "--data", "--log"}  # the options that write files


def rerun(report: Report, out: Path) -> Report:
    """Run ``report``'s command with every output under ``out``; the report it writes now.
    RuntimeError when the command fails."""
    from click.testing import CliRunner

    from uvs.cli.commands import main

    args = list(report.command)
    for i, arg in enumerate(args[:-1]):
        if arg in OUTPUTS:
            args[i + 1] = str(out / Path(args[i + 1]).name)
    if "--report" not in args:
        raise RuntimeError(f"{' '.join(report.command)}: writes no report")
    written = Path(args[args.index("--report") + 1])
    here, argv = Path.cwd(), sys.argv
    os.chdir(ROOT)
    try:
        if args[0] == "uvs":
            result = CliRunner().invoke(main, args[1:])
            if result.exit_code != 0:
                raise RuntimeError(f"{' '.join(args)}: exit {result.exit_code}: "
                                   f"{result.output[-500:]}")
        elif args[0] == "python" and args[1].startswith("benchmarks/"):
            sys.argv = args[1:]
            with contextlib.redirect_stdout(io.StringIO()):  # its table is in the report
                runpy.run_path(str(ROOT / args[1]), run_name="__main__")
        else:
            raise RuntimeError(f"{' '.join(args)}: neither uvs nor a script in benchmarks/")
    finally:
        os.chdir(here)
        sys.argv = argv
    return read_report(written)
