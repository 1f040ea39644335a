"""Speed of the node suite (issue 4). Prints figures; asserts nothing.

- goal-to-set-point latency in process (p50, p99): a goal published by a client node until the
  first ``/cableloop/slider_setpoints`` computed from it arrives back at that node, split into the
  wait before the goal callback runs (the executor busy with the driver and the cycles) and the
  kinematics node's own time from the goal to the set-point's publication (planning included);
- the driver's achieved real-time factor at 1 kHz physics with every topic published, in
  real-time mode (target: holds 1.0) and in fast mode against the bare ``Simulator`` on the same
  model (target: >= 0.8 of it).
Targets: p99 < 2 ms.
"""
from __future__ import annotations

import os
import time

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from cableloop_ros.probe import Probe  # noqa: E402
from cableloop_ros.suite import Suite, SuiteConfig  # noqa: E402
from cableloop_sim import load_mechanism  # noqa: E402
from cableloop_sim.physics import Simulator  # noqa: E402
from msgs_py import topics  # noqa: E402

MECH = "planar_symmetric"


def latency(n: int = 200, interval: float = 0.03) -> np.ndarray:
    """Per goal of ``n`` sent ``interval`` apart (short: each interrupts a move), in s: the
    end-to-end latency, the wait until the goal callback runs, and the node's own time from
    that callback to the set-point's publication; (n, 3)."""
    suite = Suite(SuiteConfig(mechanism=MECH, mode="realtime", domain_id=95)).start()
    try:
        kin = suite["kinematics"]
        probe = suite.add_node(Probe(context=suite.context, watch=(topics.SLIDER_SETPOINTS,)))
        sent: dict[str, float] = {}
        out: list[tuple[float, float, float]] = []

        def on(topic: str, msg) -> None:
            if "t" in sent and kin.last_goal_cycle_ns is not None and kin.last_goal_timing is not None:
                stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
                if stamp == kin.last_goal_cycle_ns and kin.last_goal_cycle_ns != sent.get("seen"):
                    t_in, t_out = kin.last_goal_timing
                    out.append((time.perf_counter() - sent["t"], t_in - sent["t"], t_out - t_in))
                    sent["seen"] = kin.last_goal_cycle_ns
        probe.listen(on)
        suite.spin_background()
        time.sleep(1.0)
        goals = ([0.02, 0.01], [0.03, -0.01])
        for i in range(n):
            sent["t"] = time.perf_counter()
            probe.publish_goal(goals[i % 2])
            time.sleep(interval)
        return np.array(out)
    finally:
        suite.stop()


def planning() -> tuple[float, float]:
    """Median time (s) of ``plan_move`` for a goal from rest and for one interrupting a move, the
    planner alone (the largest part of the kinematics node's answer to a goal)."""
    from cableloop_sim.reference import ReferenceGenerator
    from cableloop_sim.trajectory import Limits, plan_move
    mech = load_mechanism(MECH)
    limits = Limits(0.2, 1.0, mech.config["min_tension"])
    gen = ReferenceGenerator(mech, limits)
    gen.set_goal([0.1, 0.1], 0.0)
    for k in range(1, 26):
        gen.update(0.004 * k, 0.004)  # 0.1 s into the move
    states = {"rest": (np.zeros(2), np.zeros(2), np.zeros(2)), "moving": (gen.p, gen.v, gen.a)}
    out = []
    for p0, v0, a0 in states.values():
        times = []
        for i in range(300):
            t0 = time.perf_counter()
            plan_move(mech, p0, v0, a0, np.array([0.02, 0.01]) if i % 2 else np.array([0.03, -0.01]), limits)
            times.append(time.perf_counter() - t0)
        out.append(float(np.median(times)))
    return out[0], out[1]


def suite_rtf(mode: str, wall: float) -> float:
    suite = Suite(SuiteConfig(mechanism=MECH, mode=mode, domain_id=96 if mode == "realtime" else 97)).start()
    try:
        suite.spin_background()
        time.sleep(0.5)
        t0, s0 = time.perf_counter(), suite.sim_time_ns
        time.sleep(wall)
        return (suite.sim_time_ns - s0) * 1e-9 / (time.perf_counter() - t0)
    finally:
        suite.stop()


def bare_rtf(seconds: float = 3.0) -> float:
    sim = Simulator(load_mechanism(MECH))
    sim.reset()
    t0 = time.perf_counter()
    steps = int(round(seconds / sim.timestep))
    for _ in range(steps // 1000):
        sim.step(1000)
    return steps * sim.timestep / (time.perf_counter() - t0)


def main() -> None:
    for what, n, interval in (("from rest", 60, 0.6), ("while moving", 200, 0.03)):
        rows = latency(n, interval) * 1e3
        lat, wait, node = rows.T
        q = lambda x: f"p50 {np.percentile(x, 50):.2f} ms, p99 {np.percentile(x, 99):.2f} ms"  # noqa: E731
        print(f"goal-to-set-point latency in process, goals {what} ({len(lat)}): {q(lat)}, max {lat.max():.2f} ms "
              f"(target p99 < 2 ms); of which the wait for the executor {q(wait)}, "
              f"the kinematics node from goal to set-point {q(node)}")
    rest, moving = planning()
    print(f"planning alone (plan_move, median of 300): goal from rest {rest * 1e3:.2f} ms, goal interrupting a move "
          f"{moving * 1e3:.2f} ms")
    rt = suite_rtf("realtime", 8.0)
    print(f"driver, real-time mode, 1 kHz physics, all topics: real-time factor {rt:.3f} (target 1.0)")
    # this host's speed drifts by tens of percent over seconds: pairs measured back to back, median
    pairs = [(suite_rtf("fast", 2.0), bare_rtf(2.0)) for _ in range(5)]
    ratios = sorted(f / b for f, b in pairs)
    fast, bare = (float(np.median([p[i] for p in pairs])) for i in (0, 1))
    print(f"driver, fast mode: {fast:.1f}x real time; bare Simulator on the same model: {bare:.1f}x; "
          f"ratio (median of {len(pairs)} back-to-back pairs) {ratios[len(ratios) // 2]:.2f}, "
          f"range {ratios[0]:.2f}-{ratios[-1]:.2f} (target >= 0.8)")


if __name__ == "__main__":
    main()
