"""Speed of the lock-step suite (``Suite.advance``, what the pytest fixture and ``--fast`` runs
use): simulated seconds per wall-clock second of a 3-node lock-step suite following a goal,
against the bare ``Simulator`` stepping the same physics in the same run (the ratio is what to
compare between versions: it cancels the host's speed). Prints figures; asserts nothing.

    .venv/bin/python benchmarks/bench_lockstep.py [SECONDS] [REPEATS]
"""
from __future__ import annotations

import os
import sys
import time

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("MUJOCO_GL", "egl")

from cableloop_ros.probe import Probe  # noqa: E402
from cableloop_ros.suite import Suite, SuiteConfig  # noqa: E402
from cableloop_sim import load_mechanism  # noqa: E402
from cableloop_sim.physics import Simulator  # noqa: E402

MECH = "planar_symmetric"


def lockstep_rate(seconds: float) -> float:
    with Suite(SuiteConfig(mechanism=MECH, mode="lockstep")) as suite:
        probe = suite.add_node(Probe(context=suite.context))
        suite.drain(0.1)
        suite.advance(0.1)
        probe.publish_goal([0.05, 0.03], suite.sim_time_ns)
        suite.count_input()
        start = time.perf_counter()
        suite.advance(seconds)
        return seconds / (time.perf_counter() - start)


def bare_rate(seconds: float) -> float:
    mech = load_mechanism(MECH)
    sim = Simulator(mech, timestep=float(mech.config["timestep"]))
    sim.reset(mech.home)
    n = int(round(seconds / sim.timestep))
    start = time.perf_counter()
    for _ in range(n // 4):  # as the driver does: a command, then a publish period of 4 steps
        sim.command(sim.state().actuator_positions)
        sim.step(4)
    return seconds / (time.perf_counter() - start)


def main() -> None:
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 2.0
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    suite = max(lockstep_rate(seconds) for _ in range(repeats))
    bare = max(bare_rate(seconds) for _ in range(repeats))
    print(f"lock-step suite: {suite:.2f} simulated s per wall s (best of {repeats} x {seconds:g} s)")
    print(f"bare Simulator:  {bare:.2f} simulated s per wall s")
    print(f"ratio suite/bare: {suite / bare:.3f}")


if __name__ == "__main__":
    main()
