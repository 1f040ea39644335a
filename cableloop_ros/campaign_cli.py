"""``cableloop campaign SPEC.yaml [--scheduler ADDRESS] [--workers N] [--out DIR]`` (issue 16).

The work is :mod:`cableloop_sim.campaign` (ROS-free); this module parses arguments and prints.
Without ``--scheduler`` the tasks run on a Dask LocalCluster of ``--workers`` processes (default:
one per core; ``--workers 0``: serially in this process); with ``--scheduler tcp://HOST:PORT``
on that cluster (``--workers N`` then waits for N workers). A stopped campaign is resumed by the
same command: the tasks finished under ``--out`` are not recomputed. Errors: one line, exit 1.
"""
from __future__ import annotations

import argparse
import sys
from typing import Any


def cmd_campaign(args: argparse.Namespace) -> int:
    from cableloop_sim import CableloopError
    from cableloop_sim.campaign import load_spec, run_campaign
    try:
        spec = load_spec(args.spec)
        out = args.out or f"out/campaign/{spec.source.rsplit('/', 1)[-1].rsplit('.', 1)[0]}"
        where = args.scheduler or ("this process" if args.workers == 0 else "a Dask LocalCluster")
        print(f"cableloop campaign: {spec.mechanism}, {spec.samples} samples, seed {spec.seed}, on {where}; "
              f"results in {out}", flush=True)
        run = run_campaign(spec, out, scheduler=args.scheduler, workers=args.workers,
                           progress=None if args.quiet else "stderr")
    except CableloopError as exc:
        print(f"cableloop campaign: error: {exc}", file=sys.stderr)
        return 1
    s = run.results.summary
    if "maps" in s:
        m = s["maps"]
        print(f"  workspace feasible with probability >= {m['probability']:g}: {m['workspace_at_p_fraction']:.1%} of "
              f"the footprint (nominal robot {m['nominal_workspace_fraction']:.1%}); failed samples "
              f"{m['failed_samples']}")
    for row in s.get("trajectories", []):
        print(f"  {row['label']} ({row['model']} model): P(slack) {row['p_slack']:.1%}, tracking rms median "
              f"{row['tracking_rms_median_m'] * 1e3:.3f} mm, 95 % {row['tracking_rms_p95_m'] * 1e3:.3f} mm "
              f"({row['runs']} runs, {row['errors']} errors)")
    print(f"  {run.computed} tasks computed, {run.reused} reused, {run.seconds:.1f} s on {run.engine}")
    print(f"  open {run.out / 'index.html'}")
    return 0


def register_cli(subparsers: Any) -> None:
    """Add ``campaign`` to the ``cableloop`` command line."""
    from cableloop_ros.argtypes import number_type
    workers = number_type(int, lambda v: 0 <= v <= 4096, "expected a whole number of workers, got {text!r}",
                          "must be 0 (serial) to 4096, got {value}", "workers")
    ca = subparsers.add_parser("campaign", help="workspace, force capability and trajectories under uncertainty (Dask)",
                               description="Sample robots as built from the spec's distributions and compute the "
                                           "probability of feasibility, r_f quantiles and trajectory statistics, "
                                           "on Dask. Resumes from the tasks finished under --out.")
    ca.add_argument("spec", help="campaign spec (YAML; see cableloop_sim.campaign.spec)")
    ca.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="an existing Dask scheduler, e.g. tcp://127.0.0.1:8786 (default: start a LocalCluster)")
    ca.add_argument("--workers", type=workers, default=None, metavar="N",
                    help="LocalCluster worker processes (default: one per core; 0: serially in this process); "
                         "with --scheduler: wait for N workers")
    ca.add_argument("--out", default=None, metavar="DIR", help="results directory (default: out/campaign/<spec name>)")
    ca.add_argument("--quiet", action="store_true", help="no progress bar")
    ca.set_defaults(func=cmd_campaign)
