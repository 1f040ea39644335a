"""``cableloop report``: every analysis at the thesis's parameters and the table of thesis numbers,
as one HTML page with its figures and data files next to it.

Layout of the output directory::

    index.html              the page (relative links only: the directory can be moved or zipped)
    figures/<analysis>.png  one figure per analysis
    data/<analysis>.json    the numbers behind it (and .csv tables)
    thesis_numbers.csv      the table, also as .json
    readme/                 three figures for the project README
"""
from __future__ import annotations

import csv
import datetime as _dt
import html
import json
import platform
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

from .catalog import analyses, get_analysis, run_analysis
from .core import Analysis, Result, jsonable
from .progress import Progress
from .table import AGREE, AMBIGUOUS, KNOWN, Row, status_counts, thesis_rows

#: The three figures written to ``readme/`` (file name -> analysis).
README_FIGURES = {
    "fig3_15_workspace_symmetric.png": "workspace_symmetric",
    "fig4_4_4_13_spatial_workspace_3d.png": "spatial_workspace_3d",
    "fig5_4_force_sets_planar.png": "force_sets_planar",
}

CHAPTERS = {
    2: "Chapter 2: redundantly actuated planar 3-loop mechanism",
    3: "Chapter 3: planar spring-loaded mechanisms, workspace",
    4: "Chapter 4: spatial spring-loaded mechanism, workspace",
    5: "Chapter 5: force capabilities, loop against spool",
    6: "Chapter 6: dynamics, bandwidth and natural frequencies",
    7: "Chapter 7: decoupled mechanism, stiffness and compliant dynamics",
}

STATUS_CLASS = {AGREE: "agree", KNOWN: "known", AMBIGUOUS: "ambiguous"}


@dataclass
class ReportOutput:
    index: Path
    figures: dict[str, Path] = field(default_factory=dict)
    readme: list[Path] = field(default_factory=list)
    rows: list[Row] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    seconds: float = 0.0


def _git_commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).resolve().parent)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _fmt(v: Any) -> str:
    if v is None:
        return "&ndash;"
    if isinstance(v, float):
        if v != v:
            return "&ndash;"
        return f"{v:.6g}"
    return html.escape(str(v))


def write_table(rows: Sequence[Row], out: Path) -> tuple[Path, Path]:
    csv_path, json_path = out / "thesis_numbers.csv", out / "thesis_numbers.json"
    keys = ["key", "ref", "quantity", "thesis", "thesis_text", "project", "difference", "tolerance", "status",
            "corrected", "corrected_reading", "how", "tests", "assumptions", "beside"]
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(keys)
        for r in rows:
            d = r.as_dict()
            d["tests"] = " ".join(d["tests"])
            w.writerow(["" if d[k] is None else d[k] for k in keys])
    json_path.write_text(json.dumps(jsonable([r.as_dict() for r in rows]), indent=1, allow_nan=False))
    return csv_path, json_path


def _table_html(rows: Sequence[Row]) -> str:
    head = ("<tr><th>equation / figure</th><th>quantity</th><th>thesis (printed)</th><th>project</th>"
            "<th>difference</th><th>tolerance</th><th>status</th><th>corrected reading (thesis-notes)</th>"
            "<th>how the project value is computed</th><th>checked by</th></tr>")
    body = []
    for r in rows:
        st = r.status
        cls = STATUS_CLASS.get(st, "bad")
        corr = html.escape(r.corrected_text)
        if r.corrected is not None:
            corr += f" <b>= {_fmt(r.corrected)}</b>"
        if r.assumptions:
            corr += f"<br><i>assumptions: {html.escape(r.assumptions)}</i>"
        tests = "<br>".join(f"<code>{html.escape(t)}</code>" for t in r.tests)
        thesis = f"{_fmt(r.thesis)}<br><small>{html.escape(r.thesis_text)}</small>"
        beside = f"<br><small>{html.escape(r.beside)}</small>" if r.beside else ""
        body.append(f"<tr class='{cls}'><td>{html.escape(r.ref)}</td><td>{html.escape(r.quantity)}</td><td>{thesis}</td>"
                    f"<td>{_fmt(r.project)}{beside}</td><td>{_fmt(r.difference)}</td><td>{_fmt(r.tol)}</td>"
                    f"<td>{html.escape(st)}</td><td>{corr}</td><td><small>{html.escape(r.how)}</small></td>"
                    f"<td><small>{tests}</small></td></tr>")
    return f"<table class='numbers'>{head}{''.join(body)}</table>"


def _analysis_html(a: Analysis, res: Result, files: dict[str, Path], out: Path, seconds: float) -> str:
    rel = lambda p: html.escape(str(p.relative_to(out)))  # noqa: E731
    links = " &middot; ".join(f"<a href='{rel(p)}'>{html.escape(p.name)}</a>" for k, p in files.items() if k != "png")
    summ = ""
    items = {k: v for k, v in res.summary.items() if k not in ("mechanism", "overrides")}
    if items:
        summ = "<ul class='summary'>" + "".join(f"<li>{html.escape(str(k))}: <b>{html.escape(str(jsonable(v)))}</b></li>"
                                                for k, v in items.items()) + "</ul>"
    notes = "".join(f"<p class='note'>{html.escape(n)}</p>" for n in res.notes)
    return (f"<section id='{a.name}'><h3>{html.escape(a.figure)}: {html.escape(res.title)} "
            f"<small>(<code>{a.name}</code>)</small></h3>"
            f"<p>{html.escape(a.summary)}. Mechanism <code>{html.escape(str(res.summary.get('mechanism')))}</code>; "
            f"rerun with <code>cableloop analyze {a.name} [--set NAME=VALUE ...]</code> ({seconds:.1f} s).</p>"
            f"<img src='{rel(files['png'])}' alt='{html.escape(a.figure)}' loading='lazy'>{summ}{notes}"
            f"<p class='files'>data: {links}</p></section>")


CSS = """
body{font-family:system-ui,Arial,sans-serif;max-width:1500px;margin:auto;padding:1em;color:#222}
img{max-width:100%;border:1px solid #ddd}
table.numbers{border-collapse:collapse;font-size:12px}
table.numbers td,table.numbers th{border:1px solid #ccc;padding:3px 5px;vertical-align:top}
table.numbers th{background:#eee;position:sticky;top:0}
tr.agree td:nth-child(7){background:#d9f2d9}
tr.known td:nth-child(7){background:#fff0c2}
tr.ambiguous td:nth-child(7){background:#e0e8ff}
tr.bad td:nth-child(7){background:#f7c6c6;font-weight:bold}
section{margin:2em 0;border-top:1px solid #ccc}
code{background:#f4f4f4;padding:0 2px}
.summary{font-size:13px}
.note{font-style:italic}
"""


def build_report(out_dir: str | Path = "report", quick: bool = False, names: Sequence[str] | None = None,
                 show_progress: bool = True, stream: Any = None, rows: Sequence[Row] | None = None) -> ReportOutput:
    """Run every analysis (or ``names``) at the thesis's parameters, compute the table (unless
    ``rows`` are given) and write the page. ``quick`` uses the analyses' small test grids."""
    t0 = time.monotonic()
    out = Path(out_dir)
    figdir, datadir = out / "figures", out / "data"
    for d in (out, figdir, datadir):
        d.mkdir(parents=True, exist_ok=True)
    todo = [get_analysis(n) for n in names] if names else analyses()
    stream = sys.stderr if stream is None else stream
    report = ReportOutput(out / "index.html")
    sections: dict[int, list[str]] = {}
    bar = Progress(len(todo) + 1, "thesis numbers", stream=stream, enabled=show_progress, delay=0.0)
    t = time.monotonic()
    rows = list(rows) if rows is not None else thesis_rows()
    report.timings["thesis numbers"] = time.monotonic() - t
    report.rows = rows
    write_table(rows, out)
    bar.update(label="thesis numbers")
    for a in todo:
        t = time.monotonic()
        res = run_analysis(a.name, quick=quick)
        files = res.save(datadir)
        png = figdir / f"{a.name}.png"
        shutil.move(str(files["png"]), png)
        files["png"] = png
        res.figure.clear()
        dt = time.monotonic() - t
        report.timings[a.name] = dt
        report.figures[a.name] = png
        sections.setdefault(a.chapter, []).append(_analysis_html(a, res, files, out, dt))
        bar.update(label=a.name)
    bar.close()
    readme = out / "readme"
    readme.mkdir(exist_ok=True)
    for fname, name in README_FIGURES.items():
        if name in report.figures:
            dst = readme / fname
            shutil.copyfile(report.figures[name], dst)
            report.readme.append(dst)
    report.seconds = time.monotonic() - t0
    counts = status_counts(rows)
    toc = "".join(f"<li><a href='#ch{c}'>{html.escape(CHAPTERS.get(c, f'Chapter {c}'))}</a><ul>"
                  + "".join(f"<li><a href='#{a.name}'>{html.escape(a.figure)}: {a.name}</a></li>"
                            for a in todo if a.chapter == c) + "</ul></li>" for c in sorted(sections))
    body = "".join(f"<h2 id='ch{c}'>{html.escape(CHAPTERS.get(c, f'Chapter {c}'))}</h2>{''.join(sections[c])}"
                   for c in sorted(sections))
    count_text = ", ".join(f"{v} {html.escape(k)}" for k, v in counts.items())
    page = f"""<!DOCTYPE html><html><head><meta charset='utf-8'><title>cableloop report</title><style>{CSS}</style></head>
<body><h1>cableloop: the analyses of H. Liu's thesis (Laval, 2012), recomputed</h1>
<p>Built {_dt.datetime.now().isoformat(timespec='seconds')} from commit {html.escape(_git_commit())} with Python
{platform.python_version()} in {report.seconds:.0f} s{' (quick grids)' if quick else ''}. Every number and figure
below is computed by the project's library at the thesis's parameters (r = a = 1, f_o = 1 unless a figure says
otherwise; the project's own analyses workspace_limits and disturbance_margin show the robots as configured).
Units: m, N, kg, s.</p>
<h2 id='numbers'>The thesis's numbers beside the project's</h2>
<p>{len(rows)} rows: {count_text}. <i>agree</i>: the printed value is reproduced within the tolerance;
<i>known thesis error</i>: the printed equation is wrong, the project reproduces the corrected reading of
thesis-notes.md (the test named checks it); <i>thesis parameters ambiguous</i>: the thesis does not give what is
needed to reproduce the number, the project's value is given under the stated assumptions.
Also as <a href='thesis_numbers.csv'>CSV</a> and <a href='thesis_numbers.json'>JSON</a>.</p>
{_table_html(rows)}
<h2>Figures</h2><ul>{toc}</ul>
{body}
</body></html>"""
    report.index.write_text(page)
    (out / "timings.json").write_text(json.dumps({k: round(v, 3) for k, v in report.timings.items()} |
                                                 {"total": round(report.seconds, 3)}, indent=1))
    return report
