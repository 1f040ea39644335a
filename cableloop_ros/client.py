"""What a client needs to talk to the suite without losing its first messages: wait until a
given node (not just any subscriber, such as a recorder) is matched with an endpoint."""
from __future__ import annotations

from typing import Any


def matched_with(node: Any, endpoint: Any, topic: str, other: str) -> bool:
    """True once node ``other`` has an endpoint on ``topic`` facing ``endpoint`` (a publisher:
    ``other`` subscribes; a subscription: ``other`` publishes) and ``endpoint`` is matched with
    every such endpoint discovered, ``other``'s included. Discovery (the graph) comes before
    matching, so both are needed: the first says who is there, the second that a message
    published now reaches them."""
    if hasattr(endpoint, "get_subscription_count"):
        infos, matched = node.get_subscriptions_info_by_topic(topic), endpoint.get_subscription_count()
    else:
        infos, matched = node.get_publishers_info_by_topic(topic), endpoint.get_publisher_count()
    return any(i.node_name == other for i in infos) and matched >= len(infos)
