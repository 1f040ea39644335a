"""Issue 15 targets 1, 2, 3 and 5, each against a baseline measured in the same run. Prints
figures with the load average beside each; asserts nothing.

1. real time: ``cableloop run --no-bag`` (circle) with the driver in its own process and in
   process, unloaded and with one CPU-bound process per core; an independent client (this
   process) times the gaps between consecutive ``/cableloop/slider_setpoints`` (target p99 <
   8 ms, max < 25 ms, rms loaded within 1.5x of unloaded).
2. lock-step: ``cableloop run --fast`` wall time against the bare simulator (target >= 10x real
   time, >= 0.07 of the bare simulator).
3. latency: goal-to-set-point from this independent process to a real-time suite, goals from
   rest and while moving (target p99 < 2 ms).
5. scaling: 1 and 2 for planar_symmetric (4 cables), spatial_symmetric (6), planar_decoupled (14).

    python benchmarks/bench_realtime.py [--quick] [--only 1,2,3,5]
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import threading
import time
from contextlib import contextmanager

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

CABLES = {"planar_symmetric": 4, "spatial_symmetric": 6, "planar_decoupled": 14}


def load() -> str:
    return "load " + " ".join(open("/proc/loadavg").read().split()[:3])


@contextmanager
def hogs(n: int):
    procs = [subprocess.Popen([sys.executable, "-c", "while 1: pass"]) for _ in range(n)]
    try:
        time.sleep(0.5 if n else 0.0)
        yield
    finally:
        for p in procs:
            p.kill()
            p.wait()


class Client:
    """An independent ROS client in this process: arrival times of set-points, and goals."""

    def __init__(self, domain: int):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        from msgs_py import topics
        self.topics = topics
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("bench_client", context=self.ctx)
        self.arrivals: list[tuple[float, int]] = []
        self.applied: list[tuple[float, int]] = []
        T = topics
        self.node.create_subscription(T.SLIDER_SETPOINTS.msg_class, T.SLIDER_SETPOINTS.name, self._on_sp,
                                      T.SLIDER_SETPOINTS.qos, raw=True)
        self.node.create_subscription(T.APPLIED_GOAL.msg_class, T.APPLIED_GOAL.name, self._on_applied,
                                      T.APPLIED_GOAL.qos, raw=True)
        self.pub = self.node.create_publisher(T.GOAL.msg_class, T.GOAL.name, T.GOAL.qos)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self._stop = False
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _on_sp(self, data: bytes) -> None:
        from msgs_py.wire import stamp_ns_of
        self.arrivals.append((time.perf_counter(), stamp_ns_of(data)))

    def _on_applied(self, data: bytes) -> None:
        from msgs_py.wire import stamp_ns_of
        self.applied.append((time.perf_counter(), stamp_ns_of(data)))

    def _spin(self) -> None:
        while not self._stop:
            self.executor.spin_once(timeout_sec=0.01)

    def goal(self, p) -> None:
        from msgs_py.convert import point_stamped
        self.pub.publish(point_stamped(p, "world", 0))

    def close(self) -> None:
        import rclpy
        self._stop = True
        self.thread.join(2.0)
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def run_cli(args: list[str], domain: int, timeout: float = 300.0) -> tuple[str, float]:
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "cableloop_ros.cli", "run", "--no-bag", "--domain-id", str(domain),
                          *args], capture_output=True, text=True, timeout=timeout)
    if out.returncode not in (0, 3):
        raise RuntimeError(out.stdout[-2000:] + out.stderr[-2000:])
    return out.stdout, time.perf_counter() - t0


def summary_figures(text: str) -> tuple[float, float, int]:
    rms, mx = (float(x) for x in re.search(r"rms ([0-9.]+) mm, max ([0-9.]+) mm", text).groups())
    slack = re.search(r"slack events\s+(\d+)", text)
    return rms, mx, int(slack.group(1)) if slack else 0


def gaps(arrivals: list[tuple[float, int]]) -> np.ndarray:
    """Wall gaps (ms) between consecutive set-points on the cycle grid (extra answers to goals
    at the same stamp excluded), from the second second on (start-up excluded)."""
    t = np.array([a for a, s in arrivals])
    if len(t) < 10:
        return np.array([np.inf])
    t = t[(t - t[0]) > 1.0]
    return np.diff(t) * 1e3


def target1(mech: str, layouts=("driver-process", "in-process"), loads=(0, 2), duration: float = 12.0) -> None:
    base = None
    for layout in layouts:
        for n in loads:
            domain = 200 + (os.getpid() % 30)
            with hogs(n):
                client = Client(domain)
                try:
                    text, _ = run_cli(["--mechanism", mech, "--duration", str(duration), "--layout", layout], domain)
                    where = load()
                finally:
                    client.close()
            rms, mx, slack = summary_figures(text)
            g = gaps(client.arrivals)
            if base is None:
                base = max(rms, 1e-9)
            print(f"  T1 {mech:18s} {layout:15s} hogs {n}: rms {rms:6.2f} mm (x{rms / base:4.2f} of the first row), "
                  f"max {mx:6.2f} mm, slack events {slack:4d}; set-point gaps p99 {np.percentile(g, 99):6.2f} ms, "
                  f"max {g.max():7.2f} ms (targets p99 < 8, max < 25)  [{where}]", flush=True)


def bare_rtf(mech: str, seconds: float = 3.0) -> float:
    from cableloop_sim import load_mechanism
    from cableloop_sim.physics import Simulator
    sim = Simulator(load_mechanism(mech))
    sim.reset()
    steps = int(round(seconds / sim.timestep))
    t0 = time.perf_counter()
    for _ in range(steps // 100):
        sim.step(100)
    return steps * sim.timestep / (time.perf_counter() - t0)


def target2(mech: str, duration: float = 6.0) -> None:
    domain = 200 + (os.getpid() % 30)
    bare0 = bare_rtf(mech)
    short, w_short = run_cli(["--fast", "--mechanism", mech, "--duration", "1", "--goals", "circle"], domain)
    text, wall = run_cli(["--fast", "--mechanism", mech, "--duration", str(1 + duration), "--goals", "circle"], domain)
    bare = 0.5 * (bare0 + bare_rtf(mech))
    rtf = duration / max(wall - w_short, 1e-9)  # start-up cancels
    print(f"  T2 {mech:18s} lock-step {rtf:6.2f}x real time (target >= 10); bare simulator {bare:7.1f}x; ratio "
          f"{rtf / bare:.3f} (target >= 0.07)  [{load()}]", flush=True)


def target3(mech: str = "planar_symmetric") -> None:
    domain = 200 + (os.getpid() % 30)
    env = {**os.environ}
    suite = subprocess.Popen([sys.executable, "-m", "cableloop_ros.cli", "run", "--no-bag", "--goals", "none",
                              "--duration", "120", "--domain-id", str(domain)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=env)
    client = Client(domain)
    try:
        suite.stdout.readline()
        deadline = time.monotonic() + 30
        while not client.arrivals and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(2.0)
        goals = ([0.02, 0.01], [0.03, -0.01])
        for what, n, interval in (("from rest", 40, 0.7), ("while moving", 150, 0.03)):
            lat = []
            for i in range(n):
                seen = len(client.arrivals)
                applied = len(client.applied)
                t0 = time.perf_counter()
                client.goal(goals[i % 2])
                end = time.monotonic() + 1.0
                while len(client.applied) <= applied and time.monotonic() < end:
                    time.sleep(0.0002)
                if len(client.applied) <= applied:
                    continue
                stamp = client.applied[applied][1]
                hit = None
                while hit is None and time.monotonic() < end:
                    hit = next((a for a, s in client.arrivals[seen:] if s >= stamp), None)
                    time.sleep(0.0002)
                if hit is not None:
                    lat.append((hit - t0) * 1e3)
                time.sleep(interval)
            lat = np.array(lat)
            print(f"  T3 goal-to-set-point {what:13s} ({len(lat)}): p50 {np.percentile(lat, 50):.2f} ms, p99 "
                  f"{np.percentile(lat, 99):.2f} ms, max {lat.max():.2f} ms (target p99 < 2)  [{load()}]", flush=True)
    finally:
        client.close()
        suite.terminate()
        suite.communicate(timeout=60)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", default="1,2,3,5")
    ap.add_argument("--quick", action="store_true", help="shorter runs")
    args = ap.parse_args()
    only = set(args.only.split(","))
    duration = 8.0 if args.quick else 12.0
    if "1" in only:
        print("target 1: real time (this process is the independent client)")
        target1("planar_symmetric", duration=duration)
    if "2" in only:
        print("target 2: lock-step")
        target2("planar_symmetric")
    if "3" in only:
        print("target 3: latency (this process is the independent client; driver in real time)")
        target3()
    if "5" in only:
        print("target 5: scaling with the number of cables " + ", ".join(f"{m} {c}" for m, c in CABLES.items()))
        for mech in CABLES:
            if mech != "planar_symmetric" or "1" not in only:
                target1(mech, layouts=("driver-process",), loads=(0,), duration=duration)
            if mech != "planar_symmetric" or "2" not in only:
                target2(mech)


if __name__ == "__main__":
    main()
