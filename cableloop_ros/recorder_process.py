"""The recorder in a process of its own, so that recording never takes time (or the GIL) from
the nodes it records. It joins the suite's ROS domain, subscribes to every topic, and closes its
bag when told to, when it gets SIGINT/SIGTERM, or when its parent goes away."""
from __future__ import annotations

import multiprocessing as mp
import os
import signal
import time
from pathlib import Path
from typing import Any, Mapping


class RecorderProcess:
    """Start with :meth:`start` (returns once the recorder is subscribed), stop with :meth:`stop`
    (returns once the bag is closed, with the writer's statistics)."""

    def __init__(self, domain_id: int, bag_dir: str | os.PathLike[str] | None = None,
                 run_id: str | None = None, metadata: Mapping[str, Any] | None = None,
                 options: Any = None):
        self.domain_id = int(domain_id)
        self.bag_dir = None if bag_dir is None else str(bag_dir)
        self.run_id = run_id
        self.metadata = dict(metadata or {})
        self.options = options  # a cableloop_ros.bag.options.RecordingOptions, or None
        self.bag_path: Path | None = None
        self.topics: list[str] = []  # the topics it records (known once started)
        self.stats: dict[str, Any] | None = None
        self._proc: mp.Process | None = None
        self._conn: Any = None

    @property
    def pid(self) -> int | None:
        return None if self._proc is None else self._proc.pid

    def start(self, timeout: float = 30.0) -> "RecorderProcess":
        ctx = mp.get_context("spawn")  # never fork a process that runs DDS threads
        parent, child = ctx.Pipe()
        self._proc = ctx.Process(target=_child_main, name="cableloop-recorder", daemon=True,
                                 args=(self.domain_id, self.bag_dir, self.run_id, self.metadata,
                                       self.options, child))
        self._proc.start()
        child.close()
        self._conn = parent
        if not parent.poll(timeout):
            self.kill()
            raise RuntimeError(f"the recorder process did not start within {timeout:g} s")
        kind, value = parent.recv()
        if kind != "ready":
            self._proc.join(5.0)
            raise RuntimeError(f"the recorder process failed to start: {value}")
        self.bag_path = Path(value["path"])
        self.topics = list(value["topics"])
        return self

    def stop(self, idle: float = 0.3, timeout: float = 30.0) -> dict[str, Any] | None:
        """Ask the recorder to finish: it records until no message has arrived for ``idle``
        seconds, closes the bag and exits."""
        if self._proc is None:
            return self.stats
        try:
            self._conn.send(("stop", idle))
            if self._conn.poll(timeout):
                kind, value = self._conn.recv()
                if kind == "closed":
                    self.stats = value
        except (EOFError, BrokenPipeError, OSError):
            pass
        self._proc.join(timeout)
        if self._proc.is_alive():
            self.kill()
        self._proc = None
        return self.stats

    def kill(self) -> None:
        if self._proc is not None and self._proc.is_alive():
            self._proc.kill()
            self._proc.join(5.0)


def _child_main(domain_id: int, bag_dir: str | None, run_id: str | None, metadata: dict[str, Any],
                options: Any, conn: Any) -> None:
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    from .bag.transport import use_fastdds_profile
    use_fastdds_profile()
    stop = {"requested": False, "idle": 0.3}

    def on_signal(signum: int, frame: Any) -> None:
        stop["requested"], stop["idle"] = True, 0.0
    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    ctx = Context()
    rclpy.init(args=[], context=ctx, domain_id=domain_id,
               signal_handler_options=SignalHandlerOptions.NO)
    try:
        from .bag.recorder import Recorder
        rec = Recorder(bag_dir, run_id, metadata, context=ctx, options=options)
    except Exception as exc:  # noqa: BLE001 - reported to the parent
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
        rclpy.shutdown(context=ctx)
        return
    conn.send(("ready", {"path": str(rec.bag_path), "topics": rec.topics}))
    seen, last_change = -1, time.monotonic()
    pause = 0.001
    try:
        while ctx.ok():
            # take what arrived from every subscription, then sleep a little: no executor (see
            # Recorder.poll). The pause grows to 10 ms while nothing arrives (an empty poll
            # costs ~0.2 ms) and drops to 1 ms with traffic: 10 ms is 100 messages of a 10 kHz
            # topic, against reader histories of msgs_py.qos.RECORDER_DEPTH.
            if rec.poll():
                pause = 0.001
            else:
                time.sleep(pause)
                pause = min(0.01, pause * 1.5)
            if conn.poll():
                try:
                    kind, value = conn.recv()
                except EOFError:  # the parent is gone: close the bag now
                    kind, value = "stop", 0.0
                if kind == "stop":
                    stop["requested"], stop["idle"] = True, float(value)
            count = rec.writer.accepted
            now = time.monotonic()
            if count != seen:
                seen, last_change = count, now
            if stop["requested"] and now - last_change >= stop["idle"]:
                break
    except (ExternalShutdownException, KeyboardInterrupt):
        pass
    rec.poll()  # what arrived during the last check
    stats = rec.close()
    rec.destroy_node()
    rclpy.shutdown(context=ctx)
    try:
        conn.send(("closed", {"path": str(stats.path), "message_count": stats.message_count,
                              "dropped": stats.dropped, "bytes_written": stats.bytes_written,
                              "topic_counts": dict(stats.topic_counts),
                              "files": [str(f) for f in stats.files]}))
    except (BrokenPipeError, OSError):
        pass
