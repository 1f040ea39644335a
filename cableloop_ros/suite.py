"""The in-process suite runner: any set of the nodes on one executor, in one process, with its own
``rclpy.Context`` and ROS domain id, started and stopped cleanly. ``cableloop run``, the pytest
plugin and the project's tests all use it; no ``ros2 launch`` needed.

Modes:

* ``realtime``: the driver paces the simulation to the wall clock; the executor spins (in the
  calling thread with :meth:`Suite.spin`, or in a background thread with :meth:`Suite.spin_background`).
* ``lockstep``: no node has a timer that matters; :meth:`Suite.advance` runs cycles of
  *inputs -> kinematics cycle -> set-point delivered -> driver steps one cycle -> state delivered*,
  waiting for each message to arrive, so a run is a function of its inputs (and much faster than
  real time). Hooks registered with :meth:`Suite.before_cycle` inject inputs at exact cycle times.
* ``fast``: the driver free-runs as fast as it can, the other nodes follow on simulation time.
"""
from __future__ import annotations

import os
import signal
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from cableloop_sim import DEFAULT_MECHANISM, CableloopError, load_mechanism

MODES = ("realtime", "lockstep", "fast")
NODE_KINDS = ("kinematics", "driver", "monitor", "recorder")
_domain_lock = threading.Lock()
_next_domain = [int(os.environ.get("CABLELOOP_DOMAIN_BASE", "1"))]


class SuiteError(CableloopError, RuntimeError):
    """The suite could not start, or a lock-step wait timed out."""


def allocate_domain_id(low: int = 1, high: int = 59) -> int:
    """A domain id not yet used by this process (cycling in [low, high]); ROS allows 0..101 (232 on Linux)."""
    with _domain_lock:
        d = _next_domain[0]
        if d < low or d > high:
            d = low
        _next_domain[0] = d + 1
        return d


@dataclass
class SuiteConfig:
    nodes: Sequence[str] = ("kinematics", "driver", "monitor")
    mechanism: str = DEFAULT_MECHANISM
    overrides: Mapping[str, Any] = field(default_factory=dict)  # flat mechanism overrides
    params_file: str | None = None  # a ROS parameter file (config/params/*.yaml)
    parameters: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)  # per node kind
    mode: str = "realtime"
    domain_id: int | None = None
    bag_dir: str | None = None  # recorder's bag directory (bags/)
    run_id: str | None = None
    metadata: Mapping[str, Any] = field(default_factory=dict)  # extra run metadata for the bag


class Suite:
    """Start with ``with Suite(SuiteConfig(...)) as suite:`` or :meth:`start`/:meth:`stop`."""

    def __init__(self, config: SuiteConfig | None = None, **kwargs: Any):
        self.config = config or SuiteConfig(**kwargs)
        if self.config.mode not in MODES:
            raise SuiteError(f"mode must be one of {MODES}, got {self.config.mode!r}")
        unknown = [n for n in self.config.nodes if n not in NODE_KINDS]
        if unknown:
            raise SuiteError(f"unknown node kind(s) {unknown}; known: {NODE_KINDS}")
        self.context: Context | None = None
        self.executor: SingleThreadedExecutor | None = None
        self.nodes: dict[str, Node] = {}
        self.extra_nodes: list[Node] = []
        self.domain_id = self.config.domain_id
        self._hooks: list[Callable[[int], None]] = []
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self.mech = load_mechanism(self.config.mechanism, **dict(self.config.overrides))

    # -- life cycle -----------------------------------------------------------------
    def __enter__(self) -> "Suite":
        return self.start()

    def __exit__(self, *exc: Any) -> None:
        self.stop()

    def start(self) -> "Suite":
        if self.context is not None:
            return self
        os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        if self.domain_id is None:
            self.domain_id = allocate_domain_id()
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self.executor = (EventsExecutor if os.environ.get("CABLELOOP_EXECUTOR", "events") == "events" else SingleThreadedExecutor)(context=self.context)
        try:
            for kind in ("driver", "kinematics", "monitor", "recorder"):  # driver first: it owns the clock
                if kind in self.config.nodes:
                    self.nodes[kind] = self._make(kind)
                    if kind != "recorder":
                        self.executor.add_node(self.nodes[kind])
            if "recorder" in self.nodes:
                self._start_recorder(self.nodes["recorder"])
        except Exception:
            self.stop()
            raise
        return self

    def _node_kwargs(self, kind: str) -> dict[str, Any]:
        cfg = self.config
        params: dict[str, Any] = {"mechanism": cfg.mechanism, **dict(cfg.overrides)}
        if kind != "driver":
            params["use_sim_time"] = True  # the driver's /clock is the suite's time
        if kind == "driver":
            params["mode"] = cfg.mode
        if kind == "kinematics" and cfg.mode == "lockstep":
            params["timers"] = False
        params.update(cfg.parameters.get(kind, {}))
        kwargs: dict[str, Any] = {"context": self.context,
                                  "parameter_overrides": [Parameter(k, value=v) for k, v in params.items()]}
        if cfg.params_file:
            kwargs["cli_args"] = ["--ros-args", "--params-file", str(cfg.params_file)]
        return kwargs

    def _make(self, kind: str) -> Node:
        if kind == "recorder":
            from .bag.recorder import Recorder
            meta = {"mechanism": self.mech.name, "mechanism_config": self.mech.config.to_dict(),
                    "parameters": {k: dict(v) for k, v in self.config.parameters.items()},
                    "overrides": dict(self.config.overrides), "mode": self.config.mode,
                    "params_file": Path(self.config.params_file).read_text() if self.config.params_file else "",
                    **dict(self.config.metadata)}
            return Recorder(self.config.bag_dir or "bags", self.config.run_id, meta, context=self.context)
        from .driver_node import DriverNode
        from .kinematics_node import KinematicsNode
        from .monitor_node import MonitorNode
        cls = {"kinematics": KinematicsNode, "driver": DriverNode, "monitor": MonitorNode}[kind]
        return cls(mechanism=self.mech, **self._node_kwargs(kind))

    def _start_recorder(self, recorder: Node) -> None:
        """The recorder spins on its own executor and thread, so recording never slows the suite
        (and its raw subscriptions need the classic executor)."""
        self._rec_executor = SingleThreadedExecutor(context=self.context)
        self._rec_executor.add_node(recorder)
        self._rec_stop = threading.Event()

        def spin() -> None:
            while not self._rec_stop.is_set():
                try:
                    self._rec_executor.spin_once(timeout_sec=0.01)
                except ExternalShutdownException:
                    break
                except Exception:  # noqa: BLE001 - context torn down under us at exit
                    if not self.context or not self.context.ok():
                        break
                    raise
        self._rec_thread = threading.Thread(target=spin, name="cableloop-recorder", daemon=True)
        self._rec_thread.start()

    def _stop_recorder(self) -> None:
        if getattr(self, "_rec_thread", None) is None:
            return
        time.sleep(0.3)  # let the last messages in flight arrive
        self._rec_stop.set()
        self._rec_thread.join(timeout=5.0)
        self._rec_thread = None
        rec = self.nodes.pop("recorder")
        self._rec_executor.remove_node(rec)
        rec.destroy_node()  # closes the bag
        self._rec_executor.shutdown(timeout_sec=1.0)

    def add_node(self, node: Node) -> Node:
        """Spin a node of your own (created with ``context=suite.context``) with the suite."""
        if self.executor is None:
            raise SuiteError("start the suite before adding nodes")
        self.executor.add_node(node)
        self.extra_nodes.append(node)
        return node

    def stop(self) -> None:
        """Stop spinning, close the bag, destroy every node, shut the context down. Idempotent."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        if self.executor is not None and "recorder" in self.nodes:
            self._drain(0.05)
        self._stop_recorder()
        for node in [*self.extra_nodes, *reversed(list(self.nodes.values()))]:
            try:
                if self.executor is not None:
                    self.executor.remove_node(node)
                node.destroy_node()
            except Exception:  # noqa: BLE001 - shutting down: keep going
                pass
        self.nodes, self.extra_nodes = {}, []
        if self.executor is not None:
            self.executor.shutdown(timeout_sec=1.0)
            self.executor = None
        if self.context is not None:
            try:
                rclpy.shutdown(context=self.context)
            except Exception:  # noqa: BLE001 - already shut down (e.g. by a signal)
                pass
            self.context = None

    # -- accessors ------------------------------------------------------------------
    def __getitem__(self, kind: str) -> Node:
        try:
            return self.nodes[kind]
        except KeyError:
            raise SuiteError(f"this suite has no {kind} node (it runs {list(self.nodes)})") from None

    @property
    def sim_time_ns(self) -> int:
        return self["driver"].sim_time_ns()

    @property
    def bag_path(self) -> Path | None:
        rec = self.nodes.get("recorder")
        return None if rec is None else Path(rec.bag_path)

    # -- spinning -------------------------------------------------------------------
    def spin_once(self, timeout: float = 0.0) -> None:
        self.executor.spin_once(timeout_sec=timeout)

    def wait_until(self, predicate: Callable[[], bool], timeout: float = 5.0, what: str = "condition") -> None:
        """Spin until ``predicate()`` holds; :class:`SuiteError` after ``timeout`` wall-clock seconds."""
        if self._thread is not None:
            deadline = time.monotonic() + timeout
            while not predicate():
                if time.monotonic() > deadline:
                    raise SuiteError(f"timed out after {timeout:g} s waiting for {what}")
                time.sleep(0.001)
            return
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise SuiteError(f"timed out after {timeout:g} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.001)

    def _drain(self, seconds: float) -> None:
        """Spin for a short wall-clock window so that pending messages are delivered."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.001)

    def spin(self, duration: float | None = None, should_stop: Callable[[], bool] | None = None) -> None:
        """Spin in this thread (real-time or fast mode) for ``duration`` wall seconds, until
        ``should_stop()`` or until :meth:`request_stop` / SIGINT / SIGTERM."""
        end = None if duration is None else time.monotonic() + duration
        try:
            while not self._stop.is_set() and (end is None or time.monotonic() < end):
                if should_stop is not None and should_stop():
                    break
                self.executor.spin_once(timeout_sec=0.01)
        except ExternalShutdownException:
            pass

    def spin_background(self) -> None:
        """Spin the executor in a daemon thread until :meth:`stop`."""
        if self._thread is not None:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self.spin, name="cableloop-suite", daemon=True)
        self._thread.start()

    def request_stop(self) -> None:
        self._stop.set()

    # -- lock-step ------------------------------------------------------------------
    def before_cycle(self, hook: Callable[[int], None]) -> None:
        """Call ``hook(t_ns)`` at the start of every lock-step cycle (inputs due at time t)."""
        self._hooks.append(hook)

    def advance(self, seconds: float, timeout: float = 10.0) -> None:
        """Lock-step: run whole kinematics cycles covering ``seconds`` of simulation time."""
        if self.config.mode != "lockstep":
            raise SuiteError("advance() needs mode='lockstep'")
        kin, drv = self.nodes.get("kinematics"), self["driver"]
        period = kin.period if kin is not None else drv.steps_per_publish * drv.dt
        self._drain(0.003)  # messages published by the caller since the last advance
        for _ in range(max(1, int(round(seconds / period)))):
            self.cycle(period, timeout)

    def cycle(self, period: float, timeout: float = 10.0) -> None:
        drv, kin = self["driver"], self.nodes.get("kinematics")
        t = drv.sim_time_ns()
        for hook in self._hooks:
            hook(t)
        if kin is not None:
            self.wait_until(lambda: kin.get_clock().now().nanoseconds >= t, timeout, "the clock to reach the kinematics node")
            self.spin_pending(kin)
            kin.cycle(now_ns=t)
            self.wait_until(lambda: drv.last_setpoint_stamp >= t, timeout, "the set-point to reach the driver")
        drv.advance(period)
        mon = self.nodes.get("monitor")
        if mon is not None:
            t_state = drv.sim_time_ns()
            self.wait_until(lambda: mon.last_state_ns >= t_state, timeout, "the state to reach the monitor")

    def spin_pending(self, kin: Node) -> None:
        """Deliver inputs published so far to the kinematics node (counted by its publishers' side)."""
        expected = getattr(self, "_inputs_published", 0)
        if expected:
            self.wait_until(lambda: kin.inputs_received >= expected, 5.0, "inputs to reach the kinematics node")

    def count_input(self, n: int = 1) -> None:
        """Tell the lock-step loop that n more inputs (goal/twist/payload) were published for it."""
        self._inputs_published = getattr(self, "_inputs_published", 0) + n


def install_signal_handlers(suite: Suite) -> None:
    """SIGINT/SIGTERM stop the suite's spinning; :meth:`Suite.stop` then closes everything cleanly."""
    def handler(signum: int, frame: Any) -> None:
        suite.request_stop()
    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)


def run_single_node(cls: type, args: Iterable[str] | None = None) -> None:
    """``main()`` of a node module: one node, its own context, parameters from ``--ros-args``."""
    import sys
    argv = list(sys.argv if args is None else args)
    context = Context()
    rclpy.init(args=argv, context=context)
    node = cls(context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        if context.ok():
            rclpy.shutdown(context=context)
