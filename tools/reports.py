"""Measure the documentation's reports (docs/reports/*.md) again, with the commands they name.

    python tools/reports.py [NAME ...]           # write them again (at this commit)
    python tools/reports.py --check [NAME ...]   # exit 1 where the code now gives otherwise
    python tools/reports.py --check --within 300  # only those measured in 5 minutes or less

Without names, every report. A report records the wall time it took to measure; ``--within S``
skips those that took longer than S seconds (and says so). A report of times (a speed
benchmark's) is measured again when written, never compared: times differ from run to run.
``tests/test_reports.py`` checks the cheapest on every ``make test``; ``make reports`` (in
``.ci/run``) checks those measured within five minutes; the long ones (the 100- and 200-start
noise tables, the realistic scenes, close range: hours of CPU between them) are measured again
by naming them.
"""

from __future__ import annotations

import argparse
import difflib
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
    args = ap.parse_args()
    from uvs.bench.published import commit_of, read_report, render
    from uvs.cli.reports import rerun

    names = args.names or sorted(p.stem for p in REPORTS.glob("*.md"))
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


if __name__ == "__main__":
    main()
