"""Soak: ``cableloop run --fast`` for 30 simulated minutes with goals and disturbances.

The inputs are a bag written here holding the record of applied inputs (``--goals BAG``): a goal
every 2 s round a circle inside the workspace, and every 10 s a 1 s push of 10 N in a new
direction. While the run goes, this script follows its ``/clock`` and prints, once per simulated
minute, the resident memory (RSS) and CPU time of each process (the suite, the recorder) and the
size of the bag. At the end it checks:

* RSS growth after the first minute (the baseline: start-up allocations are done by then) under
  5 % for each process, as a ratio against that baseline;
* zero lost messages: every kinematics cycle's set-point, target and estimate, every driver
  state, and every applied input is in the bag (counts and the 4 ms grid of stamps), and the
  recorder dropped nothing;
* the run's exit code and its summary.

    .venv/bin/python benchmarks/bench_soak.py [--minutes 30] [--keep DIR]

Exit code 0 if every check passes, 1 otherwise.
"""
from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from cableloop_ros.bag import BagWriter
from cableloop_ros.bag.info import bag_info
from cableloop_ros.bag.reader import iter_messages
from cableloop_ros.suite import DomainLease
from msgs_py import topics as T
from msgs_py.convert import point_stamped, wrench_stamped

PERIOD_NS = 4_000_000  # the suite's cycle (250 Hz)
PAGE = os.sysconf("SC_PAGE_SIZE")
TICK = os.sysconf("SC_CLK_TCK")


def write_inputs(directory: Path, seconds: float) -> tuple[Path, int, int]:
    """The soak's inputs as a bag of applied inputs; returns (bag, goals, disturbances)."""
    writer = BagWriter(directory, "soak_inputs")
    grid = lambda t: int(round(t * 1e9 / PERIOD_NS)) * PERIOD_NS  # noqa: E731 - on the cycle grid
    goals = pushes = 0
    rng = np.random.default_rng(30)
    t = 0.5
    while t < seconds:
        k = goals % 12
        p = [0.08 * math.cos(2 * math.pi * k / 12), 0.08 * math.sin(2 * math.pi * k / 12)]
        writer.write_message(T.APPLIED_GOAL.name, point_stamped(p, "world", grid(t)), grid(t))
        goals += 1
        t += 2.0
    t = 5.0
    while t + 1.0 < seconds:
        angle = rng.uniform(0, 2 * math.pi)
        for when, f in ((t, [10 * math.cos(angle), 10 * math.sin(angle)]), (t + 1.0, [0.0, 0.0])):
            writer.write_message(T.APPLIED_DISTURBANCE.name, wrench_stamped(f, "world", grid(when)), grid(when) + 1)
            pushes += 1
        t += 10.0
    writer.close()
    return writer.path, goals, pushes


class ProcessStats:
    """RSS (MB) and CPU seconds (user + system) of one process, from /proc."""

    def __init__(self, pid: int):
        self.pid = pid

    def rss_mb(self) -> float:
        with open(f"/proc/{self.pid}/statm") as f:
            return int(f.read().split()[1]) * PAGE / 2**20

    def cpu_s(self) -> float:
        with open(f"/proc/{self.pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / TICK


def recorder_pid(parent: int, timeout: float = 60.0) -> int | None:
    """The recorder: the child of ``parent`` started by multiprocessing (not its resource tracker)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for entry in os.listdir("/proc"):
            if not entry.isdigit():
                continue
            try:
                with open(f"/proc/{entry}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
                with open(f"/proc/{entry}/cmdline", "rb") as f:
                    cmd = f.read().replace(b"\0", b" ").decode(errors="replace")
            except OSError:
                continue
            if ppid == parent and "multiprocessing" in cmd and "resource_tracker" not in cmd:
                return int(entry)
        time.sleep(0.2)
    return None


class ClockWatcher:
    """The simulation time of the run, from its /clock (own context, own thread)."""

    def __init__(self, domain_id: int):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("soak_clock_watcher", context=self.context)
        self.sim_s = 0.0
        self.node.create_subscription(T.CLOCK.msg_class, T.CLOCK.name, self._on, T.CLOCK.qos)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _on(self, msg) -> None:
        self.sim_s = max(self.sim_s, msg.clock.sec + msg.clock.nanosec * 1e-9)

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.1)

    def close(self) -> None:
        import rclpy
        self._stop.set()
        self.thread.join(2.0)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def bag_bytes(path: Path) -> int:
    return sum(f.stat().st_size for f in path.glob("*") if f.is_file()) if path.is_dir() else 0


def grid_gaps(bag: Path, topic: str) -> tuple[int, int, int]:
    """(messages, distinct stamps, missing grid stamps between the first and the last)."""
    from rclpy.serialization import deserialize_message
    cls = T.topic(topic).msg_class
    stamps = []
    for m in iter_messages(bag, topics=[topic]):
        h = deserialize_message(m.data, cls).header.stamp
        stamps.append(h.sec * 1_000_000_000 + h.nanosec)
    s = np.unique(np.asarray(stamps, dtype=np.int64))
    expected = (s[-1] - s[0]) // PERIOD_NS + 1 if len(s) else 0
    return len(stamps), len(s), int(expected - len(s))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--keep", help="keep the bags in this directory")
    args = ap.parse_args()
    seconds = 60.0 * args.minutes
    work = Path(args.keep or tempfile.mkdtemp(prefix="cableloop-soak-"))
    work.mkdir(parents=True, exist_ok=True)
    lease = DomainLease()
    failures: list[str] = []
    try:
        inputs, n_goals, n_pushes = write_inputs(work, seconds)
        cmd = [sys.executable, "-m", "cableloop_ros.cli", "run", "--goals", str(inputs), "--fast", "--duration",
               f"{seconds:g}", "--bag", str(work), "--run-id", "soak", "--domain-id", str(lease.domain_id)]
        print(f"soak: {args.minutes:g} simulated minutes, {n_goals} goals, {n_pushes} disturbance changes; "
              f"domain {lease.domain_id}; bags in {work}", flush=True)
        watcher = ClockWatcher(lease.domain_id)
        out_path = work / "run.out"
        with open(out_path, "w") as out:
            proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, cwd=work)
            run = ProcessStats(proc.pid)
            rec_pid = recorder_pid(proc.pid)
            rec = ProcessStats(rec_pid) if rec_pid else None
            bag = work / "soak"
            print(f"{'sim min':>7} {'wall s':>7} {'RSS run MB':>10} {'RSS rec MB':>10} {'CPU run s':>9} "
                  f"{'CPU rec s':>9} {'bag MB':>8}", flush=True)
            rows = []
            wall0, minute = time.monotonic(), 1
            last_cpu = (run.cpu_s(), rec.cpu_s() if rec else 0.0)
            while proc.poll() is None:
                time.sleep(0.5)
                if watcher.sim_s >= 60.0 * minute and proc.poll() is None:
                    try:
                        cpu = (run.cpu_s(), rec.cpu_s() if rec else 0.0)
                        row = (minute, time.monotonic() - wall0, run.rss_mb(), rec.rss_mb() if rec else float("nan"),
                               cpu[0] - last_cpu[0], cpu[1] - last_cpu[1], bag_bytes(bag) / 2**20)
                    except OSError:
                        break
                    last_cpu = cpu
                    rows.append(row)
                    print(f"{row[0]:>7d} {row[1]:>7.0f} {row[2]:>10.1f} {row[3]:>10.1f} {row[4]:>9.1f} "
                          f"{row[5]:>9.1f} {row[6]:>8.1f}", flush=True)
                    minute += 1
            code = proc.wait()
        watcher.close()
        text = out_path.read_text()
        print(text[text.find("duration (sim)"):].rstrip())
        if code != 0:
            failures.append(f"cableloop run exited {code}")
        # memory: growth after the first minute, per process, as a ratio against minute 1
        if len(rows) >= 2:
            for col, name in ((2, "suite"), (3, "recorder")):
                base = rows[0][col]
                peak = max(r[col] for r in rows[1:])
                growth = (peak - base) / base
                print(f"RSS {name:<8} minute 1: {base:.1f} MB, peak after: {peak:.1f} MB, growth {growth * 100:+.2f} % "
                      f"(limit +5 %), last/first {rows[-1][col] / base:.3f}")
                if not growth < 0.05:
                    failures.append(f"{name} RSS grew {growth * 100:.1f} % after the first minute")
            cpu = [r[4] for r in rows]
            print(f"CPU suite per simulated minute: first {cpu[0]:.1f} s, median {np.median(cpu):.1f} s, "
                  f"last {cpu[-1]:.1f} s (last/first {cpu[-1] / cpu[0]:.2f})")
        else:
            failures.append("fewer than two minutes sampled")
        # lost messages
        info = bag_info(bag)
        counts = {t.name: t.message_count for t in info.topics}
        print(f"bag: {info.message_count} messages, {bag_bytes(bag) / 2**20:.1f} MB, closed: {not info.cut_short}")
        if info.cut_short:
            failures.append(f"bag cut short: {info.problems}")
        cycles = None
        for topic in (T.SLIDER_SETPOINTS.name, T.TARGET.name, T.JOINT_STATES.name, T.CABLE_TENSIONS.name,
                      T.EE_POSITION.name):
            n, distinct, missing = grid_gaps(bag, topic)
            print(f"  {topic:<32} {n:>8} messages, {distinct:>8} stamps, {missing} missing on the 4 ms grid")
            if missing or n != distinct and topic != T.SLIDER_SETPOINTS.name:
                failures.append(f"{topic}: {missing} grid stamps missing, {n - distinct} repeated")
            cycles = cycles or distinct
        for topic, sent in ((T.APPLIED_GOAL.name, n_goals), (T.APPLIED_DISTURBANCE.name, n_pushes)):
            got = counts.get(topic, 0)
            print(f"  {topic:<32} {got:>8} of {sent} inputs applied and recorded")
            if got != sent:
                failures.append(f"{topic}: {got} recorded of {sent}")
        for topic in (T.TENSION_ESTIMATES.name, T.SPRING_ESTIMATES.name):
            if counts.get(topic) != counts.get(T.TARGET.name):
                failures.append(f"{topic}: {counts.get(topic)} messages, {counts.get(T.TARGET.name)} cycles")
    finally:
        lease.release()
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    for f in failures:
        print(f"FAIL: {f}")
    print("soak: PASS" if not failures else "soak: FAIL")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
