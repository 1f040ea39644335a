"""Recorder: an rclpy node that records the suite's topics into a rosbag2 MCAP bag.

The topics are those :mod:`msgs_py.topics` defines (:func:`~.options.suite_topics`: a topic
added there is recorded without an edit here), narrowed by ``--topics``/``--exclude``.

Subscriptions are raw (the CDR bytes are stored without deserialising). Log time is the
middleware's receive time of the message, publish time its source timestamp (both system
time, from rclpy's message info); the QoS stored for a topic is what its publishers offered,
as rosbag2 records it, read from the graph when the first message arrives.
"""
from __future__ import annotations

import time
from functools import partial
from pathlib import Path
from typing import Any, Iterable, Mapping

from rclpy.context import Context
from rclpy.node import Node

from msgs_py.qos import recording_qos
from msgs_py.topics import Topic

from .options import RecordingOptions, suite_topics
from .writer import CABLELOOP_RECORD, BagWriter, WriteStats, software_version

#: Messages taken from one subscription per callback, beyond the one the executor delivered.
DRAIN_LIMIT = 256


class Recorder(Node):
    """Records ``topics`` (default: every msgs_py topic, /diagnostics, /clock and /rosout)
    into ``<bag_dir>/<run_id>/``, or into ``options.output``. ``metadata`` (e.g.
    ``mechanism``, ``mechanism_config``, ``parameters``) is stored in the bag's ``cableloop``
    record together with the software version, so a run can be reproduced from its bag.
    ``options`` (:class:`~.options.RecordingOptions`) selects topics, splitting and
    compression; other keyword arguments go to :class:`~.writer.BagWriter`."""

    def __init__(self, bag_dir: str | Path | None = None, run_id: str | None = None,
                 metadata: Mapping[str, Any] | None = None, *, context: Context | None = None,
                 node_name: str = "cableloop_recorder", topics: Iterable[Topic] | None = None,
                 options: RecordingOptions | None = None, **writer_options: Any) -> None:
        # no parameter services: the recorder process takes messages without spinning (poll)
        super().__init__(node_name, context=context, start_parameter_services=False)
        options = options or RecordingOptions()
        topics = options.select(suite_topics() if topics is None else topics)
        writer_options = {**options.writer_options(), **writer_options}
        if options.output is not None:
            self.writer = BagWriter(output=options.output, **writer_options)
        else:
            self.writer = BagWriter("bags" if bag_dir is None else bag_dir, run_id,
                                    **writer_options)
        self.topics = [t.name for t in topics]
        self.writer.add_metadata(CABLELOOP_RECORD, {
            **(metadata or {}), "software_version": software_version(),
            "run_id": self.writer.run_id})
        self._offers_known: set[str] = set()
        self._stats: WriteStats | None = None
        self._subscriptions_by_topic = {
            entry.name: self.create_subscription(entry.msg_class, entry.name,
                                                 partial(self._on_message, entry),
                                                 recording_qos(entry.qos), raw=True)
            for entry in topics}
        self._polled = [(entry, self._subscriptions_by_topic[entry.name]) for entry in topics]

    @property
    def bag_path(self) -> Path:
        return self.writer.path

    def _on_message(self, entry: Topic, data: bytes, info: Mapping[str, Any]) -> None:
        if self._stats is not None:
            return  # closed: what still arrives before the node is destroyed is not recorded
        if entry.name not in self._offers_known:
            self._register(entry)
        self._record(entry.name, data, info)
        # An rclpy executor wakes once per message, which caps it near 10k callbacks/s; take
        # what else is already queued on this subscription now, as rclpy's wait_for_message
        # does (bounded, so other topics get their turn).
        subscription = self._subscriptions_by_topic[entry.name]
        for _ in range(DRAIN_LIMIT):
            with subscription.handle:
                taken = subscription.handle.take_message(subscription.msg_type, True)
            if taken is None:
                break
            self._record(entry.name, *taken)

    def poll(self, limit: int = 4096) -> int:
        """Take every message waiting on every subscription (at most ``limit`` each) and record
        it; returns how many. The recorder process calls this in a loop instead of spinning an
        executor: an rclpy executor rebuilds its wait set and dispatches one callback per
        wake-up, which cost ~50-80 us a message here, too much for 50 000 messages/s on a
        small machine; a take is a few microseconds, and the middleware's reader histories
        (:data:`msgs_py.qos.RECORDER_DEPTH`) hold what arrives between two polls."""
        if self._stats is not None:
            return 0
        total = 0
        now = time.time_ns
        for entry, subscription in self._polled:
            handle, msg_type = subscription.handle, subscription.msg_type
            batch = []
            with handle:
                take = handle.take_message
                for _ in range(limit):
                    taken = take(msg_type, True)
                    if taken is None:
                        break
                    data, info = taken
                    log_ns = info.get("received_timestamp") or now()
                    batch.append((data, log_ns, info.get("source_timestamp") or log_ns))
            if batch:
                if entry.name not in self._offers_known:
                    self._register(entry)
                self.writer.write_batch(entry.name, batch)
                total += len(batch)
        return total

    def _record(self, topic: str, data: bytes, info: Mapping[str, Any]) -> None:
        log_ns = info.get("received_timestamp") or time.time_ns()
        self.writer.write(topic, data, log_ns, info.get("source_timestamp") or log_ns)

    def _register(self, entry: Topic) -> None:
        offers = [e.qos_profile for e in self.get_publishers_info_by_topic(entry.name)]
        self.writer.register_topic(entry.name, entry.type, offers or [entry.qos])
        self._offers_known.add(entry.name)

    def close(self) -> WriteStats:
        """Finish the bag (idempotent); returns what was written and dropped."""
        if self._stats is None:
            self._stats = self.writer.close()
        return self._stats

    def destroy_node(self) -> None:
        try:
            self.close()
        finally:
            super().destroy_node()
