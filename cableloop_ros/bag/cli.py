"""argparse glue for ``cableloop bag ...`` and ``cableloop replay``.

:func:`register_cli` adds the subcommands; each sets ``func`` (``args.func(args)`` returns
the exit code). Bag errors print one line on stderr and return 1, without a traceback.
"""
from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from .export import export_csv
from .info import bag_info, format_info
from .recover import rebuild_metadata
from .replay import Replayer, parse_remaps


def cmd_bag_info(args: argparse.Namespace) -> int:
    """Print a bag's topics, counts, duration, mechanism and completeness."""
    print(format_info(bag_info(args.bag)))
    return 0


def cmd_bag_export(args: argparse.Namespace) -> int:
    """Write one CSV per topic."""
    for topic, path in export_csv(args.bag, args.csv).items():
        print(f"{topic} -> {path}")
    return 0


def cmd_bag_rebuild(args: argparse.Namespace) -> int:
    """Regenerate metadata.yaml (repairing a bag cut short)."""
    info = rebuild_metadata(args.bag)
    print(f"rebuilt {info.path / 'metadata.yaml'}: {info.message_count} messages, "
          f"status {info.status}")
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    """Republish a bag with its recorded timing until it ends (or forever with --loop)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    import os

    from rclpy.signals import SignalHandlerOptions
    domain = args.domain_id if args.domain_id is not None else int(os.environ.get("ROS_DOMAIN_ID", "0"))
    context = Context()
    rclpy.init(context=context, domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = Node("cableloop_replay", context=context)
        replayer = Replayer(node, args.bag, rate=args.rate, loop=args.loop,
                            start_offset=args.start_offset, topics=args.topics,
                            remaps=parse_remaps(args.remap or []), publish_clock=args.clock)
        if replayer.done:
            print(f"warning: nothing to replay from {replayer.bag.path} (--start-offset {args.start_offset:g} s "
                  f"is past its end?)", file=sys.stderr)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        time.sleep(0.5)  # let subscribers discover the new publishers before the first message
        replayer.start()
        try:
            while context.ok() and not replayer.done:
                executor.spin_once(timeout_sec=0.1)
        except KeyboardInterrupt:
            pass
        replayer.stop()
        print(f"replayed {replayer.published} messages from {replayer.bag.path}")
        node.destroy_node()
    finally:
        if context.ok():
            rclpy.shutdown(context=context)
    return 0


def register_cli(subparsers: Any) -> None:
    """Add ``bag {info,export,rebuild-metadata}`` and ``replay`` to an argparse subparsers."""
    bag = subparsers.add_parser("bag", help="inspect, export or repair a bag")
    bag_commands = bag.add_subparsers(dest="bag_command", required=True, metavar="COMMAND")

    info = bag_commands.add_parser("info", help="topics, counts, duration, completeness")
    info.add_argument("bag", help="bag directory or its .mcap file")
    info.set_defaults(func=cmd_bag_info)

    export = bag_commands.add_parser("export", help="one CSV per topic")
    export.add_argument("bag", help="bag directory or its .mcap file")
    export.add_argument("--csv", required=True, metavar="DIR", help="output directory")
    export.set_defaults(func=cmd_bag_export)

    rebuild = bag_commands.add_parser("rebuild-metadata",
                                      help="regenerate metadata.yaml, repairing a cut bag")
    rebuild.add_argument("bag", help="bag directory or its .mcap file")
    rebuild.set_defaults(func=cmd_bag_rebuild)

    replay = subparsers.add_parser("replay", help="republish a bag with its recorded timing")
    replay.add_argument("bag", help="bag directory or its .mcap file")
    replay.add_argument("--rate", type=float, default=1.0, help="speed factor (default 1)")
    replay.add_argument("--loop", action="store_true", help="start over at the end")
    replay.add_argument("--start-offset", type=float, default=0.0, metavar="S",
                        help="skip the first S seconds")
    replay.add_argument("--topics", nargs="+", metavar="T", help="only these topics")
    replay.add_argument("--remap", action="append", metavar="FROM:=TO",
                        help="publish topic FROM on TO (repeatable)")
    replay.add_argument("--domain-id", type=int, help="ROS domain id (default $ROS_DOMAIN_ID or 0)")
    replay.add_argument("--clock", action="store_true",
                        help="publish /clock from the bag time instead of the recorded one")
    replay.set_defaults(func=cmd_replay)
