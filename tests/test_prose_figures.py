"""Every measured figure in the prose of the README and the documentation comes from a report
of its page, or from a paragraph that names the earlier commit it was measured at.

A figure is a number with a unit of measurement: a percentage, a ratio (``2.1x``), a time
(``s``, ``ms``, ``us``, ``minutes``), a rate (``/s``) or a count of ``moves`` or ``frames``. It
is found in a report of its page (one the page includes or links, ``docs/reports/NAME.md``)
when some number of that report rounds to it at the prose's own precision (a percentage only
against the report's percentages), so that measuring a report again fails the prose that quotes
it, until the prose follows. A paragraph holding ``at <commit>`` (seven or more hex digits) is
an earlier measurement, kept for the record. A number in a code span is a setting, a name or a
command, not a measurement; tables, code blocks and included reports are not prose.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FIGURE = re.compile(r"(?<![\w.\-/])(\d[\d,]*(?:\.\d+)?)(\s?%|\s?x(?![\w\d]|\s\d)|"
                    r"\s(?:ms|us|s|minutes|seconds)\b|/s\b|\s(?:moves|frames)\b)")
NUMBER = re.compile(r"(?<![\w.])\d[\d,]*(?:\.\d+)?(?:e-?\d+)?(%?)")
REPORT = re.compile(r"reports/([a-z0-9\-]+)\.md")
EARLIER = re.compile(r"\bat (?:commit )?[0-9a-f]{7,40}\b", re.I)


def paragraphs(text: str) -> list[tuple[int, str]]:
    """(first line number, text) of each prose paragraph: code blocks, tables, included
    reports, HTML comments and code spans left out."""
    out, lines, start, code = [], [], 0, False
    text = re.sub(r"<!--.*?-->", "", text, flags=re.S)
    for i, line in enumerate(text.splitlines(), 1):
        if line.startswith("```"):
            code = not code
            continue
        skip = code or line.lstrip().startswith(("|", "--8<--", "#")) or line.startswith("    ")
        if skip or not line.strip():
            if lines:
                out.append((start, " ".join(lines)))
            lines = []
            continue
        if not lines:
            start = i
        lines.append(line)
    if lines:
        out.append((start, " ".join(lines)))
    return [(i, re.sub(r"`[^`]*`", "``", p)) for i, p in out]


def pool_of(page: Path) -> tuple[set[float], set[float]]:
    """The numbers and the percentages of the reports ``page`` includes or links."""
    numbers: set[float] = set()
    percents: set[float] = set()
    for name in set(REPORT.findall(page.read_text())):
        report = ROOT / "docs" / "reports" / f"{name}.md"
        if not report.exists():
            continue
        for m in NUMBER.finditer(report.read_text()):
            value = float(m.group(0).rstrip("%").replace(",", ""))
            numbers.add(value)
            if m.group(1):
                percents.add(value)
    return numbers, percents


def found(figure: str, percent: bool, pool: tuple[set[float], set[float]]) -> bool:
    text = figure.replace(",", "")
    value = float(text)
    places = len(text.split(".")[1]) if "." in text else 0
    return any(round(r, places) == value for r in (pool[1] if percent else pool[0]))


def unsourced(page: Path) -> list[str]:
    pool = pool_of(page)
    out = []
    for line, para in paragraphs(page.read_text()):
        if EARLIER.search(para):
            continue
        for m in FIGURE.finditer(para):
            if not found(m.group(1), "%" in m.group(2), pool):
                out.append(f"{page.relative_to(ROOT)}:{line}: {m.group(0).strip()!r}")
    return out


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_every_prose_figure_comes_from_a_report_of_its_page(page):
    missing = unsourced(page)
    assert not missing, "\n".join(missing)


def test_the_scan_finds_figures_and_their_sources(tmp_path):
    report = tmp_path / "docs" / "reports"
    report.mkdir(parents=True)
    assert [m.group(0) for m in FIGURE.finditer("94% in 2,031 frames, 1.9x, 640 x 480, 3 s")] \
        == ["94%", "2,031 frames", "1.9x", "3 s"]
    paras = paragraphs("a 5% b `10%`\n\n| 7% |\n```\n8%\n```\n--8<-- \"x\"\nc 9% at 3ecece9\n")
    assert [p for _, p in paras] == ["a 5% b ``", "c 9% at 3ecece9"]
    pool = ({0.9412, 2031.0, 94.0}, {94.0})
    assert found("94", True, pool) and found("0.94", False, pool) and found("2,031", False, pool)
    assert not found("95", True, pool) and not found("2031.5", False, pool)
