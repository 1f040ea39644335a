"""Recorder throughput at the suite's rates and at ten times those rates.

Three measurements, printed (no pass/fail):
1. BagWriter fed in real time with the suite's message mix (kinematics 4 topics at 250 Hz,
   driver 4 topics at 1 kHz incl. /clock, diagnostics 10 Hz, markers 30 Hz), then 10x: messages
   offered, written, dropped, and how long close() took after the last message.
2. BagWriter fed as fast as possible (sustained throughput) against the bare mcap Writer on the
   same messages (same chunk size and zstd): messages/s, MB/s and the ratio.
3. The Recorder node end to end: a publisher process publishes the same mix through the
   middleware, the Recorder in this process records; published vs recorded per second.

Targets (contract of the recorder): no drops at the suite's rates, >= 20 000 messages/s
sustained by the writer.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

from mcap.writer import CompressionType, Writer

from cableloop_ros.bag import BagWriter
from msgs_py import convert as C
from msgs_py import diagnostics as D
from msgs_py import markers as M
from msgs_py import topics as T
from msgs_py.cdr import serialize
from msgs_py.schemas import schema

DURATION = 3.0  # seconds of each paced run
DOMAIN_ID = 75  # inside the msgs/bag range 60..79, unused by the tests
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
        data, period = serialize(message), 1.0 / (rate * scale)
        events += [(k * period, topic, data) for k in range(int(duration / period))]
    return sorted(events, key=lambda e: e[0])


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
    size = stats.bytes_written / 1e6
    print(f"  {label:<14} offered {len(events) / (fed - start):9.0f} msg/s "
          f"({size / (fed - start):5.2f} MB/s in file)   written {stats.message_count:7d}   "
          f"dropped {stats.dropped:5d}   close {1e3 * (closed - fed):6.1f} ms")


def sustained(events, directory: Path) -> None:
    payload = sum(len(d) for _, _, d in events) / 1e6
    writer = BagWriter(directory, "sustained", queue_size=len(events) + 1)
    start = time.perf_counter()
    for k, (_, topic, data) in enumerate(events):
        writer.write(topic, data, k, k)
    stats = writer.close()
    ours = time.perf_counter() - start
    assert stats.dropped == 0

    start = time.perf_counter()
    with open(directory / "bare.mcap", "wb") as f:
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
    theirs = time.perf_counter() - start
    n = len(events)
    print(f"  BagWriter      {n / ours:9.0f} msg/s  {payload / ours:6.2f} MB/s (CDR payload)")
    print(f"  bare mcap      {n / theirs:9.0f} msg/s  {payload / theirs:6.2f} MB/s")
    print(f"  ratio BagWriter / bare mcap: {theirs / ours:.2f}")


PUBLISHER = textwrap.dedent("""
    import json, os, sys, time
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    sys.path.insert(0, os.path.dirname(sys.argv[1]))
    from bench_recorder import suite_mix
    from msgs_py import topics as T

    scale, duration = float(sys.argv[2]), float(sys.argv[3])
    context = Context()
    rclpy.init(context=context, domain_id=int(sys.argv[4]))
    node = Node("bench_publisher", context=context)
    mix = suite_mix()
    pubs = {t: node.create_publisher(T.topic(t).msg_class, t, T.topic(t).qos) for t, _, _ in mix}
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and not all(p.get_subscription_count()
                                                  for p in pubs.values()):
        time.sleep(0.01)
    events = sorted(((k / (rate * scale), t, m) for t, rate, m in mix
                     for k in range(int(duration * rate * scale))), key=lambda e: e[0])
    start = time.perf_counter()
    for offset, topic, message in events:
        while time.perf_counter() - start < offset:
            pass
        pubs[topic].publish(message)
    elapsed = time.perf_counter() - start
    print(json.dumps({"published": len(events), "seconds": elapsed}), flush=True)
    time.sleep(1.0)
    rclpy.shutdown(context=context)
""")


def end_to_end(scale: float, directory: Path, label: str) -> None:
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    from cableloop_ros.bag.recorder import Recorder

    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    context = Context()
    rclpy.init(context=context, domain_id=DOMAIN_ID)
    try:
        recorder = Recorder(directory, label, context=context,
                            topics=[T.topic(t) for t, _, _ in suite_mix()])
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(recorder)
        with subprocess.Popen([sys.executable, "-c", PUBLISHER, __file__, str(scale),
                               str(DURATION), str(DOMAIN_ID)], stdout=subprocess.PIPE,
                              text=True) as child:
            while child.poll() is None:
                executor.spin_once(timeout_sec=0.01)
            report = json.loads(child.stdout.read().strip().splitlines()[-1])
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        stats = recorder.close()
        recorder.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    rate = report["published"] / report["seconds"]
    print(f"  {label:<14} published {rate:9.0f} msg/s   recorded {stats.message_count:7d} of "
          f"{report['published']:7d}   lost {report['published'] - stats.message_count:6d}   "
          f"writer dropped {stats.dropped}")


def main() -> None:
    mix = suite_mix()
    base = sum(rate for _, rate, _ in mix)
    work = Path(tempfile.mkdtemp(prefix="bench_recorder_"))
    try:
        print(f"suite mix: {len(mix)} topics, {base} msg/s at 1x")
        print("1. BagWriter fed in real time")
        for scale in (1, 10):
            paced(schedule(mix, scale, DURATION), work, f"{scale}x_rates")
        print("2. BagWriter sustained vs bare mcap (10 s of the 10x mix, unpaced)")
        sustained(schedule(mix, 10, 10.0), work)
        print("3. Recorder node end to end (publisher in another process)")
        for scale in (1, 10):
            end_to_end(scale, work, f"ros_{scale}x")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
