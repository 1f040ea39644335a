"""Live view: the suite's topics served over the Foxglove WebSocket protocol (foxglove-sdk), so
Foxglove shows the robot (markers), tensions and statuses while a run goes, with no ROS
installation on the viewing side.

The view is a separate rclpy node in its own context and thread, subscribed on the run's domain
like any other ROS client (so it serves ``run``, ``teleop`` and ``replay`` alike and never sits
in the suite's cycle). Subscriptions are raw: the CDR bytes go to the WebSocket unchanged, on
channels whose schema is the ``ros2msg`` definition text the bags carry (one definition,
:func:`msgs_py.schemas.schema_text`), which Foxglove decodes as it decodes a ROS 2 bag.
"""
from __future__ import annotations

import argparse
import importlib.resources
import sys
import threading
import time
from functools import partial
from pathlib import Path
from typing import Any, Iterable

from cableloop_sim.errors import CableloopError

#: Foxglove's conventional WebSocket port (what its "Open connection" dialog proposes).
DEFAULT_PORT = 8765
#: The extra that installs the SDK.
EXTRA_HINT = "pip install 'cableloop[foxglove]' (the foxglove-sdk package)"


def layout_file() -> Path:
    """The shipped Foxglove layout: 3-D panel with the markers, plots of the cable tensions and
    of the target against the measured end-effector, the diagnostics summary. Import it in
    Foxglove (Layouts -> Import from file) for a live run and for a bag alike."""
    return Path(str(importlib.resources.files("cableloop_ros") / "layouts" / "foxglove_layout.json"))


def _foxglove() -> Any:
    try:
        import foxglove
    except ImportError:
        raise CableloopError(f"the live view needs the Foxglove SDK: {EXTRA_HINT}") from None
    return foxglove


class LiveView:
    """Serve ``topics`` (default: every topic the suite records) of ROS domain ``domain_id`` at
    ``ws://host:port`` (port 0: any free port, see :attr:`port`). Call :meth:`close` (or use it
    as a context manager) to stop."""

    def __init__(self, domain_id: int, port: int = DEFAULT_PORT, host: str = "127.0.0.1",
                 topics: Iterable[Any] | None = None, name: str = "cableloop") -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions

        from msgs_py.qos import recording_qos
        from msgs_py.schemas import SCHEMA_ENCODING, schema_text

        from .bag.options import suite_topics

        foxglove = _foxglove()
        self._fox_context = foxglove.Context()
        try:
            self._server = foxglove.start_server(name=name, host=host, port=port,
                                                 context=self._fox_context)
        except Exception as exc:  # the SDK raises its own error types (e.g. address in use)
            raise CableloopError(f"cannot serve the live view on {host}:{port}: {exc}") from None
        self.host = host
        self.port: int = int(self._server.port)
        self.forwarded = 0
        self._context = Context()
        rclpy.init(args=[], context=self._context, domain_id=domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self._node = Node("cableloop_live_view", context=self._context,
                          start_parameter_services=False)
        self.channels: dict[str, Any] = {}
        for topic in (suite_topics() if topics is None else topics):
            schema = foxglove.Schema(name=topic.type, encoding=SCHEMA_ENCODING,
                                     data=schema_text(topic.type).encode())
            channel = foxglove.Channel(topic.name, message_encoding="cdr", schema=schema,
                                       context=self._fox_context)
            self.channels[topic.name] = channel
            self._node.create_subscription(topic.msg_class, topic.name,
                                           partial(self._forward, channel),
                                           recording_qos(topic.qos), raw=True)
        self._stopping = threading.Event()
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self._thread = threading.Thread(target=self._spin, name="cableloop-live-view", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        """Where Foxglove connects (Open connection -> Foxglove WebSocket)."""
        return f"ws://{self.host}:{self.port}"

    def _forward(self, channel: Any, data: bytes) -> None:
        # receive time as log time: Foxglove's plots and 3-D panel follow it live
        channel.log(bytes(data), log_time=time.time_ns())
        self.forwarded += 1

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException
        try:
            while not self._stopping.is_set() and self._context.ok():
                self._executor.spin_once(timeout_sec=0.05)
        except (ExternalShutdownException, KeyboardInterrupt):
            pass  # the process is shutting down: close() still stops the server

    def close(self) -> None:
        """Stop serving, leave the ROS graph."""
        import rclpy
        self._stopping.set()
        self._thread.join(timeout=2.0)
        self._executor.shutdown(timeout_sec=0.5)
        self._node.destroy_node()
        if self._context.ok():
            rclpy.shutdown(context=self._context)
        self._server.stop()

    def __enter__(self) -> "LiveView":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def cmd_layout(args: argparse.Namespace) -> int:
    """Print the Foxglove layout (or its path), to import in Foxglove."""
    path = layout_file()
    if args.path:
        print(path)
    else:
        sys.stdout.write(path.read_text(encoding="utf-8"))
    return 0


def register_cli(sub: Any) -> None:
    layout = sub.add_parser("foxglove-layout", help="print the Foxglove layout for live runs and "
                                                    "bags (cableloop foxglove-layout > cableloop.json)")
    layout.add_argument("--path", action="store_true", help="print the file's path instead")
    layout.set_defaults(func=cmd_layout)
