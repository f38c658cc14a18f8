"""Measure the documentation's reports (docs/reports/*.md) again, with the commands they name.

    python tools/reports.py [NAME ...]           # write them again (at this commit)
    python tools/reports.py --check [NAME ...]   # exit 1 where the code now gives otherwise
    python tools/reports.py --check --within 300  # only those measured in 5 minutes or less
    python tools/reports.py --check --budget 360  # what CI checks (see below)

Without names, every report. A report records the wall time it took to measure; ``--within S``
skips those that took longer than S seconds (and says so). A report of times (a speed
benchmark's) is measured again when written, never compared: times differ from run to run.
``tests/test_reports.py`` checks the cheapest on every ``make test``; ``make reports`` (in
``.ci/run``) checks within a budget (below); ``make reports-all`` checks every one (the 100- and
200-start noise tables, the realistic scenes, close range: hours of CPU between them).

``--budget S`` (``make reports``, in ``.ci/run``) checks, within S seconds of recorded measuring
time: first every report whose own inputs (the spec files and the benchmark script its command
names) changed since the commit it was written at (until it is measured again), then a rotating
sample of the rest, ordered by a hash of the report's name and HEAD's commit, so that successive
commits check different reports. A report that took longer than the whole budget is never in
the sample: ``make reports-all`` checks everything, and is the check to run when a change moves
measured behaviour.
"""

from __future__ import annotations

import argparse
import difflib
import hashlib
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPORTS = ROOT / "docs" / "reports"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="report names (docs/reports/NAME.md)")
    ap.add_argument("--check", action="store_true", help="compare instead of writing")
    ap.add_argument("--within", type=float, metavar="S",
                    help="skip the reports that took longer than S seconds to measure")
    ap.add_argument("--budget", type=float, metavar="S",
                    help="check the reports whose inputs changed, then a rotating sample, "
                         "within S seconds of their recorded measuring time")
    args = ap.parse_args()
    from uvs.bench.published import commit_of, read_report, render
    from uvs.cli.reports import rerun

    names = args.names or sorted(p.stem for p in REPORTS.glob("*.md"))
    if args.budget is not None:
        names = budgeted(names, args.budget)
    differ = []
    for name in names:
        path = REPORTS / f"{name}.md"
        published = read_report(path)
        if args.check and published.timed:
            print(f"{name}: times, not compared (python tools/reports.py {name} measures them "
                  f"again)")
            continue
        if args.within is not None and (published.seconds or 0) > args.within:
            print(f"{name}: skipped, it took {published.seconds:.0f} s to measure "
                  f"(python tools/reports.py --check {name})")
            continue
        started = time.monotonic()
        with tempfile.TemporaryDirectory() as tmp:
            now = rerun(published, Path(tmp))
        seconds = time.monotonic() - started
        same = now.body == published.body and now.seed == published.seed
        if args.check and same:
            print(f"{name}: the same")
        elif args.check:
            differ.append(name)
            print(f"{name}: differs from what `{' '.join(published.command)}` gives now")
            print("\n".join(difflib.unified_diff(published.body.splitlines(),
                                                 now.body.splitlines(), "published", "now",
                                                 lineterm="")))
        else:
            path.write_text(render(published.command, now.seed, now.body, commit_of(),
                                   seconds, now.timed), encoding="utf-8")
            print(f"{name}: written" + (" (the same figures)" if same else ""))
    if differ:
        sys.exit(f"{len(differ)} report(s) differ: {', '.join(differ)}")


def _git(*args: str) -> str:
    try:
        return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True,
                              timeout=30, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def inputs_of(command: list[str]) -> list[str]:
    """The files of the checkout a report's command names (its specs, its script)."""
    return [arg for arg in command if arg.endswith((".yaml", ".py"))
            and not arg.startswith(("build/", "docs/")) and (ROOT / arg).is_file()]


def changed_since(commit: str, files: list[str]) -> bool:
    """Whether ``files`` differ between ``commit`` and the work tree (an unknown commit, as
    in a shallow clone, counts as changed)."""
    commit = commit.split()[0] if commit else ""
    if not files or not commit or not _git("rev-parse", "--verify", "--quiet",
                                           f"{commit}^{{commit}}"):
        return bool(files)
    return bool(_git("diff", "--name-only", commit, "--", *files))


def budgeted(names: list[str], budget: float) -> list[str]:
    """The reports ``--budget`` checks, in order, and a line on what it leaves out."""
    from uvs.bench.published import read_report

    reports = {name: read_report(REPORTS / f"{name}.md") for name in names}
    cost = {name: (r.seconds if r.seconds is not None else budget) for name, r in
            reports.items()}
    untimed = [n for n, r in reports.items() if not r.timed]
    touched = [n for n in untimed if changed_since(reports[n].commit,
                                                   inputs_of(reports[n].command))]
    head = _git("rev-parse", "HEAD") or "no-commit"
    rest = sorted((n for n in untimed if n not in touched),
                  key=lambda n: hashlib.sha256(f"{head}:{n}".encode()).hexdigest())
    chosen, spent = [], 0.0
    for name in touched + rest:
        if spent + cost[name] <= budget:
            chosen.append(name)
            spent += cost[name]
    for name in touched:
        if name not in chosen:
            print(f"{name}: its inputs changed, but it takes {cost[name]:.0f} s, past the "
                  f"budget (python tools/reports.py --check {name})")
    print(f"budget {budget:.0f} s: {len(chosen)} of {len(untimed)} compared reports "
          f"({len(touched)} whose inputs changed), {spent:.0f} s as recorded; make "
          f"reports-all checks every one")
    return chosen


if __name__ == "__main__":
    main()
