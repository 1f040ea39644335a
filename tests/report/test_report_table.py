"""The report's table of thesis numbers: every row within its tolerance, or a known thesis error
that the named tests check, or flagged ambiguous; and the HTML page that shows it."""
from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from cableloop_sim.report.table import AGREE, AMBIGUOUS, KNOWN, thesis_rows

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def rows():
    return thesis_rows()


def test_every_row_has_its_declared_status(rows):
    bad = [(r.key, r.status, r.declared, r.thesis, r.project, r.corrected) for r in rows if not r.ok]
    assert not bad


def test_agreeing_rows_are_within_the_stated_tolerance(rows):
    for r in rows:
        if r.declared == AGREE:
            assert r.thesis is not None and abs(r.project - r.thesis) <= r.tol, r.key
            assert r.tol < 0.1 * max(abs(r.thesis), 1e-12) or r.key in ("eq6_45", "eq4_32_threshold"), r.key


def test_known_errors_disagree_with_the_print_and_agree_with_the_corrected_reading(rows):
    known = [r for r in rows if r.declared == KNOWN]
    assert len(known) >= 10
    for r in known:
        assert r.corrected is not None and r.corrected_text, r.key
        assert abs(r.project - r.corrected) <= r.tol, r.key
        assert r.thesis is None or abs(r.project - r.thesis) > 10 * r.tol, r.key  # the print is really off


def test_the_sec5_3_1_table_agrees_with_its_scheme_named_and_the_area_mean_beside(rows):
    """No row is left ambiguous: the four means of Sec. 5.3.1 agree under the unweighted polar grid,
    named with its residual, and the area-weighted mean stands beside each (9-21 % lower)."""
    assert not [r for r in rows if r.declared == AMBIGUOUS]
    table = [r for r in rows if r.key.startswith("sec5_3_1_")]
    assert len(table) == 4
    for r in table:
        assert r.status == AGREE and "unweighted polar grid" in r.how and "residual" in r.how
        area = float(re.search(r"([0-9.]+) N$", r.beside).group(1))
        assert 0.09 <= 1 - area / r.thesis <= 0.215, r.key


def test_every_row_names_tests_that_exist(rows):
    for r in rows:
        assert r.tests, r.key
        for t in r.tests:
            path, name = t.split("::")
            text = (ROOT / path).read_text()
            assert re.search(rf"^def {re.escape(name)}\(", text, re.M), f"{r.key}: {t} not found"


def test_the_issue_numbers_are_all_in_the_table(rows):
    keys = {r.key for r in rows}
    for k in ("eq3_20", "eq3_46", "eq3_74_rho0.1", "eq3_74_rho0.2", "eq4_23", "eq4_32_threshold", "eq4_39_qf0.1",
              "sec5_2_planar_symmetric", "eq6_22", "eq6_26", "eq6_36_d0.0", "eq6_43_rho0.0", "eq6_54_0.3_0.0",
              "eq6_58", "eq7_32", "eq7_32_corrected", "eq7_34_lo", "eq7_34_hi", "eq7_36", "eq7_39", "eq7_60"):
        assert k in keys
    by = {r.key: r for r in rows}
    assert by["eq3_20"].project == pytest.approx(-0.644584273, abs=1e-8)
    assert by["eq4_32_threshold"].corrected == pytest.approx(-1.464435, abs=1e-6)
    assert by["eq7_32_corrected"].project == pytest.approx(125279.64, abs=0.05)


def test_html_report_has_the_table_and_the_figures(tmp_path, rows):
    from cableloop_sim.report.html import build_report
    out = build_report(tmp_path / "rep", quick=True, names=["workspace_symmetric", "force_sets_planar"],
                       show_progress=False, rows=rows)
    page = out.index.read_text()
    assert page.count("<tr class=") == len(out.rows) == len(rows)
    assert "known thesis error" in page and "thesis parameters ambiguous" in page
    for name in ("workspace_symmetric", "force_sets_planar"):
        assert f"figures/{name}.png" in page and (tmp_path / "rep" / "figures" / f"{name}.png").stat().st_size > 5000
        assert (tmp_path / "rep" / "data" / f"{name}.json").is_file()
    assert (tmp_path / "rep" / "thesis_numbers.csv").read_text().count("\n") == len(rows) + 1
    assert [p.name for p in out.readme] == ["fig3_15_workspace_symmetric.png", "fig5_4_force_sets_planar.png"]
