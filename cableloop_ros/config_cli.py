"""``cableloop config list`` and ``cableloop config show NAME``: the shipped configs (mechanisms
and ROS parameter files), wherever the package is installed, so that a user can copy one to
start their own robot: ``cableloop config show planar_symmetric > my_robot.yaml``, then
``cableloop run --mechanism ./my_robot.yaml``."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cableloop_sim import shipped


def _mechanism_line(path: Path) -> str:
    from cableloop_sim.config import read_yaml
    try:
        data = read_yaml(path)
    except Exception as exc:  # noqa: BLE001 - a broken file is listed, not fatal
        return f"(unreadable: {exc})"
    return " ".join(str(data.get("description", "")).split())


def _comment_line(path: Path) -> str:
    """The first sentence of the file's leading comment block."""
    lines = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("#").strip())
    text = " ".join(lines)
    return text.split(". ")[0].rstrip(".")


def cmd_list(args: argparse.Namespace) -> int:
    rows = [(name, _mechanism_line(shipped.MECHANISM_DIR / f"{name}.yaml")) for name in shipped.available_mechanisms()]
    params = [(name, _comment_line(shipped.PARAMS_DIR / f"{name}.yaml")) for name in shipped.available_params_files()]
    width = max([len(n) for n, _ in rows + params] + [4]) + 2
    print(f"mechanisms ({shipped.MECHANISM_DIR}):")
    for name, text in rows:
        print(f"  {name:<{width}}{_short(text)}")
    print(f"parameter files ({shipped.PARAMS_DIR}):")
    for name, text in params:
        print(f"  {name:<{width}}{_short(text)}")
    print("show one with 'cableloop config show NAME'; copy it to start your own "
          "('cableloop config show planar_symmetric > my_robot.yaml', then --mechanism ./my_robot.yaml)")
    return 0


def _short(text: str, limit: int = 90) -> str:
    return text if len(text) <= limit else text[: limit - 3].rstrip() + "..."


def cmd_show(args: argparse.Namespace) -> int:
    path = shipped.find_shipped(args.name)
    if args.path:
        print(path)
        return 0
    sys.stdout.write(path.read_text(encoding="utf-8"))
    return 0


def register_cli(sub: argparse._SubParsersAction) -> None:
    cfg = sub.add_parser("config", help="the shipped mechanism configs and parameter files: list, show")
    csub = cfg.add_subparsers(dest="config_command", required=True)
    ls = csub.add_parser("list", help="the shipped mechanisms and ROS parameter files, and where they are")
    ls.set_defaults(func=cmd_list)
    show = csub.add_parser("show", help="print a shipped config's YAML (to copy it: ... > my_robot.yaml)")
    show.add_argument("name", help="a mechanism (planar_symmetric) or parameter file (suite); "
                                   "mechanisms/NAME or params/NAME to be explicit")
    show.add_argument("--path", action="store_true", help="print the file's path instead of its text")
    show.set_defaults(func=cmd_show)
