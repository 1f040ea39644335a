"""Launch-free integration testing against the simulated robot (the ``cableloop`` pytest plugin).

``SuiteHandle`` wraps a running :class:`~cableloop_ros.suite.Suite` and a probe node: publish a goal,
a twist, a payload or a disturbance; wait for a topic or a status; read the latest state. In the
default ``lockstep`` mode time only moves when the test asks (``advance``, or a ``wait_for`` with a
timeout in simulated seconds), so tests are reproducible and faster than real time; in
``realtime`` mode the suite spins in a background thread and timeouts are wall-clock seconds.

Use it from pytest::

    @pytest.mark.cableloop(mechanism="spatial_symmetric")
    def test_goal(cableloop_suite):
        cableloop_suite.publish_goal([0.05, 0.0, 0.02])
        cableloop_suite.wait_for_status("workspace", "OK")
"""
from __future__ import annotations

import time
from typing import Any, Callable, Iterable, Mapping

import numpy as np

from msgs_py import topics
from msgs_py.convert import joint_state_arrays, point_array
from msgs_py.topics import MONITOR_PREFIX

from .probe import Probe
from .suite import Suite, SuiteConfig, SuiteError


class SuiteHandle:
    """What a test holds: the suite, its mechanism, context and domain id, and a probe."""

    def __init__(self, suite: Suite):
        self.suite = suite
        self.mech = suite.mech
        self.probe: Probe = suite.add_node(Probe(context=suite.context))
        self.lockstep = suite.config.mode == "lockstep"
        if not self.lockstep:
            suite.spin_background()
        self.settle()

    @property
    def context(self):
        return self.suite.context

    @property
    def domain_id(self) -> int:
        return int(self.suite.domain_id)

    def add_node(self, node: Any) -> Any:
        """Spin your own node (created with ``context=handle.context``) with the suite."""
        return self.suite.add_node(node)

    # -- time -----------------------------------------------------------------------
    def now(self) -> float:
        """Simulation time, s."""
        return self.suite.sim_time_ns * 1e-9

    def advance(self, seconds: float) -> None:
        """Let ``seconds`` pass: simulated seconds (lock-step) or wall-clock seconds (real time)."""
        if self.lockstep:
            self.suite.advance(seconds)
        else:
            time.sleep(seconds)

    def settle(self) -> None:
        """Let the nodes discover each other and run a few cycles."""
        if self.lockstep:
            self.suite.drain(0.05)
            self.suite.advance(0.02)
        else:
            time.sleep(0.3)

    # -- inputs ---------------------------------------------------------------------
    def _stamp(self) -> int:
        return self.suite.sim_time_ns

    def publish_goal(self, p: Iterable[float], frame_id: str = "world") -> None:
        self.probe.publish_goal(p, self._stamp(), frame_id)
        self._count()

    def publish_twist(self, v: Iterable[float], frame_id: str = "world") -> None:
        self.probe.publish_twist(v, self._stamp(), frame_id)
        self._count()

    def publish_cmd_vel(self, linear: Iterable[float], angular_z: float = 0.0) -> None:
        """A geometry_msgs/Twist on ``/cableloop/cmd_vel``, as teleop_twist_keyboard sends it."""
        from geometry_msgs.msg import Twist
        x, y, z = (*[float(v) for v in linear], 0.0, 0.0)[:3]
        msg = Twist()
        msg.linear.x, msg.linear.y, msg.linear.z, msg.angular.z = x, y, z, float(angular_z)
        self.publish_raw(topics.CMD_VEL.name, msg)

    def publish_path(self, points: Iterable[Iterable[float]], stamps: Iterable[float] | None = None,
                     frame_id: str = "world") -> None:
        """A nav_msgs/Path on ``/cableloop/path``; ``stamps``: arrival times in simulated seconds."""
        from msgs_py.convert import path_msg
        ns = None if stamps is None else [int(round(t * 1e9)) for t in stamps]
        self.publish_raw(topics.PATH.name, path_msg(np.asarray(list(points), float), ns, frame_id, self._stamp()))

    def call(self, service: str, request: Any = None, timeout: float = 5.0) -> Any:
        """Call a service of the suite from the probe (a separate client node); the response.
        In lock-step the suite spins (without advancing simulated time) until it arrives."""
        from msgs_py.services import ALL_SERVICES
        spec = next((s for s in ALL_SERVICES if s.name == service), None)
        if spec is None:
            raise SuiteError(f"unknown service {service!r}; known: {[s.name for s in ALL_SERVICES]}")
        return self.call_raw(spec.srv_class, service, request, timeout)

    def call_raw(self, srv_class: Any, service: str, request: Any = None, timeout: float = 5.0) -> Any:
        """Call any service (e.g. a node's lifecycle ``change_state``) from the probe."""
        clients = self.__dict__.setdefault("_clients", {})
        client = clients.get(service)
        if client is None:
            client = clients[service] = self.probe.create_client(srv_class, service)
        if not client.wait_for_service(timeout_sec=0.0):
            self.suite.wait_until(lambda: client.service_is_ready(), timeout, f"service {service}")
        future = client.call_async(srv_class.Request() if request is None else request)
        self.suite.wait_until(future.done, timeout, f"the answer of {service}")
        return future.result()

    def publish_payload(self, f: Iterable[float]) -> None:
        self.probe.publish_payload(f, self._stamp())
        self._count()

    def publish_disturbance(self, f: Iterable[float]) -> None:
        self.probe.publish_disturbance(f, self._stamp())
        if self.lockstep:
            self.suite.count_driver_input()

    def publish_raw(self, topic: str, msg: Any, counts_as_input: bool = True) -> None:
        """Publish any message (e.g. a malformed goal) on an input topic."""
        self.probe.publish_raw(topic, msg)
        if counts_as_input and self.lockstep:
            if topic == topics.DISTURBANCE_WRENCH.name:
                self.suite.count_driver_input()
            else:
                self.suite.count_input()

    def _count(self) -> None:
        if self.lockstep:
            self.suite.count_input()

    # -- waiting --------------------------------------------------------------------
    def wait_until(self, predicate: Callable[[], bool], timeout: float = 5.0, what: str = "condition") -> None:
        """Advance until ``predicate()``; ``timeout`` in simulated (lock-step) or wall seconds."""
        if self.lockstep:
            end = self.now() + timeout
            while not predicate():
                if self.now() >= end:
                    raise SuiteError(f"{what} did not happen within {timeout:g} s of simulated time")
                self.suite.advance(self.suite["kinematics"].period if "kinematics" in self.suite.nodes else 0.004)
            return
        self.suite.wait_until(predicate, timeout, what)

    def wait_for(self, topic: str, predicate: Callable[[Any], bool] | None = None, timeout: float = 5.0) -> Any:
        """The first message on ``topic`` (from now on) for which ``predicate`` holds."""
        start = self.probe.counts.get(topic, 0)
        found: list[Any] = []

        def check() -> bool:
            msgs = self.probe.messages(topic)
            new = self.probe.counts.get(topic, 0) - start
            for msg in msgs[len(msgs) - min(new, len(msgs)):]:
                if predicate is None or predicate(msg):
                    found.append(msg)
                    return True
            return False
        self.wait_until(check, timeout, f"a message on {topic}")
        return found[0]

    def wait_for_status(self, name: str, level: str | Iterable[str], timeout: float = 5.0) -> tuple[str, str]:
        """Wait until status ``name`` (e.g. ``"cable slack"`` or a full name) has ``level``."""
        full = name if ":" in name else MONITOR_PREFIX + name
        levels = (level,) if isinstance(level, str) else tuple(level)
        self.wait_until(lambda: (self.probe.status(full) or ("", ""))[0] in levels, timeout,
                        f"status {full!r} at {'/'.join(levels)}")
        return self.probe.status(full)

    # -- state ----------------------------------------------------------------------
    def latest(self, topic: str) -> Any:
        msg = self.probe.latest.get(topic)
        if msg is None:
            raise SuiteError(f"no message on {topic} yet")
        return msg

    def status(self, name: str) -> tuple[str, str] | None:
        return self.probe.status(name if ":" in name else MONITOR_PREFIX + name)

    def statuses(self) -> dict[str, tuple[str, str]]:
        return {n: self.probe.status(n) for n in sorted(self.probe.statuses)}

    def ee_position(self) -> np.ndarray:
        return point_array(self.latest(topics.EE_POSITION.name), self.mech.dof, frame_ids=None)

    def target(self) -> np.ndarray:
        return point_array(self.latest(topics.TARGET.name), self.mech.dof, frame_ids=None)

    def setpoints(self):
        return joint_state_arrays(self.latest(topics.SLIDER_SETPOINTS.name), self.mech.actuator_names)

    def measured_tensions(self) -> dict[str, float]:
        arr = joint_state_arrays(self.latest(topics.CABLE_TENSIONS.name), self.mech.cable_names)
        return dict(zip(self.mech.cable_names, arr.effort))

    def estimated_tensions(self) -> dict[str, float]:
        arr = joint_state_arrays(self.latest(topics.TENSION_ESTIMATES.name), self.mech.cable_names)
        return dict(zip(self.mech.cable_names, arr.effort))

    # -- the driver ------------------------------------------------------------------
    def pause_driver(self) -> None:
        """Stop the driver (as if the hardware went away): it is taken out of the executor."""
        drv = self.suite["driver"]
        self.suite.executor.remove_node(drv)
        self._paused = drv

    def resume_driver(self) -> None:
        drv = getattr(self, "_paused", None)
        if drv is not None:
            self.suite.executor.add_node(drv)
            self._paused = None

    def idle(self, wall_seconds: float) -> None:
        """Spin without advancing simulated time (wall-clock checks such as staleness run)."""
        if self.lockstep:
            self.suite.drain(wall_seconds)
        else:
            time.sleep(wall_seconds)


def start_suite(mechanism: str = "planar_symmetric", mode: str = "lockstep", nodes: Iterable[str] | None = None,
                overrides: Mapping[str, Any] | None = None, parameters: Mapping[str, Mapping[str, Any]] | None = None,
                domain_id: int | None = None, **config: Any) -> SuiteHandle:
    """Start a suite and return its handle (call ``handle.suite.stop()`` when done)."""
    cfg = SuiteConfig(nodes=tuple(nodes or ("kinematics", "driver", "monitor")), mechanism=mechanism,
                      overrides=dict(overrides or {}), parameters=dict(parameters or {}), mode=mode,
                      domain_id=domain_id, **config)
    suite = Suite(cfg).start()
    try:
        return SuiteHandle(suite)
    except Exception:
        suite.stop()
        raise
