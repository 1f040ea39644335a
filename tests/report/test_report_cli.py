"""``cableloop analyze``, ``report`` and ``design`` through the real command line parser."""
from __future__ import annotations

import json

import pytest

from cableloop_ros.cli import main


def test_analyze_writes_figure_and_data(tmp_path, capsys):
    rc = main(["analyze", "workspace_symmetric", "--kr-fo", "0.5,inf", "--grid", "15", "--set", "preload=2",
               "--set", "half_side=0.5", "--out", str(tmp_path), "--quiet"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "workspace_symmetric" in out and "wrote" in out
    doc = json.loads((tmp_path / "workspace_symmetric.json").read_text())
    assert doc["summary"]["overrides"] == {"preload": 2, "half_side": 0.5}
    assert doc["data"]["cases"][0]["stiffness"] == pytest.approx(0.5 * 2 / 0.5)  # kr/f_o = 0.5 at r = 0.5, f_o = 2
    assert (tmp_path / "workspace_symmetric.png").stat().st_size > 5000


def test_analyze_list(capsys):
    assert main(["analyze", "--list"]) == 0
    out = capsys.readouterr().out
    assert "Fig. 2.2" in out and "decoupled_motions" in out


@pytest.mark.parametrize("argv, words", [
    (["analyze", "no_such_analysis"], "unknown analysis 'no_such_analysis'"),
    (["analyze", "workspace_symmetric", "--set", "preload=nan"], "preload must be finite"),
    (["analyze", "workspace_symmetric", "--set", "preload"], "NAME=VALUE"),
    (["analyze", "workspace_symmetric", "--set", "no_such_key=1"], "does not apply"),
    (["analyze", "workspace_symmetric", "--set", "preload=-1"], "preload"),
    (["analyze", "workspace_symmetric", "--kr-fo", "nan"], "NaN"),
    (["analyze", "workspace_symmetric", "--grid", "abc"], "expected a number"),
    (["analyze", "workspace_symmetric", "--no-such-option", "1"], "unrecognized arguments"),
    (["analyze", "workspace_symmetric", "--mechanism", "spatial_symmetric"], "works on planar_symmetric"),
    (["analyze", "decoupled_motions", "--models", "both"], "--models"),
    (["design", "--payload", "1", "--max-actuator-force", "10"], "payload of 2"),
    (["design", "--payload", "1", "1", "--max-actuator-force", "inf"], "finite"),
    (["report", "--only", "nope", "--out", "/tmp/never_written"], "unknown analysis"),
])
def test_bad_input_is_one_clean_error_line(argv, words, capsys):
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 1
    assert words in err and "Traceback" not in err
    assert err.startswith(f"cableloop {argv[0]}: error:")


def test_report_quick_subset(tmp_path, capsys):
    rc = main(["report", "--out", str(tmp_path), "--quick", "--only", "xlim_qs,decoupled_stiffness", "--quiet"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "index.html" in out and "known thesis error" in out
    page = (tmp_path / "index.html").read_text()
    assert "figures/xlim_qs.png" in page and "figures/decoupled_stiffness.png" in page


def test_design_command(tmp_path, capsys):
    rc = main(["design", "--mechanism", "planar_symmetric", "--payload", "5", "5", "--max-actuator-force", "40",
               "--grid", "15", "--final-grid", "21", "--maxiter", "3", "--popsize", "4", "--out", str(tmp_path),
               "--quiet"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "design:" in out and "thesis example:" in out
    doc = json.loads((tmp_path / "design_planar_symmetric.json").read_text())
    assert doc["design"]["workspace_area_m2"] >= doc["thesis_example"]["workspace_area_m2"]
    assert (tmp_path / "design_planar_symmetric.png").stat().st_size > 5000
