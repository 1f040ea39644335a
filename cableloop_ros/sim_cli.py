"""argparse glue for ``cableloop sim ...`` (the MuJoCo model of a mechanism):

    cableloop sim export-xml --mechanism NAME|PATH [--out FILE] [--set NAME=VALUE ...]
    cableloop sim render     --mechanism NAME|PATH [--pose X Y [Z]] [--out FILE.png]
                             [--width W] [--height H] [--set NAME=VALUE ...]

``export-xml`` writes the MJCF (to stdout without ``--out``) for MuJoCo's viewer
(``python -m mujoco.viewer --mjcf FILE``); ``render`` settles the robot at a pose and writes a
headless PNG. Handlers return exit codes; a cableloop error prints one line and returns 1.
"""
from __future__ import annotations

import argparse
import sys

from cableloop_sim import DEFAULT_MECHANISM
from cableloop_sim.config import parse_overrides
from cableloop_sim.errors import CableloopError


def _mechanism(args: argparse.Namespace):
    from cableloop_sim import load_mechanism

    return load_mechanism(args.mechanism, **parse_overrides(args.set))


def cmd_export_xml(args: argparse.Namespace) -> int:
    """Write the mechanism's MuJoCo model as MJCF."""
    from cableloop_sim.physics import export_xml

    mech = _mechanism(args)
    try:
        xml = export_xml(mech, args.out)
    except OSError as err:
        raise CableloopError(f"cannot write {args.out!r} ({err.strerror})") from err
    if args.out is None:
        sys.stdout.write(xml)
    else:
        print(f"wrote {args.out} ({mech.name}: {len(mech.cable_names)} cables, {len(mech.actuator_names)} actuators)")
    return 0


def cmd_render(args: argparse.Namespace) -> int:
    """Settle the robot at a pose (home by default) and write a PNG."""
    from cableloop_sim.physics import Simulator

    mech = _mechanism(args)
    sim = Simulator(mech)
    if args.pose is not None:
        sim.reset(args.pose)
    out = args.out or f"{mech.name}.png"
    try:
        sim.render_png(out, width=args.width, height=args.height)
    except OSError as err:
        raise CableloopError(f"cannot write {out!r} ({err})") from err
    print(f"wrote {out}")
    return 0


def register_cli(subparsers: argparse._SubParsersAction) -> None:
    """Add ``sim export-xml`` and ``sim render`` to the ``cableloop`` parser."""
    sim = subparsers.add_parser("sim", help="the MuJoCo model of a mechanism (export, render)")
    sub = sim.add_subparsers(dest="sim_command", required=True)

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("--mechanism", default=DEFAULT_MECHANISM, help="mechanism name or YAML path")
        p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                       help="mechanism override, e.g. --set preload=30 (repeatable)")

    exp = sub.add_parser("export-xml", help="write the MJCF model (open it with python -m mujoco.viewer)")
    common(exp)
    exp.add_argument("--out", help="output file (default: stdout)")
    exp.set_defaults(func=cmd_export_xml)

    ren = sub.add_parser("render", help="render the settled robot to a PNG, headless")
    common(ren)
    ren.add_argument("--pose", type=float, nargs="+", metavar="X", help="end-effector pose (default: home)")
    ren.add_argument("--out", help="PNG path (default: <mechanism>.png)")
    ren.add_argument("--width", type=int, default=640)
    ren.add_argument("--height", type=int, default=480)
    ren.set_defaults(func=cmd_render)
