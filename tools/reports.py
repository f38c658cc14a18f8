"""Measure the documentation's reports (docs/reports/*.md) again, with the commands they name.

    python tools/reports.py [NAME ...]           # write them again (at this commit)
    python tools/reports.py --check [NAME ...]   # exit 1 where the code now gives otherwise

Without names, every report. ``tests/test_reports.py`` checks the cheap ones on every
``make test``; ``.ci/run`` checks them all (a few minutes).
"""

from __future__ import annotations

import argparse
import difflib
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPORTS = ROOT / "docs" / "reports"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="report names (docs/reports/NAME.md)")
    ap.add_argument("--check", action="store_true", help="compare instead of writing")
    args = ap.parse_args()
    from uvs.bench.published import commit_of, read_report, render
    from uvs.cli.reports import rerun

    names = args.names or sorted(p.stem for p in REPORTS.glob("*.md"))
    differ = []
    for name in names:
        path = REPORTS / f"{name}.md"
        published = read_report(path)
        with tempfile.TemporaryDirectory() as tmp:
            now = rerun(published, Path(tmp))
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
            path.write_text(render(published.command, now.seed, now.body, commit_of()),
                            encoding="utf-8")
            print(f"{name}: written" + (" (the same figures)" if same else ""))
    if differ:
        sys.exit(f"{len(differ)} report(s) differ: {', '.join(differ)}")


if __name__ == "__main__":
    main()
