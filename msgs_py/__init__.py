"""msgs_py: the one source of truth for cableloop's topics, QoS, message types, conversions and
MCAP schemas (contract sections 3 and 5). Standard ROS messages only.

Submodules: ``topics`` (table, lookup, monitor status names), ``qos`` (profiles and their
rosbag2 YAML form), ``convert`` (numpy <-> messages, time), ``diagnostics``, ``markers``,
``cdr`` (exact CDR serialization), ``schemas`` (ros2msg texts, RIHS01 hashes), ``errors``.
None of them initialises rclpy.
"""
from .errors import MessageError, TypeDefinitionError
from .topics import ALL_TOPICS, Topic, find_topic, message_class, topic, type_name_of

__all__ = ["ALL_TOPICS", "MessageError", "Topic", "TypeDefinitionError", "find_topic",
           "message_class", "topic", "type_name_of"]
