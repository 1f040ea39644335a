"""Issue 9, section 7: a seeded fuzz of every input topic of the suite.

10^4 random messages on each of ``/cableloop/goal``, ``goal_twist``, ``payload_wrench``,
``disturbance_wrench`` and ``slider_setpoints`` (the driver's input): values drawn among plausible
numbers, 0, NaN, +-inf, huge (1e300, the largest double) and denormals; frames right, empty and
wrong; JointStates with names shuffled, missing, duplicated or unknown, arrays of the wrong length
or empty. Then: no node died (each still answers), nothing non-finite was published by a node, no
internal error, and every malformed message got its ERROR status: the count of ERRORs of each
status equals the count of malformed messages an independent oracle (written here from the
contract, not from the nodes' code) finds among those sent.

Run time: the suite runs in lock-step, so each batch of inputs (40 messages of each topic) is
delivered and applied in one cycle before the next batch is published: nothing is lost to a
queue (set-points go in parts of 8, each waited for, as the driver's queue holds 10), the run is
reproducible (seed), and no wall-clock pacing is needed. 250 cycles cover the 5 x 10^4 messages.
"""
from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, TwistStamped, WrenchStamped
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from cableloop_ros.suite import Suite, SuiteConfig
from msgs_py import topics

N_EACH = 10_000
BATCH = 40  # of each topic per cycle: within the input queues (depth 100)
SETPOINT_BATCH = 8  # set-points at once: within the driver's queue (depth 10, one from the kinematics node)
SPECIAL = [0.0, -0.0, math.nan, math.inf, -math.inf, 1e300, -1e300, 1.7976931348623157e308, 5e-324, -1e-310, 1e-30]
FRAMES = ["world", "", "map", "World", "base_link", "w\u00f6rld"]
OUTPUTS = (topics.TARGET, topics.SLIDER_SETPOINTS, topics.TENSION_ESTIMATES, topics.SPRING_ESTIMATES,
           topics.JOINT_STATES, topics.CABLE_TENSIONS, topics.EE_POSITION, topics.MARKERS, topics.DIAGNOSTICS,
           topics.APPLIED_GOAL, topics.APPLIED_TWIST, topics.APPLIED_PAYLOAD, topics.APPLIED_DISTURBANCE)


class Fuzzer:
    """Seeded random messages, and the oracle: is a message malformed by the contract?"""

    def __init__(self, seed: int, mech, limits: dict[str, float]):
        self.rng = np.random.default_rng(seed)
        self.mech, self.dof, self.limits = mech, mech.dof, limits
        self._numbers: list[float] = []
        self._uniform: list[float] = []

    # -- values (drawn in bulk: a numpy call per value would cost more than the nodes) -----
    def uniform(self) -> float:
        if not self._uniform:
            self._uniform = self.rng.uniform(size=4096).tolist()
        return self._uniform.pop()

    def number(self, scale: float) -> float:
        """60 % uniform in [-1, 1] (times ``scale``), 10 % zero, 30 % special values."""
        if not self._numbers:
            n = 4096
            r = self.rng.uniform(size=n)
            out = np.where(r < 0.6, self.rng.uniform(-1.0, 1.0, n), 0.0)
            special = r >= 0.7
            out[special] = np.asarray(SPECIAL)[self.rng.integers(len(SPECIAL), size=int(special.sum()))]
            self._numbers = [(v, bool(k)) for v, k in zip(out.tolist(), special)]
        value, special = self._numbers.pop()
        return value if special else value * scale

    def vector(self, scale: float, planar_z: bool = True) -> list[float]:
        v = [self.number(scale) for _ in range(3)]
        if self.dof == 2 and planar_z and self.uniform() < 0.8:
            v[2] = 0.0  # most planar messages in the plane, so the other fields get exercised
        return v

    def frame(self) -> str:
        r = self.uniform()  # 60 % world, 15 % empty, 25 % wrong
        return FRAMES[0] if r < 0.6 else FRAMES[1] if r < 0.75 else FRAMES[2 + int((r - 0.75) / 0.25 * 4) % 4]

    def stamp(self) -> Time:
        """Mostly 0, else anything an int32 second can hold (stamps are not validated)."""
        if self.uniform() < 0.8:
            return Time()
        return Time(sec=int(self.uniform() * 2**32) - 2**31, nanosec=int(self.uniform() * 1e9) % 10**9)

    # -- messages -----------------------------------------------------------------
    def goal(self) -> PointStamped:
        m = PointStamped()
        m.header.frame_id, m.header.stamp = self.frame(), self.stamp()
        m.point.x, m.point.y, m.point.z = self.vector(0.3)
        return m

    def twist(self) -> TwistStamped:
        m = TwistStamped()
        m.header.frame_id, m.header.stamp = self.frame(), self.stamp()
        m.twist.linear.x, m.twist.linear.y, m.twist.linear.z = self.vector(0.5)
        m.twist.angular.x, m.twist.angular.y, m.twist.angular.z = self.vector(1.0, planar_z=False) \
            if self.uniform() < 0.3 else (0.0, 0.0, 0.0)
        return m

    def wrench(self, scale: float) -> WrenchStamped:
        m = WrenchStamped()
        m.header.frame_id, m.header.stamp = self.frame(), self.stamp()
        m.wrench.force.x, m.wrench.force.y, m.wrench.force.z = self.vector(scale)
        m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z = self.vector(1.0, planar_z=False) \
            if self.uniform() < 0.3 else (0.0, 0.0, 0.0)
        return m

    def setpoint(self) -> JointState:
        names = list(self.mech.actuator_names)
        r = self.uniform()
        if r < 0.1:
            names = names[:-1]  # one missing
        elif r < 0.2:
            names = names + [names[0]]  # a duplicate
        elif r < 0.3:
            names = names + ["not_a_joint"]  # an extra, unknown name (allowed)
        elif r < 0.35:
            names = []
        if self.uniform() < 0.5 and names:
            names = names[1:] + names[:1]  # another order (names are looked up, not positional)
        m = JointState()
        m.header.frame_id, m.header.stamp = "fuzz", self.stamp()  # frame: tells the fuzz's own apart
        m.name = [str(n) for n in names]
        for field in ("position", "velocity", "effort"):
            n = len(names)
            r = self.uniform()
            if r < 0.15:
                n = 0  # empty
            elif r < 0.25:
                n = int(self.uniform() * (len(names) + 3))  # any length
            setattr(m, field, [self.number(0.2) for _ in range(n)])
        return m

    # -- the oracle (the contract, section 3, and the driver's documented limits) ----------
    def frame_ok(self, m) -> bool:
        return m.header.frame_id in ("world", "")

    def planar_ok(self, v) -> bool:
        return self.dof == 3 or v.z == 0.0

    def within(self, v, limit: float = 1e6) -> bool:
        """Positions and velocities beyond 1e6 m (m/s) are malformed (the nodes' INPUT_LIMIT)."""
        return all(abs(c) <= limit for c in (v.x, v.y, v.z)[: self.dof])

    @staticmethod
    def finite(*vs) -> bool:
        return all(math.isfinite(c) for v in vs for c in (v.x, v.y, v.z))

    def malformed(self, kind: str, m) -> bool:
        if kind == "goal":
            return not (self.frame_ok(m) and self.finite(m.point) and self.planar_ok(m.point) and self.within(m.point))
        if kind == "twist":
            return not (self.frame_ok(m) and self.finite(m.twist.linear, m.twist.angular)
                        and self.planar_ok(m.twist.linear) and self.within(m.twist.linear))
        if kind in ("payload", "disturbance"):
            f = m.wrench.force
            ok = self.frame_ok(m) and self.finite(f, m.wrench.torque) and self.planar_ok(f)
            return not (ok and max(abs(f.x), abs(f.y), abs(f.z)) <= self.limits[kind]
                        and math.hypot(f.x, f.y, f.z) <= self.limits[kind])
        names = list(m.name)
        if len(set(names)) != len(names) or not set(self.mech.actuator_names) <= set(names) or len(m.position) == 0:
            return True
        for values in (m.position, m.velocity, m.effort):
            if len(values) and (len(values) != len(names) or not all(math.isfinite(v) for v in values)
                                or max(abs(v) for v in values) > 1e6):
                return True
        return False


class Listener(Node):
    """Checks every message the nodes publish as it arrives (nothing is kept)."""

    def __init__(self, **kwargs):
        super().__init__("fuzz_listener", **kwargs)
        self.counts: Counter[str] = Counter()
        self.bad: list[str] = []
        deep = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        for t in OUTPUTS:
            self.create_subscription(t.msg_class, t.name, lambda msg, name=t.name: self._on(name, msg), deep)

    def _on(self, name: str, msg) -> None:
        if name == topics.SLIDER_SETPOINTS.name and msg.header.frame_id == "fuzz":
            return  # the fuzz's own
        self.counts[name] += 1
        if name == topics.DIAGNOSTICS.name:
            for s in msg.status:
                for kv in s.values:
                    if any(w in kv.value.lower() for w in ("nan", "inf")):
                        self.bad.append(f"{s.name}: {kv.key}={kv.value}")
        elif not finite_message(msg):
            self.bad.append(f"{name}: {msg}")


def finite_message(msg) -> bool:
    if isinstance(msg, float):
        return math.isfinite(msg)
    if isinstance(msg, (list, tuple)) or type(msg).__name__ == "array":
        return all(finite_message(x) for x in msg)
    if hasattr(msg, "get_fields_and_field_types"):
        return all(finite_message(getattr(msg, f)) for f in msg.get_fields_and_field_types())
    return True


STATUS = {"goal": ("kinematics", "goal"), "twist": ("kinematics", "teleop"), "payload": ("kinematics", "payload"),
          "disturbance": ("driver", "disturbance"), "setpoint": ("driver", "setpoint")}
TOPIC = {"goal": topics.GOAL, "twist": topics.GOAL_TWIST, "payload": topics.PAYLOAD_WRENCH,
         "disturbance": topics.DISTURBANCE_WRENCH, "setpoint": topics.SLIDER_SETPOINTS}


@pytest.mark.parametrize("mechanism, seed", [("planar_symmetric", 2026)])
def test_fuzz_every_input_topic(mechanism, seed):
    suite = Suite(SuiteConfig(mechanism=mechanism, mode="lockstep"))
    suite.start()
    try:
        kin, drv, mon = suite["kinematics"], suite["driver"], suite["monitor"]
        fuzz = Fuzzer(seed, suite.mech, {"payload": kin.params["max_payload"], "disturbance": drv.params["max_disturbance"]})
        listener = suite.add_node(Listener(context=suite.context))
        sender = suite.add_node(Node("fuzz_sender", context=suite.context))
        pubs = {k: sender.create_publisher(t.msg_class, t.name, t.qos) for k, t in TOPIC.items()}
        make = {"goal": fuzz.goal, "twist": fuzz.twist, "payload": lambda: fuzz.wrench(50.0),
                "disturbance": lambda: fuzz.wrench(80.0), "setpoint": fuzz.setpoint}
        suite.drain(0.1)
        suite.advance(0.02)
        sent: Counter[str] = Counter()
        malformed: Counter[str] = Counter()
        def send(kind: str, n: int) -> None:
            for _ in range(n):
                msg = make[kind]()
                malformed[kind] += fuzz.malformed(kind, msg)
                pubs[kind].publish(msg)
                sent[kind] += 1
        for _ in range(N_EACH // BATCH):
            for kind in ("goal", "twist", "payload", "disturbance"):
                send(kind, BATCH)
            for _ in range(BATCH // SETPOINT_BATCH):  # the set-point queue is shallower: in parts
                send("setpoint", SETPOINT_BATCH)
                expected = sent["setpoint"] + kin.cycles
                suite.wait_until(lambda: drv.setpoint_messages >= expected, 30.0, "the set-points at the driver")
            suite.count_input(3 * BATCH)
            suite.count_driver_input(BATCH)
            suite.advance(kin.period)
        suite.advance(0.1)
        assert min(sent.values()) >= N_EACH
        assert all(0.2 * N_EACH < malformed[k] < 0.95 * N_EACH for k in TOPIC), malformed  # both kinds, each topic
        # every malformed message got its ERROR, and no valid one did
        nodes = {"kinematics": kin, "driver": drv}
        errors = {k: nodes[node].reported[(status, "ERROR")] for k, (node, status) in STATUS.items()}
        assert errors == dict(malformed), (errors, dict(malformed))
        # nothing non-finite, no bug, every node alive: each still answers
        assert not listener.bad, listener.bad[:5]
        assert not (kin.internal_errors or drv.internal_errors or mon.internal_errors)
        for t in OUTPUTS[:9]:
            assert listener.counts[t.name] > 0, t.name
        pubs["disturbance"].publish(fuzz_clean_wrench())
        suite.count_driver_input()
        cycles, t0 = kin.cycles, suite.sim_time_ns
        suite.advance(0.1)
        assert kin.cycles > cycles and suite.sim_time_ns > t0 and mon.last_state_ns >= t0
    finally:
        suite.stop()


def fuzz_clean_wrench() -> WrenchStamped:
    m = WrenchStamped()
    m.header.frame_id = "world"
    return m
