"""The live view speaks the Foxglove WebSocket protocol: a client that knows only the protocol
(subprotocol ``foxglove.sdk.v1``: JSON advertise/subscribe, binary message-data frames) subscribes to
``ee_position`` and ``cable_tensions`` and decodes, from the advertised ``ros2msg`` schema and the
CDR payloads, exactly the messages the suite published."""
from __future__ import annotations

import asyncio
import json
import re
import struct
import threading

import pytest

# The test extra installs foxglove-sdk and websockets: a missing one is a broken set-up, not a
# reason to skip (a skipped live-view test could never fail).
import websockets  # noqa: E402

from rclpy.serialization import deserialize_message  # noqa: E402

from cableloop_ros.live_view import LiveView  # noqa: E402
from msgs_py import topics  # noqa: E402
from msgs_py.topics import message_class  # noqa: E402

SUBPROTOCOL = "foxglove.sdk.v1"  # the SDK server's subprotocol (the protocol formerly foxglove.websocket.v1)
WANTED = (topics.EE_POSITION, topics.CABLE_TENSIONS)


class ProtocolClient:
    """A Foxglove WebSocket client in a thread: advertises -> subscriptions -> raw payloads."""

    def __init__(self, url: str, wanted: list[str]):
        self.url, self.wanted = url, wanted
        self.advertised: dict[str, dict] = {}
        self.payloads: dict[str, list[tuple[int, bytes]]] = {name: [] for name in wanted}
        self.subscribed = threading.Event()
        self._stop = threading.Event()
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            asyncio.run(self._main())
        except BaseException as exc:  # reported by the test
            self.error = exc

    async def _main(self) -> None:
        async with websockets.connect(self.url, subprotocols=[SUBPROTOCOL]) as ws:
            assert ws.subprotocol == SUBPROTOCOL
            by_subscription: dict[int, str] = {}
            while not self._stop.is_set():
                try:
                    frame = await asyncio.wait_for(ws.recv(), timeout=0.1)
                except asyncio.TimeoutError:
                    continue
                if isinstance(frame, str):
                    message = json.loads(frame)
                    if message.get("op") == "advertise":
                        for channel in message["channels"]:
                            self.advertised[channel["topic"]] = channel
                        if all(name in self.advertised for name in self.wanted) and not by_subscription:
                            subscriptions = [{"id": k + 1, "channelId": self.advertised[name]["id"]}
                                             for k, name in enumerate(self.wanted)]
                            by_subscription = {s["id"]: name for s, name in zip(subscriptions, self.wanted)}
                            await ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))
                            self.subscribed.set()
                elif frame[0] == 0x01:  # message data: opcode, subscription id, log time, payload
                    subscription, log_time = struct.unpack_from("<IQ", frame, 1)
                    self.payloads[by_subscription[subscription]].append((log_time, bytes(frame[13:])))

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)


def test_a_protocol_client_decodes_what_the_suite_publishes(cableloop_suite):
    view = LiveView(cableloop_suite.domain_id, port=0)
    try:
        client = ProtocolClient(view.url, [t.name for t in WANTED])
        assert client.subscribed.wait(10), f"no advertise of {[t.name for t in WANTED]} ({client.error})"
        cableloop_suite.publish_goal([0.05, 0.02])
        cableloop_suite.advance(1.0)
        cableloop_suite.wait_until(lambda: all(len(client.payloads[t.name]) >= 50 for t in WANTED),
                                   timeout=10, what="50 messages of each topic through the live view")
        client.close()
        assert client.error is None
        for topic in WANTED:
            channel = client.advertised[topic.name]
            assert (channel["encoding"], channel["schemaName"], channel["schemaEncoding"]) == (
                "cdr", topic.type, "ros2msg")
            received = [deserialize_message(data, message_class(topic.type))
                        for _, data in client.payloads[topic.name]]
            assert received, topic.name
            keys = {_key(m) for m in received}

            def unpublished() -> set:
                return keys - {_key(m) for m in cableloop_suite.probe.messages(topic.name)}
            # every message the view served is one the suite published (the suite's own probe
            # may still have the last few in flight: wait for it, never for new ones)
            try:
                cableloop_suite.wait_until(lambda: not unpublished(), timeout=5, what="the probe")
            except Exception:
                pytest.fail(f"{topic.name}: served but never published: {sorted(unpublished())[:3]}")
        # and the served end-effector positions move towards the goal as the published ones do
        last = deserialize_message(client.payloads[topics.EE_POSITION.name][-1][1],
                                   message_class(topics.EE_POSITION.type))
        assert abs(last.point.x - 0.05) < 0.01 and abs(last.point.y - 0.02) < 0.01
    finally:
        view.close()


def _key(message) -> tuple:
    """A message's identity: its stamp and its numbers."""
    stamp = (message.header.stamp.sec, message.header.stamp.nanosec)
    if hasattr(message, "point"):
        return stamp, (message.point.x, message.point.y, message.point.z)
    return stamp, tuple(message.name), tuple(message.effort), tuple(message.position)


def test_the_schema_text_is_the_bags_definition(cableloop_suite):
    """Foxglove decodes the live channels with the definition our bags carry (one source)."""
    from msgs_py.schemas import schema_text
    view = LiveView(cableloop_suite.domain_id, port=0, topics=[topics.CABLE_TENSIONS])
    try:
        client = ProtocolClient(view.url, [topics.CABLE_TENSIONS.name])
        assert client.subscribed.wait(10), client.error
        client.close()
        channel = client.advertised[topics.CABLE_TENSIONS.name]
        assert channel["schema"] == schema_text(topics.CABLE_TENSIONS.type)
    finally:
        view.close()


def test_a_port_in_use_is_one_line(cableloop_suite):
    from cableloop_sim.errors import CableloopError
    view = LiveView(cableloop_suite.domain_id, port=0, topics=[topics.EE_POSITION])
    try:
        with pytest.raises(CableloopError, match=f"cannot serve the live view on 127.0.0.1:{view.port}"):
            LiveView(cableloop_suite.domain_id, port=view.port, topics=[topics.EE_POSITION])
    finally:
        view.close()


def test_run_serves_the_live_view_and_ends_cleanly(tmp_path, domain_id):
    """``cableloop run --foxglove 0``: the URL is printed, the run ends in its summary, exit 0."""
    import subprocess
    import sys
    done = subprocess.run([sys.executable, "-m", "cableloop_ros.cli", "run", "--fast", "--duration", "1",
                           "--no-bag", "--foxglove", "0", "--domain-id", str(domain_id)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr[-2000:]
    assert re.search(r"live view at ws://127\.0\.0\.1:\d+ ", done.stdout), done.stdout
    assert "tracking" in done.stdout and "Traceback" not in done.stderr


def test_every_command_that_publishes_takes_the_option():
    from cableloop_ros.cli import build_parser
    from cableloop_ros.live_view import DEFAULT_PORT
    parser = build_parser()
    for argv in (["run"], ["teleop"], ["replay", "some_bag"]):
        assert parser.parse_args(argv + ["--foxglove"]).foxglove == DEFAULT_PORT
        assert parser.parse_args(argv + ["--foxglove", "9000"]).foxglove == 9000
        assert parser.parse_args(argv).foxglove is None
