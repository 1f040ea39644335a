"""Replayer: republish a bag with its recorded timing, in real time or step by step.

Timing follows the log (receive) times. Bag time ``t`` is published at wall time
``t0 + (t - first) / rate``, where ``first`` is the bag start plus ``start_offset``. The same
object is driven either by a timer (:meth:`start`, for ``cableloop replay``) or by explicit
calls (:meth:`publish_until`, :meth:`publish_next`) for lock-step replay and tests.
Messages are published as the recorded CDR bytes (rclpy's ``publish`` takes ``bytes``), with
the QoS their publishers offered when recorded. With ``publish_clock`` the recorded ``/clock``
is replaced by a ``/clock`` carrying the bag time, as ``ros2 bag play --clock`` does.

Topics whose message type is not installed here cannot be published (rclpy needs the type
support); they are skipped and named in :attr:`Replayer.skipped`. Damaged chunks are skipped
too; :attr:`Replayer.report` says what the last pass could not read. Before the first message,
:meth:`Replayer.wait_for_subscribers` waits until every subscription the ROS graph shows on a
replayed topic is matched, so the first messages are not published into the void.
"""
from __future__ import annotations

import time
from typing import Callable, Iterable, Iterator, Mapping, Sequence

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.publisher import Publisher
from rosgraph_msgs.msg import Clock

from cableloop_sim.errors import BagError, InputError
from msgs_py.convert import time_msg
from msgs_py.errors import MessageError
from msgs_py.qos import COMMAND_QOS, parse_offered_qos, replay_qos
from msgs_py.topics import CLOCK, find_topic, message_class

from .info import TopicInfo, bag_info
from .reader import BagLike, BagMessage, ReadReport, iter_messages, open_bag

NS_PER_S = 1_000_000_000


def parse_remaps(items: Iterable[str]) -> dict[str, str]:
    """``["FROM:=TO", ...]`` -> ``{FROM: TO}``."""
    remaps = {}
    for item in items:
        source, sep, target = item.partition(":=")
        if not sep or not source.startswith("/") or not target.startswith("/"):
            raise InputError(f"remap {item!r} must be /FROM:=/TO")
        remaps[source] = target
    return remaps


class Replayer:
    """Republishes the messages of ``bag`` through publishers created on ``node``."""

    def __init__(self, node: Node, bag: BagLike, *, rate: float = 1.0, loop: bool = False,
                 start_offset: float = 0.0, topics: Sequence[str] | None = None,
                 remaps: Mapping[str, str] | None = None, publish_clock: bool = False) -> None:
        if not rate > 0:
            raise InputError(f"rate must be positive, got {rate!r}")
        if start_offset < 0:
            raise InputError(f"start_offset must be >= 0 s, got {start_offset!r}")
        self.node = node
        self.bag = open_bag(bag)
        self.info = bag_info(self.bag, verify=False)  # damage is found (and told) while playing
        self.rate = float(rate)
        self.loop = loop
        self.publish_clock = publish_clock
        recorded = {t.name: t for t in self.info.topics}
        wanted = list(recorded) if topics is None else list(topics)
        missing = [t for t in wanted if t not in recorded]
        if missing:
            raise BagError(f"topic(s) {missing} are not in {self.bag.path} "
                           f"(it has {list(recorded)})")
        remaps = dict(remaps or {})
        unknown = [t for t in remaps if t not in recorded]
        if unknown:
            raise BagError(f"remap of {unknown}: not in {self.bag.path}")
        #: topic -> why it is not replayed (its type is not installed)
        self.skipped = {t: f"{recorded[t].type} is not installed" for t in wanted
                        if not recorded[t].installed}
        wanted = [t for t in wanted if t not in self.skipped]
        if not wanted and self.skipped:
            raise BagError(f"nothing of {self.bag.path} can be replayed: " + "; ".join(
                f"{t}: {why}" for t, why in self.skipped.items()))
        if publish_clock:
            wanted = [t for t in wanted if t != CLOCK.name]
        self._topics = set(wanted)
        self._publishers = {name: self._publisher(recorded[name], remaps.get(name, name))
                            for name in wanted}
        self._clock_pub = node.create_publisher(Clock, CLOCK.name, CLOCK.qos) \
            if publish_clock else None
        self.first_ns = self.info.start_ns + round(start_offset * NS_PER_S)
        self.passes = 0  # completed passes over the bag
        self.published = 0
        self._messages: Iterator[BagMessage] = iter(())
        self._next: BagMessage | None = None
        self._timer = None
        self._t0 = 0.0
        self.report = ReadReport()
        if self.info.cut_short:
            node.get_logger().warning(f"{self.bag.path}: {'; '.join(self.info.problems)}")
        self._rewind()

    def _publisher(self, entry: TopicInfo, name: str) -> Publisher:
        """A publisher on ``name`` with the QoS the recorded topic was offered with."""
        try:
            cls = message_class(entry.type)
        except MessageError:
            raise BagError(f"topic {entry.name}: message type {entry.type!r} is not installed "
                           "(unknown schema)") from None
        known = find_topic(entry.name)
        qos = replay_qos(parse_offered_qos(entry.offered_qos_profiles),
                         known.qos if known else COMMAND_QOS)
        return self.node.create_publisher(cls, name, qos)

    # --- stepwise -----------------------------------------------------------------------------

    @property
    def next_time_ns(self) -> int | None:
        """Bag (log) time of the next message to publish, None when the bag is exhausted."""
        return None if self._next is None else self._next.log_time_ns

    @property
    def done(self) -> bool:
        """True once every message was published and no loop is asked for."""
        return self._next is None

    def publish_next(self) -> BagMessage | None:
        """Publish the next message now; returns it (None when exhausted)."""
        message = self._next
        if message is None:
            return None
        if self._clock_pub is not None:
            self._clock_pub.publish(Clock(clock=time_msg(message.log_time_ns)))
        self._publishers[message.topic].publish(message.data)
        self.published += 1
        self._advance()
        return message

    def publish_until(self, t_bag_ns: int) -> int:
        """Publish, in order, every remaining message with log time <= ``t_bag_ns``; returns
        how many. With ``publish_clock`` the bag time is published first."""
        if self._clock_pub is not None:
            self._clock_pub.publish(Clock(clock=time_msg(max(t_bag_ns, 0))))
        count, this_pass = 0, self.passes
        # one pass at most: after a loop rewind the bag time starts over
        while self._next is not None and self._next.log_time_ns <= t_bag_ns \
                and self.passes == this_pass:
            self._publishers[self._next.topic].publish(self._next.data)
            self.published += 1
            count += 1
            self._advance()
        return count

    def _rewind(self) -> None:
        # a bag cut short is played up to its last complete chunk (bag_info says so), a damaged
        # one without its damaged chunks (self.report says which)
        self.report = ReadReport()
        self._messages = (m for m in iter_messages(self.bag, self._topics, strict=False,
                                                   report=self.report)
                          if m.log_time_ns >= self.first_ns)
        self._next = next(self._messages, None)

    def _advance(self) -> None:
        self._next = next(self._messages, None)
        if self._next is None:
            self.passes += 1
            if self.loop:
                self._rewind()
                self._t0 = time.monotonic()

    # --- discovery ----------------------------------------------------------------------------

    def unmatched(self) -> list[str]:
        """Replayed topics on which the ROS graph shows a subscription that the publisher has
        not matched yet."""
        return [name for name, pub in self._publishers.items()
                if pub.get_subscription_count() < self.node.count_subscribers(pub.topic_name)]

    def unsubscribed(self) -> list[str]:
        """Replayed topics that no subscriber has matched (none in the graph, or none matched)."""
        return [name for name, pub in self._publishers.items()
                if pub.get_subscription_count() == 0 and name not in self.unmatched()]

    def wait_for_subscribers(self, spin: Callable[[float], None], timeout: float = 5.0,
                             settle: float = 0.3) -> list[str]:
        """Spin (``spin(seconds)``) until every replayed topic has a subscriber, every
        subscription the graph shows on it is matched, and nothing changed for ``settle``
        seconds; at most ``timeout`` seconds, as ``ros2 bag play`` waits for discovery before its
        first message. A topic with no subscriber yet is waited for too: right after this process
        starts its graph is still empty (discovery takes a moment), and a first message sent then
        is lost. Returns the topics still unmatched or without a subscriber."""
        deadline = time.monotonic() + timeout
        last, since = None, time.monotonic()
        while True:
            state = tuple((pub.get_subscription_count(),
                           self.node.count_subscribers(pub.topic_name))
                          for pub in self._publishers.values())
            now = time.monotonic()
            if state != last:
                last, since = state, now
            if all(matched >= known and matched > 0 for matched, known in state) \
                    and now - since >= settle:
                return []
            if now >= deadline:
                return self.unmatched() + self.unsubscribed()
            spin(0.02)

    def wait_for_all_acked(self, timeout: float = 2.0) -> bool:
        """Wait until every reliable subscriber acknowledged what was published (so that
        exiting right after the last message loses nothing); False on timeout."""
        deadline = time.monotonic() + timeout
        ok = True
        for pub in self._publishers.values():
            left = max(0.0, deadline - time.monotonic())
            ok = pub.wait_for_all_acked(Duration(nanoseconds=round(left * 1e9))) and ok
        return ok

    # --- real time ----------------------------------------------------------------------------

    def bag_time_now(self) -> int:
        """The bag time that corresponds to now (real-time mode)."""
        return self.first_ns + round((time.monotonic() - self._t0) * self.rate * NS_PER_S)

    def start(self, period: float = 0.002) -> None:
        """Replay in real time from now, with a timer of ``period`` seconds on the node."""
        self._t0 = time.monotonic()
        self._timer = self.node.create_timer(period, lambda: self.publish_until(
            self.bag_time_now()))

    def stop(self) -> None:
        """Stop the real-time timer."""
        if self._timer is not None:
            self.node.destroy_timer(self._timer)
            self._timer = None
