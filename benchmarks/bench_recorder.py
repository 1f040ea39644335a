"""Recorder: nothing lost at 10x the suite's rates, nor at 1x beside CPU hogs; writer throughput.

Every figure is printed against a baseline measured in the same run (no pass/fail):

1. **Writer throughput**: BagWriter fed as fast as possible with 10 s of the 10x mix, against
   the bare ``mcap`` package's Writer on the same messages (same chunk size, zstd).
   Target (issue 15, 4): ratio BagWriter / bare mcap >= 0.7.
2. **BagWriter fed in real time** at 1x and 10x: offered, written, dropped, close time.
3. **Across processes**, as the suite runs it: a publisher process (the suite's nodes) publishes
   the mix, tick by tick, through the middleware; the recorder runs in its own process
   (``RecorderProcess``, exactly as ``cableloop run`` starts it). Published vs recorded per
   topic: the baseline is what was published. Cases: 1x, 10x, and 1x with one CPU-bound
   process per core competing (``os.cpu_count()``), with the middleware set up as the suite
   sets it up (``cableloop_ros/bag/fastdds_profile.xml``); the 10x case also with Fast DDS's
   default profile, for comparison. Target: 0 lost in every case with the suite's set-up.

Run: ``.venv/bin/python benchmarks/bench_recorder.py`` (about 1.5 min on 2 cores).
"""
from __future__ import annotations

import json
import multiprocessing as mp
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

from mcap.writer import CompressionType, Writer

from cableloop_ros.bag import BagWriter, bag_info
from msgs_py import convert as C
from msgs_py import diagnostics as D
from msgs_py import markers as M
from msgs_py import topics as T
from msgs_py.cdr import serialize
from msgs_py.schemas import schema

DURATION = 3.0  # seconds of each paced run
CABLES, SLIDERS, SPRINGS = ["a1", "b1", "a2", "b2"], ["slider1", "slider2"], ["spring1", "spring2"]


def suite_mix() -> list[tuple[str, float, object]]:
    """(topic, rate in Hz, message) of the suite on a planar mechanism with 4 cables."""
    joints = SLIDERS + SPRINGS + ["ee_x", "ee_y"]
    pulleys = [[0.2, -0.2], [-0.2, -0.2], [-0.2, 0.2], [0.2, 0.2]]
    segments = [[p, [0.01, 0.02]] for p in pulleys]
    return [
        (T.TARGET.name, 250, C.point_stamped([0.01, 0.02], stamp=123)),
        (T.SLIDER_SETPOINTS.name, 250, C.joint_state(SLIDERS, [0.1, 0.2], [0.0, 0.1],
                                                     [5.0, 6.0], stamp=123)),
        (T.TENSION_ESTIMATES.name, 250, C.joint_state(CABLES, [0.28] * 4, effort=[50.0] * 4)),
        (T.SPRING_ESTIMATES.name, 250, C.joint_state(SPRINGS, [0.001] * 2, effort=[3.0] * 2)),
        (T.JOINT_STATES.name, 1000, C.joint_state(joints, [0.1] * 6, [0.0] * 6)),
        (T.CABLE_TENSIONS.name, 1000, C.joint_state(CABLES, [0.28] * 4, effort=[49.0] * 4)),
        (T.EE_POSITION.name, 1000, C.point_stamped([0.01, 0.02], stamp=123)),
        (T.CLOCK.name, 1000, T.CLOCK.msg_class(clock=C.time_msg(123))),
        (T.DIAGNOSTICS.name, 10, D.diagnostic_array([D.diagnostic_status(
            T.monitor_status_name(s), "OK", "fine", {"value": 1.0}) for s in T.MONITOR_STATUSES])),
        (T.MARKERS.name, 30, M.marker_array(M.pulley_markers(pulleys) + [
            M.cable_marker(segments, [50.0] * 4, 1.0, 20.0)])),
    ]


def schedule(mix, scale: float, duration: float) -> list[tuple[float, str, bytes]]:
    """Every message of ``duration`` seconds at ``scale`` times the rates, in time order."""
    events = []
    for topic, rate, message in mix:
        data, n = serialize(message), round(duration * rate * scale)
        events += [(k / (rate * scale), topic, data) for k in range(n)]
    return sorted(events, key=lambda e: e[0])


# --- 1. and 2.: the writer alone ----------------------------------------------------------------

def _bare(events, path: Path) -> float:
    """Seconds the mcap package's Writer takes for ``events`` (the baseline)."""
    start = time.perf_counter()
    with open(path, "wb") as f:
        bare = Writer(f, chunk_size=1 << 20, compression=CompressionType.ZSTD)
        bare.start("ros2", "bench")
        channels = {}
        for topic in dict.fromkeys(t for _, t, _ in events):
            s = schema(T.topic(topic).type)
            channels[topic] = bare.register_channel(
                topic, "cdr", bare.register_schema(s.name, s.encoding, s.data))
        for k, (_, topic, data) in enumerate(events):
            bare.add_message(channels[topic], k, data, k)
        bare.finish()
    return time.perf_counter() - start


def _ours(events, directory: Path, label: str) -> float:
    """Seconds BagWriter takes for ``events``, its close (every byte on disk) included."""
    start = time.perf_counter()
    writer = BagWriter(directory, label, queue_size=len(events) + 1)
    for k, (_, topic, data) in enumerate(events):
        writer.write(topic, data, k, k)
    stats = writer.close()
    assert stats.dropped == 0 and stats.message_count == len(events)
    return time.perf_counter() - start


def sustained(events, directory: Path, pairs: int = 3) -> float:
    """Back-to-back pairs in alternating order (the machine's load changes between runs);
    the median of the pairs' ratios."""
    payload = sum(len(d) for _, _, d in events) / 1e6
    n = len(events)
    ratios, bare_times, our_times = [], [], []
    for k in range(pairs):
        if k % 2:
            ours = _ours(events, directory, f"sustained{k}")
            theirs = _bare(events, directory / f"bare{k}.mcap")
        else:
            theirs = _bare(events, directory / f"bare{k}.mcap")
            ours = _ours(events, directory, f"sustained{k}")
        ratios.append(theirs / ours)
        bare_times.append(theirs)
        our_times.append(ours)
    theirs, ours = statistics.median(bare_times), statistics.median(our_times)
    ratio = statistics.median(ratios)
    print(f"  bare mcap Writer (baseline) {n / theirs:9.0f} msg/s  {payload / theirs:6.2f} MB/s")
    print(f"  BagWriter                   {n / ours:9.0f} msg/s  {payload / ours:6.2f} MB/s")
    print(f"  ratio BagWriter / bare mcap: {ratio:.2f} (median of {pairs} back-to-back pairs: "
          f"{', '.join(f'{r:.2f}' for r in ratios)})   (target >= 0.7)")
    return ratio


def paced(events, directory: Path, label: str) -> None:
    writer = BagWriter(directory, label)
    start = time.perf_counter()
    for offset, topic, data in events:
        while time.perf_counter() - start < offset:  # busy-wait: sleep() is too coarse at 10 kHz+
            pass
        now = time.time_ns()
        writer.write(topic, data, now, now)
    fed = time.perf_counter()
    stats = writer.close()
    closed = time.perf_counter()
    print(f"  {label:<10} offered {len(events) / (fed - start):8.0f} msg/s   written "
          f"{stats.message_count:7d} of {len(events):7d}   dropped {stats.dropped:5d}   "
          f"close {1e3 * (closed - fed):6.1f} ms")


# --- 3.: across processes -----------------------------------------------------------------------

PUBLISHER = textwrap.dedent("""
    # The suite's side: one process publishing the mix tick by tick (the driver publishes its
    # topics in bursts at each tick), pre-serialized (raw) so that the publisher itself keeps up.
    import json, os, sys, time
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    from cableloop_ros.bag.transport import use_fastdds_profile
    use_fastdds_profile()  # as Suite.start does (unless CABLELOOP_FASTDDS_PROFILE=0)
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    sys.path.insert(0, os.path.dirname(sys.argv[1]))
    from bench_recorder import schedule, suite_mix
    from msgs_py import topics as T

    scale, duration, domain, wanted = float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
    context = Context()
    rclpy.init(args=[], context=context, domain_id=domain)
    node = Node("bench_suite", context=context)
    mix = suite_mix()
    pubs = {t: node.create_publisher(T.topic(t).msg_class, t, T.topic(t).qos) for t, _, _ in mix}
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and not all(
            any(i.node_name == wanted for i in node.get_subscriptions_info_by_topic(t))
            and p.get_subscription_count() for t, p in pubs.items()):
        time.sleep(0.01)
    time.sleep(0.2)
    events = schedule(mix, scale, duration)
    sent = {t: 0 for t in pubs}
    tick = 0.001
    start = time.perf_counter()
    i, n = 0, len(events)
    while i < n:
        now = time.perf_counter() - start
        while i < n and events[i][0] <= now:
            _, topic, data = events[i]
            pubs[topic].publish(data)
            sent[topic] += 1
            i += 1
        pause = tick - ((time.perf_counter() - start) % tick)
        time.sleep(pause)
    elapsed = time.perf_counter() - start
    for p in pubs.values():
        p.wait_for_all_acked(rclpy.duration.Duration(seconds=5))
    print(json.dumps({"sent": sent, "seconds": elapsed}), flush=True)
    node.destroy_node()
    rclpy.shutdown(context=context)
""")


def _cpu_seconds(pid: int | None) -> float:
    """User + system CPU time of a process (Linux /proc; 0 elsewhere)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return 0.0


def _hog(stop) -> None:
    x = 0
    while not stop.is_set():
        for _ in range(100_000):
            x = (x * 1103515245 + 12345) & 0x7FFFFFFF


def across_processes(scale: float, directory: Path, label: str, hogs: int = 0,
                     profile: bool = True) -> dict:
    from cableloop_ros.recorder_process import RecorderProcess
    from cableloop_ros.suite import DomainLease

    saved = {k: os.environ.pop(k, None) for k in ("CABLELOOP_FASTDDS_PROFILE",
                                                   "FASTRTPS_DEFAULT_PROFILES_FILE")}
    if not profile:
        os.environ["CABLELOOP_FASTDDS_PROFILE"] = "0"  # inherited by both processes
    lease = DomainLease()
    stop = mp.Event()
    hog_procs = [mp.Process(target=_hog, args=(stop,), daemon=True) for _ in range(hogs)]
    try:
        recorder = RecorderProcess(lease.domain_id, directory, label).start()
        for proc in hog_procs:
            proc.start()
        cpu_before = _cpu_seconds(recorder.pid)
        child = subprocess.run([sys.executable, "-c", PUBLISHER, __file__, str(scale),
                                str(DURATION), str(lease.domain_id), "cableloop_recorder"],
                               capture_output=True, text=True, timeout=120)
        if child.returncode:
            raise RuntimeError(child.stderr[-2000:])
        report = json.loads(child.stdout.strip().splitlines()[-1])
        cpu = _cpu_seconds(recorder.pid) - cpu_before  # the recording, before the idle wait
        stats = recorder.stop(idle=1.0)
    finally:
        stop.set()
        for proc in hog_procs:
            proc.join(5)
        lease.release()
        for key, value in saved.items():
            os.environ.pop(key, None)
            if value is not None:
                os.environ[key] = value
    sent = report["sent"]
    recorded = stats["topic_counts"] if stats else {}
    published = sum(sent.values())
    got = sum(min(recorded.get(t, 0), n) for t, n in sent.items())
    lost = {t: n - recorded.get(t, 0) for t, n in sent.items() if recorded.get(t, 0) < n}
    info = bag_info(directory / label)  # the bag as written: the count a reader finds
    print(f"  {label:<16} published {published:7d} ({published / report['seconds']:7.0f} msg/s)"
          f"   recorded {got:7d}   in the bag {info.message_count:7d}   lost "
          f"{published - got:5d} ({100.0 * (published - got) / published:.2f} %)   "
          f"ratio {got / published:.4f}   writer dropped {stats['dropped'] if stats else '?'}"
          f"   recorder CPU {1e6 * cpu / max(1, got):.0f} us/msg"
          + (f"   lost per topic {lost}" if lost else ""))
    return {"published": published, "recorded": got}


def main() -> None:
    mix = suite_mix()
    base = sum(rate for _, rate, _ in mix)
    work = Path(tempfile.mkdtemp(prefix="bench_recorder_"))
    cores = os.cpu_count() or 1
    try:
        print(f"suite mix: {len(mix)} topics, {base} msg/s at 1x, {10 * base} at 10x; "
              f"{cores} cores")
        print("1. BagWriter sustained vs bare mcap (5 s of the 10x mix, unpaced)")
        sustained(schedule(mix, 10, 5.0), work)
        print("2. BagWriter fed in real time")
        for scale in (1, 10):
            paced(schedule(mix, scale, DURATION), work, f"{scale}x_rates")
        print("3. Across processes: suite-like publisher process -> recorder process "
              "(baseline: what was published)")
        across_processes(10, work, "ros_10x_dds_default", profile=False)
        across_processes(1, work, "ros_1x")
        across_processes(10, work, "ros_10x")
        across_processes(1, work, f"ros_1x_{cores}hogs", hogs=cores)
        across_processes(10, work, f"ros_10x_{cores}hogs", hogs=cores)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
