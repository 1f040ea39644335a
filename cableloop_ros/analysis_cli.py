"""``cableloop analyze``, ``cableloop report`` and ``cableloop design`` (issue 6).

    cableloop analyze --list
    cableloop analyze ANALYSIS [--mechanism NAME] [--set NAME=VALUE ...] [--out DIR] [--quick] [options]
    cableloop analyze ANALYSIS --help              the analysis's own options and defaults
    cableloop report [--out DIR] [--quick] [--only A,B]
    cableloop design --mechanism planar_symmetric|spatial_symmetric --payload FX FY [FZ]
                     --max-actuator-force F [--objective area|mean-rf|robust-area] [--aspect] [--out DIR]
                     [--campaign SPEC [--robust-samples N]] [--scheduler ADDRESS] [--workers N]

The work is done by :mod:`cableloop_sim.report` and :mod:`cableloop_sim.design` (ROS-free); this
module only parses arguments and prints. Bad input is a :class:`CableloopError` reported in one
line, exit code 1.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Sequence

from cableloop_sim import CableloopError, InputError


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are CableloopErrors (one clean line, exit code 1)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"{self.prog}: {message}")


def _fail(command: str, exc: Exception) -> int:
    print(f"cableloop {command}: error: {exc}", file=sys.stderr)
    return 1


# ----------------------------------------------------------------------------- analyze
def _list_analyses(stream: Any = None) -> None:
    from cableloop_sim.report import analyses
    stream = stream or sys.stdout
    chapter = None
    for a in analyses():
        if a.chapter != chapter:
            chapter = a.chapter
            print(f"chapter {chapter}:", file=stream)
        print(f"  {a.name:<28} {a.figure:<22} {a.summary}", file=stream)


def _analysis_parser(name: str) -> tuple[argparse.ArgumentParser, Any]:
    from cableloop_sim.report import get_analysis
    a = get_analysis(name)
    p = _Parser(prog=f"cableloop analyze {name}", description=f"{a.figure}: {a.summary}.")
    p.add_argument("--mechanism", default=a.mechanisms[0],
                   help=f"one of {', '.join(a.mechanisms)} (default: {a.mechanisms[0]})")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="mechanism parameter override on top of the thesis's (repeatable), e.g. --set preload=2")
    p.add_argument("--out", default="out/analysis", help="output directory for the PNG, JSON and CSV (default: out/analysis)")
    p.add_argument("--quick", action="store_true", help="small grids (seconds)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    for o in a.options:
        p.add_argument(o.flag, dest=f"opt_{o.name}", default=None, metavar=o.kind.upper(),
                       help=f"{o.help} (default: {o.default})" + (f"; one of {', '.join(o.choices)}" if o.choices else ""))
    return p, a


def cmd_analyze(args: argparse.Namespace) -> int:
    try:
        if args.list or not args.analysis:
            _list_analyses()
            if not args.list:
                print("cableloop analyze: name an analysis (above), e.g. cableloop analyze workspace_symmetric",
                      file=sys.stderr)
                return 2
            return 0
        from cableloop_sim.report import run_analysis
        from cableloop_sim.config import parse_overrides
        from cableloop_sim.report.progress import Progress
        parser, a = _analysis_parser(args.analysis)
        ns = parser.parse_args(args.rest)
        opts = {o.name: getattr(ns, f"opt_{o.name}") for o in a.options if getattr(ns, f"opt_{o.name}") is not None}
        overrides = parse_overrides(ns.set)
        bar = Progress(1, a.name, enabled=not ns.quiet)
        res = run_analysis(a.name, ns.mechanism, overrides, opts, progress=bar, quick=ns.quick)
        files = res.save(ns.out)
    except CableloopError as exc:
        return _fail("analyze", exc)
    print(f"{a.name} ({a.figure}): {res.title}, mechanism {ns.mechanism}")
    for k, v in res.summary.items():
        if k not in ("mechanism", "overrides"):
            print(f"  {k}: {v}")
    for kind, path in files.items():
        print(f"  wrote {path}")
    return 0


# ----------------------------------------------------------------------------- report
def cmd_report(args: argparse.Namespace) -> int:
    try:
        from cableloop_sim.report.html import build_report
        names = [n.strip() for n in args.only.split(",") if n.strip()] if args.only else None
        out = build_report(args.out, quick=args.quick, names=names, show_progress=not args.quiet)
    except CableloopError as exc:
        return _fail("report", exc)
    from cableloop_sim.report.table import status_counts
    counts = status_counts(out.rows)
    print(f"cableloop report: {out.index} ({len(out.figures)} analyses, {out.seconds:.1f} s)")
    print("  thesis numbers: " + ", ".join(f"{v} {k}" for k, v in counts.items()))
    bad = [r for r in out.rows if not r.ok]
    for r in bad:
        print(f"  row {r.key} ({r.ref}): {r.status}, expected {r.declared} (thesis {r.thesis}, project {r.project})",
              file=sys.stderr)
    print("  README figures: " + ", ".join(str(p) for p in out.readme))
    return 1 if bad else 0


# ----------------------------------------------------------------------------- design
def cmd_design(args: argparse.Namespace) -> int:
    try:
        from cableloop_sim.design import DesignProblem, Robustness, dask_mapper, design, design_figure
        from cableloop_sim.config import parse_overrides
        from cableloop_sim.report.progress import Progress
        robust = None
        if args.campaign is not None:
            from cableloop_sim.campaign import load_spec
            spec = load_spec(args.campaign)
            p = spec.maps["probability"] if spec.maps else 0.99
            robust = Robustness(spec, p, args.robust_samples or spec.samples)
        problem = DesignProblem(mechanism=args.mechanism, payload=tuple(_floats(args.payload, "--payload")),
                                max_actuator_force=_floats([args.max_actuator_force], "--max-actuator-force")[0],
                                objective=args.objective, aspect=args.aspect,
                                min_tension=None if args.min_tension is None else _floats([args.min_tension], "--min-tension")[0],
                                overrides=parse_overrides(args.set), grid=args.grid, final_grid=args.final_grid,
                                seed=args.seed, maxiter=args.maxiter, popsize=args.popsize, robust=robust)
        bar = Progress(1, "design", enabled=not args.quiet)
        if args.scheduler is None and args.workers is None:
            result = design(problem, progress=bar)
        else:  # each generation's population on a Dask cluster (cableloop_sim.campaign.engine)
            from cableloop_sim.campaign import Engine
            with Engine(args.scheduler, args.workers) as engine:
                mapper = (lambda fn, xs: list(map(fn, xs))) if engine.serial else dask_mapper(engine.client)
                result = design(problem, progress=bar, mapper=mapper)
        bar.close()
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        stem = f"design_{problem.mechanism}"
        fig = design_figure(result)
        fig.savefig(out / f"{stem}.png", dpi=110)
        from cableloop_sim.report.core import jsonable
        (out / f"{stem}.json").write_text(json.dumps(jsonable(result.to_dict()), indent=1, allow_nan=False))
    except CableloopError as exc:
        return _fail("design", exc)
    print(result.text())
    print(f"  wrote {out / (stem + '.png')} and {out / (stem + '.json')}")
    return 0


def _floats(values: Sequence[str], flag: str) -> list[float]:
    import math
    out = []
    for v in values:
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise InputError(f"{flag}: expected a number, got {v!r}") from None
        if not math.isfinite(f):
            raise InputError(f"{flag}: must be finite, got {v!r}")
        out.append(f)
    return out


# ----------------------------------------------------------------------------- registration
def register_cli(subparsers: Any) -> None:
    """Add ``analyze``, ``report`` and ``design`` to the ``cableloop`` command line."""
    an = subparsers.add_parser("analyze", help="one analysis of the thesis as a figure and its numbers",
                               description="Run one analysis of the thesis (a figure) at the thesis's parameters, "
                                           "or others; writes a PNG and the numbers (JSON, CSV). "
                                           "'cableloop analyze --list' lists them; 'cableloop analyze NAME --help' "
                                           "shows the options of one.")
    an.add_argument("--list", action="store_true", help="list the analyses and their thesis figures")
    an.add_argument("analysis", nargs="?", help="analysis name (see --list)")
    an.add_argument("rest", nargs=argparse.REMAINDER, help="the analysis's options (see NAME --help)")
    an.set_defaults(func=cmd_analyze)

    rp = subparsers.add_parser("report", help="every analysis and the thesis-numbers table as one HTML page")
    rp.add_argument("--out", default="report", help="output directory (index.html, figures/, data/, readme/)")
    rp.add_argument("--quick", action="store_true", help="small grids (a smoke test of the whole report)")
    rp.add_argument("--only", help="comma-separated analyses to include (default: all)")
    rp.add_argument("--quiet", action="store_true", help="no progress bar")
    rp.set_defaults(func=cmd_report)

    de = subparsers.add_parser("design", help="choose spring preload and stiffness (and aspect) for a payload",
                               formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    de.add_argument("--mechanism", default="planar_symmetric", help="planar_symmetric or spatial_symmetric")
    de.add_argument("--payload", nargs="+", required=True, metavar="F",
                    help="half-widths of the external-force box, N: FX FY (planar) or FX FY FZ (spatial)")
    de.add_argument("--max-actuator-force", required=True, metavar="F", help="|f_m| limit of every actuator, N")
    de.add_argument("--objective", default="area", choices=("area", "mean-rf", "robust-area"),
                    help="maximise the workspace area/volume, the mean r_f over the footprint, or the area feasible "
                         "with probability >= p for the robots as built of --campaign (robust design)")
    de.add_argument("--campaign", default=None, metavar="SPEC",
                    help="robust-area: a campaign spec whose random variables, seed and maps.probability are used")
    de.add_argument("--robust-samples", type=int, default=None, metavar="N",
                    help="robust-area: sampled robots per candidate (default: the spec's samples)")
    de.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="evaluate each generation on this Dask cluster (tcp://HOST:PORT)")
    de.add_argument("--workers", type=int, default=None, metavar="N",
                    help="evaluate each generation on a Dask LocalCluster of N processes (0: in this process, "
                         "generation by generation); with --scheduler: wait for N workers")
    de.add_argument("--aspect", action="store_true", help="also choose the rectangle's aspect ratio (same area)")
    de.add_argument("--min-tension", default=None, help="cable tension floor, N (default: the config's)")
    de.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="mechanism override")
    de.add_argument("--grid", type=int, default=None, help="grid of the search (default 41 planar, 21 spatial)")
    de.add_argument("--final-grid", type=int, default=None, help="grid of the final ranking (101 / 31)")
    de.add_argument("--seed", type=int, default=0, help="random seed of the search")
    de.add_argument("--maxiter", type=int, default=30, help="differential-evolution generations")
    de.add_argument("--popsize", type=int, default=10, help="population per design variable")
    de.add_argument("--out", default="out/design", help="output directory for the figure and JSON")
    de.add_argument("--quiet", action="store_true", help="no progress bar")
    de.set_defaults(func=cmd_design)
