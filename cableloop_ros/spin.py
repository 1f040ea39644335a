"""Running one node as a process of its own (``python -m cableloop_ros.<node>_node``)."""
from __future__ import annotations

import signal
import sys
import threading
from typing import Any, Iterable

import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from cableloop_sim import CableloopError


def params_files(argv: Iterable[str]) -> list[str]:
    """The ``--params-file`` arguments of a ``--ros-args`` command line."""
    argv = list(argv)
    return [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--params-file"]


def run_single_node(cls: type, args: Iterable[str] | None = None) -> None:
    """``main()`` of a node module: one node, its own context, parameters from ``--ros-args``.

    A parameter file is checked first (unknown node blocks and keys, wrong types: one line
    naming the file and the key), and a node that refuses its parameters exits 1 with one line,
    not a traceback.

    The first SIGINT/SIGTERM only sets a flag, and the node is torn down after the spin loop
    returns: letting rclpy's own handler shut the context down mid-spin races with a pending
    take (``RuntimeError: Unable to convert call argument``) and could leave the process hanging.
    It also re-arms the default action, so a second signal stops a node stuck in a callback."""
    argv = list(sys.argv if args is None else args)
    table = getattr(cls, "PARAMETERS", None)
    try:
        if table is not None:
            from .params_file import check_params_file
            for path in params_files(argv):
                check_params_file(path)
    except CableloopError as exc:
        print(f"{getattr(table, 'node', cls.__name__)}: error: {exc}", file=sys.stderr)
        raise SystemExit(1) from None
    stop = threading.Event()
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

    def handler(signum: int, frame: Any) -> None:
        stop.set()
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
    for sig in previous:
        signal.signal(sig, handler)
    context = Context()
    try:
        rclpy.init(args=argv, context=context, signal_handler_options=SignalHandlerOptions.NO)
        try:
            node = cls(context=context)
            from .lifecycle import activate
            activate(node)  # a managed node starts active, as `cableloop run` starts it
        except CableloopError as exc:
            print(f"{getattr(table, 'node', cls.__name__)}: error: {exc}", file=sys.stderr)
            raise SystemExit(1) from None
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        try:
            while not stop.is_set() and context.ok():
                executor.spin_once(timeout_sec=0.05)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            executor.remove_node(node)
            executor.shutdown(timeout_sec=1.0)
            node.destroy_node()
    finally:
        if context.ok():
            rclpy.shutdown(context=context)
        for sig, old in previous.items():
            signal.signal(sig, old)
