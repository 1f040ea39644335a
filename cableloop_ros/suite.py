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
from typing import Any, Callable, Mapping, Sequence

import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
import yaml

from cableloop_sim import DEFAULT_MECHANISM, CableloopError, load_mechanism
from cableloop_sim.as_built import AsBuilt, as_built_from, as_built_mechanism

from .parameters import ros_value

from .lifecycle import activate

MODES = ("realtime", "lockstep", "fast")
LAYOUTS = ("in-process", "driver-process")
#: The monitor's driver timeout (wall clock) in lock-step suites, unless a value is given.
LOCKSTEP_DRIVER_TIMEOUT = 5.0
NODE_KINDS = ("kinematics", "driver", "monitor", "recorder")
_domain_lock = threading.Lock()
_next_domain = [0]
#: Domain ids handed out automatically (tests, the pytest plugin); explicit ids may use the rest.
AUTO_DOMAINS = (int(os.environ.get("CABLELOOP_DOMAIN_BASE", "1")), int(os.environ.get("CABLELOOP_DOMAIN_LAST", "40")))


class SuiteError(CableloopError, RuntimeError):
    """The suite could not start, or a lock-step wait timed out."""


class DomainLease:
    """A ROS domain id no other cableloop process on this host is using: each id in
    :data:`AUTO_DOMAINS` has a lock file, held (``flock``) for as long as the lease lives, so
    parallel test runs and users never share a domain."""

    def __init__(self) -> None:
        from .domain_lock import try_lock
        low, high = AUTO_DOMAINS
        span = high - low + 1
        with _domain_lock:
            start = _next_domain[0]
            for k in range(span):
                domain = low + (start + k) % span
                fh = try_lock(domain)
                if fh is None:
                    continue
                _next_domain[0] = (start + k + 1) % span  # rotate, so a just-freed id rests a while
                self.domain_id, self._fh = domain, fh
                return
        raise SuiteError(f"every ROS domain id in {low}..{high} is in use by another cableloop process "
                         "(set CABLELOOP_DOMAIN_BASE/CABLELOOP_DOMAIN_LAST to widen the range)")

    def release(self) -> None:
        if self._fh is not None:
            self._fh.close()  # closing the file releases the lock
            self._fh = None


def params_file_mechanism(path: str | os.PathLike[str]) -> tuple[str | None, dict[str, Any]]:
    """The mechanism name and overrides a ROS parameter file sets for every node (its ``/**``
    block). The whole file is checked first (:func:`~cableloop_ros.params_file.check_params_file`):
    a missing, unreadable or malformed file, an unknown node block or key, a value of the wrong
    type, and mechanism keys in a node's own block (the nodes would disagree about the robot) are
    :class:`SuiteError` s naming the file and key."""
    from .node_base import OVERRIDE_NAMES
    from .params_file import check_params_file
    try:
        blocks = check_params_file(path)
    except CableloopError as exc:
        raise SuiteError(str(exc)) from None
    params = blocks.get("/**", {})
    return params.get("mechanism"), {k: v for k, v in params.items() if k in OVERRIDE_NAMES}


def params_file_as_built(path: str | os.PathLike[str]) -> str | None:
    """The driver's ``as_built`` file named in a ROS parameter file (its ``cableloop_driver``
    or ``/**`` block), or None."""
    from cableloop_sim.config import parse_yaml
    data = parse_yaml(Path(path).read_text(), str(path))
    found = None
    for node in ("/**", "cableloop_driver", "/cableloop_driver"):
        block = data.get(node) if isinstance(data, dict) else None
        params = block.get("ros__parameters") if isinstance(block, dict) else None
        if isinstance(params, dict) and params.get("as_built"):
            found = str(params["as_built"])
    return found


@dataclass
class SuiteConfig:
    nodes: Sequence[str] = ("kinematics", "driver", "monitor")
    mechanism: str | None = None  # None: the parameter file's, else the default mechanism
    overrides: Mapping[str, Any] = field(default_factory=dict)  # flat mechanism overrides
    params_file: str | None = None  # a ROS parameter file (config/params/*.yaml)
    parameters: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)  # per node kind
    mode: str = "realtime"
    domain_id: int | None = None
    bag_dir: str | None = None  # recorder's bag directory (bags/)
    run_id: str | None = None
    metadata: Mapping[str, Any] = field(default_factory=dict)  # extra run metadata for the bag
    recording: Any = None  # bag.options.RecordingOptions: -o, splitting, topics, compression
    #: the simulated robot as built: an as-built file (path) or its deviations (mapping); None:
    #: the nominal mechanism. Only the driver runs it; kinematics and monitor keep the nominal.
    as_built: str | os.PathLike[str] | Mapping[str, Any] | None = None
    #: where the driver runs: "in-process" (on the suite's executor; needed by lock-step) or
    #: "driver-process" (its own process, as the hardware would be: real-time and fast modes)
    layout: str = "in-process"


def as_built_metadata(as_built: AsBuilt | None, robot: Any) -> dict[str, Any]:
    """The bag's record of the robot as built, beside the nominal ``mechanism_config``: the
    description as given (``as_built``: the file's text), where it came from, and the resolved
    config of the simulated robot (``as_built_config``, in the layout of ``mechanism_config``).
    Nothing without an as-built description (a nominal run's bag is unchanged)."""
    if as_built is None:
        return {}
    text = as_built.text or yaml.safe_dump(as_built.to_dict(), sort_keys=False)
    return {"as_built": text, "as_built_source": as_built.source, "as_built_config": robot.config.to_dict()}


class Suite:
    """Start with ``with Suite(SuiteConfig(...)) as suite:`` or :meth:`start`/:meth:`stop`."""

    def __init__(self, config: SuiteConfig | None = None, **kwargs: Any):
        self.config = config or SuiteConfig(**kwargs)
        if self.config.mode not in MODES:
            raise SuiteError(f"mode must be one of {MODES}, got {self.config.mode!r}")
        if self.config.layout not in LAYOUTS:
            raise SuiteError(f"layout must be one of {LAYOUTS}, got {self.config.layout!r}")
        if self.config.layout == "driver-process" and self.config.mode == "lockstep":
            raise SuiteError("a lock-step suite steps its driver itself: use layout 'in-process'")
        unknown = [n for n in self.config.nodes if n not in NODE_KINDS]
        if unknown:
            raise SuiteError(f"unknown node kind(s) {unknown}; known: {NODE_KINDS}")
        self.context: Context | None = None
        self.executor: SingleThreadedExecutor | None = None
        self.nodes: dict[str, Node] = {}
        self.extra_nodes: list[Node] = []
        self.domain_id = self.config.domain_id
        self._hooks: list[Callable[[int], None]] = []
        self._inputs_published = 0  # lock-step: inputs sent to the kinematics node so far
        self._driver_inputs = 0  # lock-step: inputs sent to the driver so far
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self.recorder: Any = None  # a RecorderProcess when "recorder" is among the nodes
        self.driver_process: Any = None  # a DriverProcess with layout "driver-process"
        self._driver_lost: str | None = None
        self._lease: DomainLease | None = None
        name, overrides = (None, {}) if not self.config.params_file else params_file_mechanism(self.config.params_file)
        self.mechanism_name = self.config.mechanism or name or DEFAULT_MECHANISM
        self.overrides = {**overrides, **dict(self.config.overrides)}  # the caller's win over the file's
        self.mech = load_mechanism(self.mechanism_name, **self.overrides)
        as_built = self.config.as_built
        if as_built is None and self.config.params_file:
            as_built = params_file_as_built(self.config.params_file)
        self.as_built = as_built_from(as_built)
        self._as_built_path = os.fspath(as_built) if isinstance(as_built, (str, os.PathLike)) else None
        #: the driver's robot: the nominal mechanism unless an as-built description is given
        self.robot = self.mech if self.as_built is None else as_built_mechanism(self.mech, self.as_built)

    # -- life cycle -----------------------------------------------------------------
    def __enter__(self) -> "Suite":
        return self.start()

    def __exit__(self, *exc: Any) -> None:
        self.stop()

    def start(self) -> "Suite":
        if self.context is not None:
            return self
        os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        from .bag.transport import use_fastdds_profile
        use_fastdds_profile()  # shared-memory room so the recorder loses nothing at high rates
        if self.domain_id is None:
            self._lease = DomainLease()
            self.domain_id = self._lease.domain_id
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain_id, signal_handler_options=SignalHandlerOptions.NO)
        # rclpy's C++ events executor: several times faster than the Python one for this traffic
        use_events = os.environ.get("CABLELOOP_EXECUTOR", "events") == "events"
        self.executor = (EventsExecutor if use_events else SingleThreadedExecutor)(context=self.context)
        try:
            if "recorder" in self.config.nodes:
                self._start_recorder()
            if "driver" in self.config.nodes and self.config.layout == "driver-process":
                self._start_driver_process()
            for kind in ("driver", "kinematics", "monitor"):  # driver first: it owns the clock
                if kind in self.config.nodes and not (kind == "driver" and self.driver_process is not None):
                    self.nodes[kind] = self._make(kind)
                    self.executor.add_node(self.nodes[kind])
                    activate(self.nodes[kind])  # managed nodes: configure, activate
            if self.driver_process is not None:
                self._wait_for_driver()
            if self.recorder is not None:
                self._wait_for_recorder()
        except Exception:
            self.stop()
            raise
        return self

    def _start_driver_process(self) -> None:
        """The driver in its own process (same domain, same parameters as in process)."""
        from .driver_process import DriverProcess, DriverProcessError
        cfg = self.config
        self.driver_process = DriverProcess(self.domain_id, self.mechanism_name, self.overrides,
                                            self._node_params("driver"), cfg.params_file,
                                            cfg.as_built if cfg.as_built is not None else self._as_built_path)
        try:
            self.driver_process.start()
        except DriverProcessError as exc:
            self.driver_process = None
            raise SuiteError(str(exc)) from None

    @property
    def driver_exit(self) -> str | None:
        """Why the driver process ended unasked (None while it runs, or in process)."""
        if self._driver_lost is not None:
            return self._driver_lost
        return None if self.driver_process is None else self.driver_process.exit_reason

    def _node_kwargs(self, kind: str) -> dict[str, Any]:
        cfg = self.config
        params = self._node_params(kind)
        kwargs: dict[str, Any] = {"context": self.context,
                                  "parameter_overrides": [Parameter(k, value=v) for k, v in
                                                          ((k, ros_value(v)) for k, v in params.items())
                                                          if v is not None]}
        if cfg.params_file:
            kwargs["cli_args"] = ["--ros-args", "--params-file", str(cfg.params_file)]
        return kwargs

    def _node_params(self, kind: str) -> dict[str, Any]:
        """The parameter overrides a node of ``kind`` starts with (besides the parameter file)."""
        cfg = self.config
        params: dict[str, Any] = {"mechanism": self.mechanism_name, **self.overrides}
        if kind != "driver":
            params["use_sim_time"] = True  # the driver's /clock is the suite's time
        if kind == "driver":
            params["mode"] = cfg.mode
            if self._as_built_path is not None:
                params["as_built"] = self._as_built_path  # shown by the parameter services
        if kind == "kinematics" and cfg.mode == "lockstep":
            params["cycle_source"] = "external"
        if kind == "monitor" and cfg.mode == "lockstep" and not self._file_sets("cableloop_monitor", "driver_timeout"):
            # the driver's liveness is judged on the wall clock; in lock-step the suite's own
            # pace (a loaded host, a slow hook) sets it, so the real-time 0.5 s would read a
            # busy host as a dead driver. An explicit value (file or parameters) still wins.
            params["driver_timeout"] = LOCKSTEP_DRIVER_TIMEOUT
        params.update(cfg.parameters.get(kind, {}))
        return params

    def _file_sets(self, node: str, key: str) -> bool:
        """Whether the parameter file sets ``key`` for ``node`` (its block or ``/**``)."""
        if not self.config.params_file:
            return False
        from .params_file import read_params_file
        blocks = read_params_file(self.config.params_file)
        return any(key in params for name, params in blocks.items() if name.lstrip("/") in (node, "**"))

    def _make(self, kind: str) -> Node:
        from .driver_node import DriverNode
        from .kinematics_node import KinematicsNode
        from .monitor_node import MonitorNode
        cls = {"kinematics": KinematicsNode, "driver": DriverNode, "monitor": MonitorNode}[kind]
        extra = {"robot": self.robot} if kind == "driver" and self.as_built is not None else {}
        return cls(mechanism=self.mech, **extra, **self._node_kwargs(kind))

    def _start_recorder(self) -> None:
        """The recorder runs in its own process (same domain), so recording never slows the
        suite; it is started first so that it hears the first message."""
        from .recorder_process import RecorderProcess
        cfg = self.config
        meta = {"mechanism": self.mech.name, "mechanism_config": self.mech.config.to_dict(),
                "parameters": {k: dict(v) for k, v in cfg.parameters.items()},
                "overrides": dict(self.overrides), "mode": cfg.mode,
                "params_file": Path(cfg.params_file).read_text() if cfg.params_file else "",
                **as_built_metadata(self.as_built, self.robot), **dict(cfg.metadata)}
        self.recorder = RecorderProcess(self.domain_id, cfg.bag_dir or "bags", cfg.run_id, meta,
                                        cfg.recording).start()

    def _wait_for_driver(self, timeout: float = 20.0) -> None:
        """Until the driver process's state reaches the suite and it subscribes to the
        set-points (else the first goals' set-points would go nowhere)."""
        from msgs_py import topics
        probe = next(iter(self.nodes.values()), None)
        if probe is None:
            return
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if not self.driver_process.alive:
                raise SuiteError(f"{self.driver_exit} while starting")
            subscribed = any(i.node_name == "cableloop_driver"
                             for i in probe.get_subscriptions_info_by_topic(topics.SLIDER_SETPOINTS.name))
            publishing = any(i.node_name == "cableloop_driver"
                             for i in probe.get_publishers_info_by_topic(topics.JOINT_STATES.name))
            if subscribed and publishing:
                self.drain(0.05)  # discovery seen: give the matching a moment
                self.driver_process.go()
                self.wait_until(lambda: self.sim_time_ns > 0 or not self.driver_process.alive,
                                max(1.0, deadline - time.monotonic()), "the driver's first state")
                return
            self.drain(0.02)
        raise SuiteError(f"the driver process did not reach the suite in domain {self.domain_id} within {timeout:g} s")

    def _wait_for_recorder(self, timeout: float = 10.0) -> None:
        """Until the recorder's subscriptions are matched by the suite's publishers."""
        probe = next(iter(self.nodes.values()), None)
        if probe is None:
            return
        deadline = time.monotonic() + timeout
        wanted = list(self.recorder.topics)  # every topic it records (--topics/--exclude)
        while time.monotonic() < deadline:
            if all(any(i.node_name == "cableloop_recorder" for i in probe.get_subscriptions_info_by_topic(n))
                   for n in wanted):
                self.drain(0.05)  # discovery seen: give the matching a moment
                return
            self.drain(0.02)
        raise SuiteError(f"the recorder did not join domain {self.domain_id} within {timeout:g} s")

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
        if self.executor is not None and self.recorder is not None:
            self.drain(0.05)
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
        if self.driver_process is not None:
            self._driver_lost = self.driver_process.exit_reason  # before stop(): it asks the child to end
            self.driver_process.stop()
        if self.recorder is not None:
            self.recorder_stats = self.recorder.stop()  # after the nodes: nothing more to hear
        if self._lease is not None:
            self._lease.release()
            self._lease = None

    # -- accessors ------------------------------------------------------------------
    def __getitem__(self, kind: str) -> Node:
        try:
            return self.nodes[kind]
        except KeyError:
            raise SuiteError(f"this suite has no {kind} node (it runs {list(self.nodes)})") from None

    @property
    def sim_time_ns(self) -> int:
        """Simulation time of the driver's latest state (heard by the monitor or the kinematics
        node when the driver runs in its own process)."""
        if self.driver_process is None:
            return self["driver"].sim_time_ns()
        heard = [-1]
        if "monitor" in self.nodes:
            heard.append(self.nodes["monitor"].last_state_ns)
        if "kinematics" in self.nodes and self.nodes["kinematics"].clock.last_ns is not None:
            heard.append(self.nodes["kinematics"].clock.last_ns)
        return max(0, max(heard))

    @property
    def bag_path(self) -> Path | None:
        return None if self.recorder is None else self.recorder.bag_path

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

    def drain(self, seconds: float) -> None:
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
                if self.driver_process is not None and not self.driver_process.alive:
                    break  # a dead driver ends the run (see driver_exit); nothing moves any more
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

    @property
    def stopping(self) -> bool:
        """True once :meth:`request_stop` (or SIGINT/SIGTERM via :func:`install_signal_handlers`) was called."""
        return self._stop.is_set()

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
        self.drain(0.003)  # messages published by the caller since the last advance
        for _ in range(max(1, int(round(seconds / period)))):
            self.cycle(period, timeout)

    def cycle(self, period: float, timeout: float = 10.0) -> None:
        drv, kin = self["driver"], self.nodes.get("kinematics")
        t = drv.sim_time_ns()
        for hook in self._hooks:
            hook(t)
        if kin is not None and kin.lifecycle_state != "unconfigured":  # unconfigured: no set-points to wait for
            self.wait_until(lambda: kin.get_clock().now().nanoseconds >= t, timeout, "the clock to reach the kinematics node")
            self.spin_pending(kin)
            kin.cycle(now_ns=t)
            self.wait_until(lambda: drv.last_setpoint_stamp >= t, timeout, "the set-point to reach the driver")
        expected = self._driver_inputs
        if expected:
            self.wait_until(lambda: drv.inputs_received >= expected, timeout, "inputs to reach the driver")
        drv.advance(period)
        mon = self.nodes.get("monitor")
        if mon is not None:
            t_state = drv.sim_time_ns()
            self.wait_until(lambda: mon.last_state_ns >= t_state, timeout, "the state to reach the monitor")

    def spin_pending(self, kin: Node) -> None:
        """Deliver inputs published so far to the kinematics node (counted by its publishers' side)."""
        expected = self._inputs_published
        if expected:
            self.wait_until(lambda: kin.inputs_received >= expected, 5.0, "inputs to reach the kinematics node")

    def count_driver_input(self, n: int = 1) -> None:
        """Tell the lock-step loop that n more inputs (disturbances) were published for the driver."""
        self._driver_inputs += n

    def count_input(self, n: int = 1) -> None:
        """Tell the lock-step loop that n more inputs (goal/twist/payload) were published for it."""
        self._inputs_published += n


def install_signal_handlers(suite: Suite) -> None:
    """SIGINT/SIGTERM stop the suite's spinning; :meth:`Suite.stop` then closes everything cleanly.
    The first signal is kept in ``suite.stop_signal`` (the CLI exits 128 + its number)."""
    def handler(signum: int, frame: Any) -> None:
        if getattr(suite, "stop_signal", None) is None:
            suite.stop_signal = signum
        suite.request_stop()
    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
