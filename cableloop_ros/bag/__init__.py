"""Bags: rosbag2 MCAP directories written, read (ours and rosbag2's: metadata versions 4-9, split
bags, bare .mcap files, types known only from their embedded schema), checked for damage,
repaired, exported and replayed without rosbag2 (contract section 5).

``BagWriter`` (writer), ``open_bag``/``iter_messages``/``iter_decoded`` (reader), ``bag_info``
(info), ``rebuild_metadata`` (recover), ``export_csv`` (export); the ROS side is in
``recorder.Recorder`` and ``replay.Replayer``, the argparse glue in ``cli.register_cli``.
"""
from .export import ExportResult, export_csv
from .info import BagInfo, TopicInfo, bag_info
from .reader import (Bag, BagMessage, DecodedMessage, ReadReport, iter_decoded, iter_messages,
                     open_bag)
from .recover import rebuild_metadata
from .writer import BagWriter, WriteStats

__all__ = ["Bag", "BagInfo", "BagMessage", "BagWriter", "DecodedMessage", "ExportResult",
           "ReadReport", "TopicInfo", "WriteStats", "bag_info", "export_csv", "iter_decoded",
           "iter_messages", "open_bag", "rebuild_metadata"]
