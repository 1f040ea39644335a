"""Every registered analysis runs on small grids and writes a non-empty PNG and its numbers."""
from __future__ import annotations

import csv
import json

import pytest

from cableloop_sim.report import analyses, run_analysis

NAMES = [a.name for a in analyses()]

#: Thesis figures the issue asks for, by chapter (each must be covered by some analysis).
ISSUE_FIGURES = ["2.2", "2.4", "2.5", "2.7", "3.2", "3.8", "3.9", "3.10", "3.14", "3.15", "3.16", "3.17", "3.18",
                 "3.19", "4.4", "4.5", "4.6", "4.7", "4.8", "4.9", "4.10", "4.11", "4.12", "4.13", "5.2", "5.4", "5.5",
                 "5.6", "5.7", "5.8", "5.9", "5.10", "6.1", "6.2", "6.3", "6.4", "6.5", "6.6", "6.7", "6.8", "6.9",
                 "7.5", "7.6", "7.7", "7.8", "7.9"]


def covered(figure_ref: str) -> set[str]:
    """'Figs. 3.8-3.10' -> {'3.8', '3.9', '3.10'}; 'Figs. 6.3, 6.5' -> {'6.3', '6.5'}."""
    import re
    out = {f"{a}.{b}" for a, b in re.findall(r"(\d+)\.(\d+)", figure_ref)}
    for ch, lo, ch2, hi in re.findall(r"(\d+)\.(\d+)\s*-\s*(\d+)\.(\d+)", figure_ref):
        if ch == ch2:
            out |= {f"{ch}.{i}" for i in range(int(lo), int(hi) + 1)}
    return out


def test_every_figure_of_the_issue_has_an_analysis():
    refs = set().union(*(covered(a.figure) for a in analyses()))
    missing = [f for f in ISSUE_FIGURES if f not in refs]
    assert not missing, f"no analysis for Figs. {missing}"
    assert any("5.3.1" in a.figure for a in analyses())  # the table of Sec. 5.3.1


@pytest.mark.parametrize("name", NAMES)
def test_analysis_writes_png_and_data(name, tmp_path):
    res = run_analysis(name, quick=True)
    files = res.save(tmp_path)
    png = files["png"].read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    doc = json.loads(files["json"].read_text())
    assert doc["analysis"] == name and doc["figure"] == res.figure_ref and doc["data"]
    tables = [p for k, p in files.items() if k.startswith("csv:")]
    assert tables
    with tables[0].open() as fh:
        rows = list(csv.reader(fh))
    assert len(rows) >= 2 and len(rows[0]) >= 2
    res.figure.clear()
