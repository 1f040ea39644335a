"""What the suite-starting commands (``cableloop run``, ``cableloop teleop``) and ``cableloop goal``
share: the suite options, the ROS domain id, the default parameter file, and the checks of a
command line that run *before* anything starts, so that a bad value is one line naming it
(exit 2) instead of a traceback after the run.

Exit codes of the ``cableloop`` command: 0 done; 1 the command failed (an unknown mechanism, a
bad file's contents, a rejected goal); 2 the command line is wrong (:class:`UsageError`, and
every argparse error); 128 + N when a run was stopped by signal N (130 for Ctrl-C, 143 for
SIGTERM), after its summary was printed and its bag closed.
"""
from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path
from typing import Any

from cableloop_sim import DEFAULT_MECHANISM, CableloopError, available_mechanisms

from .argtypes import finite_positive, number_type

#: The largest ROS domain id with the default (Fast DDS / RTPS) port mapping: the ports are
#: 7400 + 250 * domain + offsets, which must stay below 65536 (domain 233 makes the middleware
#: refuse the participant: "Calculated port number is too high"). Ids 0..101 also stay clear
#: of Linux's ephemeral port range.
MAX_DOMAIN_ID = 232

#: The domain of a suite started with neither ``--domain-id`` nor ``$ROS_DOMAIN_ID`` (ROS's default).
DEFAULT_DOMAIN = 0

#: Exit code of a usage error (as argparse uses).
USAGE_EXIT = 2


class UsageError(CableloopError, ValueError):
    """The command line is wrong (exit 2): a value out of range, a path that cannot be used."""


class Parser(argparse.ArgumentParser):
    """argparse whose errors are one line, ``cableloop run: error: ...``, exit 2 (the usage is
    one ``--help`` away, not printed above every error)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(USAGE_EXIT, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


#: ``--domain-id``: an integer 0..:data:`MAX_DOMAIN_ID`.
domain_id_arg = number_type(
    int, lambda v: 0 <= v <= MAX_DOMAIN_ID, f"a ROS domain id is an integer 0..{MAX_DOMAIN_ID}, got {{text!r}}",
    f"a ROS domain id is 0..{MAX_DOMAIN_ID} (the DDS port range), got {{value}}", "domain_id_arg")
#: A duration: a finite number of seconds > 0.
positive_seconds = number_type(float, finite_positive, "expected a number of seconds, got {text!r}",
                               "must be a positive, finite number of seconds, got {text}", "positive_seconds")
#: A factor (``--rate``): a finite number > 0.
positive_number = number_type(float, finite_positive, "expected a number, got {text!r}",
                              "must be a positive, finite number, got {text}", "positive_number")
#: A TCP port: 0..65535 (0: any free port).
port_number = number_type(int, lambda v: 0 <= v <= 65535, "a TCP port is an integer 0..65535, got {text!r}",
                          "a TCP port is 0..65535, got {value}", "port_number")


def domain_id(args: argparse.Namespace) -> int:
    """``--domain-id``, else ``$ROS_DOMAIN_ID`` (checked the same way), else 0."""
    if getattr(args, "domain_id", None) is not None:
        return int(args.domain_id)
    text = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return DEFAULT_DOMAIN
    try:
        return domain_id_arg(text)
    except argparse.ArgumentTypeError as exc:
        raise UsageError(f"ROS_DOMAIN_ID: {exc}") from None


def suite_domain_id(args: argparse.Namespace) -> int:
    """The domain of a suite this command starts: :func:`domain_id`. A suite on the default
    domain (the user chose none) also claims it host-wide, so that a second ``cableloop run``
    beside the first is a clear usage error instead of two suites driving each other. A domain
    the user named is used as given (the user, or a test holding a lease, owns it)."""
    domain = domain_id(args)
    if getattr(args, "domain_id", None) is None and not os.environ.get("ROS_DOMAIN_ID", "").strip():
        from .domain_lock import claim_domain
        reason = claim_domain(domain)
        if reason is not None:
            raise UsageError(reason)
    return domain


def add_suite_options(p: argparse.ArgumentParser) -> None:
    """The options of every command that starts the suite (run, teleop)."""
    p.add_argument("--mechanism", default=None,
                   help=f"mechanism name ({', '.join(available_mechanisms())}) or YAML path "
                        f"(default: the parameter file's, else {DEFAULT_MECHANISM}); "
                        "'cableloop config list' shows the shipped ones")
    p.add_argument("--params", help="ROS parameter file (default: the shipped suite.yaml, "
                                    "'cableloop config show suite')")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="mechanism override, e.g. --set preload=30 (repeatable)")
    add_domain_option(p)
    p.add_argument("--bag", default="bags", help="parent directory of the recorded bag <run-id>/ "
                                               "(default bags/; -o names the bag itself)")
    p.add_argument("--no-bag", action="store_true", help="do not record (and write no file)")
    p.add_argument("--run-id", help="name of the bag directory (default run_<date>-<time>)")
    p.add_argument("--as-built", metavar="FILE",
                   help="simulate this robot as built (deviations from the mechanism, e.g. "
                        "config/as_built/planar_symmetric_example.yaml); the controller keeps the nominal model")
    from .bag.options import add_recording_options
    add_recording_options(p)
    add_live_view_option(p)


def add_live_view_option(p: argparse.ArgumentParser) -> None:
    """``--foxglove [PORT]``: serve the topics live over the Foxglove WebSocket protocol."""
    from .live_view import DEFAULT_PORT
    p.add_argument("--foxglove", nargs="?", type=port_number, const=DEFAULT_PORT, default=None,
                   metavar="PORT",
                   help=f"serve the topics live to Foxglove at ws://127.0.0.1:PORT (default "
                        f"{DEFAULT_PORT}; needs the foxglove extra: pip install "
                        "'cableloop[foxglove]')")
    p.add_argument("--foxglove-host", default="127.0.0.1", metavar="ADDRESS",
                   help="address the live view listens on (default 127.0.0.1; 0.0.0.0 for "
                        "another machine)")


def start_live_view(args: argparse.Namespace, domain: int, command: str) -> Any:
    """The :class:`~.live_view.LiveView` that ``--foxglove`` asks for (None without it)."""
    if getattr(args, "foxglove", None) is None:
        return None
    from .live_view import LiveView
    view = LiveView(domain, port=args.foxglove, host=args.foxglove_host)
    print(f"cableloop {command}: live view at {view.url} (Foxglove: Open connection -> "
          f"Foxglove WebSocket; layout: cableloop foxglove-layout)", flush=True)
    return view


def check_live_view(args: argparse.Namespace) -> None:
    """Before a run: the SDK is installed (the one-line reason if not)."""
    if getattr(args, "foxglove", None) is None:
        return
    try:
        import foxglove  # noqa: F401
    except ImportError:
        from .live_view import EXTRA_HINT
        raise UsageError(f"--foxglove needs the Foxglove SDK: {EXTRA_HINT}") from None


def add_domain_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--domain-id", type=domain_id_arg, metavar="N",
                   help=f"ROS domain id, 0..{MAX_DOMAIN_ID} (default $ROS_DOMAIN_ID or 0)")


def default_params_file() -> str | None:
    """The shipped ROS parameter file of the suite (``config/params/suite.yaml``)."""
    from cableloop_sim.shipped import shipped_params_file
    path = shipped_params_file("suite")
    return None if path is None else str(path)


# ----------------------------------------------------------------------------- checks before a run
def check_bag_target(bag_dir: str, run_id: str | None) -> None:
    """``--bag DIR`` must be a directory this process can write in (created if missing), and
    ``--run-id`` a name whose bag does not exist yet."""
    from .bag.writer import _RUN_ID  # the writer's own rule for a run id
    path = Path(bag_dir)
    if path.exists() and not path.is_dir():
        kind = "a file" if path.is_file() else "not a directory"
        raise UsageError(f"--bag {bag_dir}: is {kind}; give the directory the bags go in")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--bag {bag_dir}: cannot create the directory ({exc.strerror})") from None
    _check_writable_dir(path, f"--bag {bag_dir}")
    if run_id is not None:
        if not _RUN_ID.match(run_id):
            raise UsageError(f"--run-id {run_id!r}: use letters, digits, '_', '-' and '.' (starting with a letter or digit)")
        bag = path / run_id
        if bag.exists() and (not bag.is_dir() or any(bag.iterdir())):
            raise UsageError(f"--run-id {run_id}: {bag} already exists; choose another run id or remove it")


def check_recording(args: argparse.Namespace) -> Any:
    """The recording options of ``run``/``teleop`` (``RecordingOptions``, or None with --no-bag),
    with their target checked before anything starts: ``-o NAME`` (the bag directory itself) or
    ``--bag DIR`` + ``--run-id``. A clash between them is a usage error."""
    from cableloop_sim.errors import InputError

    from .bag.options import recording_options
    try:
        recording = recording_options(args)
    except InputError as exc:
        raise UsageError(str(exc)) from None
    if args.no_bag:
        if args.run_id is not None:
            raise UsageError("--run-id names the bag: it cannot go with --no-bag")
        return None
    if recording.output is not None:
        out = Path(recording.output)
        check_bag_target(str(out.parent), out.name)
    else:
        check_bag_target(args.bag, args.run_id)
    return recording


def check_figure_path(figure: str) -> None:
    """``--figure FILE`` must be a file this process can write, in a format matplotlib writes."""
    from matplotlib.backend_bases import FigureCanvasBase
    path = Path(figure)
    if path.is_dir():
        raise UsageError(f"--figure {figure}: is a directory; give a file name such as summary.png")
    formats = FigureCanvasBase.get_supported_filetypes()
    suffix = path.suffix.lower().lstrip(".")
    if suffix and suffix not in formats:
        raise UsageError(f"--figure {figure}: unknown image format '.{suffix}' (use one of {', '.join(sorted(formats))})")
    parent = next((p for p in path.absolute().parents if p.exists()), None)
    if parent is not None and not parent.is_dir():
        raise UsageError(f"--figure {figure}: {parent} is not a directory")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        existed = path.exists()
        with open(path, "ab"):
            pass
        if not existed:
            path.unlink()
    except OSError as exc:
        raise UsageError(f"--figure {figure}: cannot be written ({exc.strerror})") from None


def _check_writable_dir(path: Path, what: str) -> None:
    try:
        fd, probe = tempfile.mkstemp(dir=path, prefix=".cableloop-write-check-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UsageError(f"{what}: cannot write in the directory ({exc.strerror})") from None
