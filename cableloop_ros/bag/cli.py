"""argparse glue for ``cableloop bag ...`` and ``cableloop replay``.

:func:`register_cli` adds the subcommands; each sets ``func`` (``args.func(args)`` returns
the exit code). Bag errors print one line on stderr and return 1, without a traceback.
A damaged bag is exported or replayed without its damaged chunks, with a warning and exit
code 1, unless ``--skip-damaged`` accepts the loss (exit 0).
"""
from __future__ import annotations

import argparse
import sys
from typing import Any

from .export import export_csv
from .info import bag_info, format_info
from .recover import rebuild_metadata
from .replay import Replayer, parse_remaps


def _warn(command: str, text: str) -> None:
    print(f"cableloop {command}: warning: {text}", file=sys.stderr)


def _read_problems(command: str, problems: list[str], skip_damaged: bool) -> int:
    """Warn about what could not be read; the exit code that follows from it."""
    for problem in problems:
        _warn(command, problem + ("" if skip_damaged else
                                  " (accept the loss with --skip-damaged)"))
    return 1 if problems and not skip_damaged else 0


def cmd_bag_info(args: argparse.Namespace) -> int:
    """Print a bag's topics, counts, duration, mechanism, completeness and integrity."""
    print(format_info(bag_info(args.bag, verify=not args.no_verify)))
    return 0


def cmd_bag_export(args: argparse.Namespace) -> int:
    """Write one CSV per topic (each topic that decodes; every readable message)."""
    result = export_csv(args.bag, args.csv)
    for topic, path in result.files.items():
        print(f"{topic} -> {path}")
    for topic, why in result.skipped.items():
        _warn("bag", f"{topic} not exported: {why}")
    code = _read_problems("bag", result.report.problems(), args.skip_damaged)
    return 1 if result.skipped else code


def cmd_bag_rebuild(args: argparse.Namespace) -> int:
    """Regenerate metadata.yaml (repairing a bag cut short or damaged)."""
    info = rebuild_metadata(args.bag)
    print(f"rebuilt {info.path / 'metadata.yaml'}: {info.message_count} messages, "
          f"status {info.status}")
    for problem in info.problems:
        print(f"  {problem}")
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    """Republish a bag with its recorded timing until it ends (or forever with --loop)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from rclpy.signals import SignalHandlerOptions
    from ..cli_common import check_live_view, domain_id, start_live_view
    domain = domain_id(args)  # --domain-id, else a checked $ROS_DOMAIN_ID
    check_live_view(args)
    remaps = parse_remaps(args.remap or [])
    context = Context()
    # args=[]: our --remap FROM:=TO must not reach rcl, which would read it as a (deprecated)
    # ROS remap rule of the node itself
    rclpy.init(args=[], context=context, domain_id=domain,
               signal_handler_options=SignalHandlerOptions.NO)
    view = None
    try:
        view = start_live_view(args, domain, "replay")
        node = Node("cableloop_replay", context=context)
        replayer = Replayer(node, args.bag, rate=args.rate, loop=args.loop,
                            start_offset=args.start_offset, topics=args.topics,
                            remaps=remaps, publish_clock=args.clock)
        for topic, why in replayer.skipped.items():
            _warn("replay", f"not replaying {topic}: {why}")
        if replayer.done:
            _warn("replay", f"nothing to replay from {replayer.bag.path} (--start-offset "
                            f"{args.start_offset:g} s is past its end?)")
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        if args.wait_for_subscribers > 0:
            unmatched = replayer.wait_for_subscribers(
                lambda s: executor.spin_once(timeout_sec=s), timeout=args.wait_for_subscribers)
            if unmatched:
                _warn("replay", f"no subscriber matched on {', '.join(unmatched)} after "
                                f"{args.wait_for_subscribers:g} s (nobody listening, or an "
                                "incompatible QoS); starting anyway")
        replayer.start()
        try:
            while context.ok() and not replayer.done:
                executor.spin_once(timeout_sec=0.1)
            replayer.wait_for_all_acked()
        except KeyboardInterrupt:
            pass
        replayer.stop()
        print(f"replayed {replayer.published} messages from {replayer.bag.path}")
        node.destroy_node()
    finally:
        if view is not None:
            view.close()
        if context.ok():
            rclpy.shutdown(context=context)
    return _read_problems("replay", replayer.report.problems(), args.skip_damaged)


def register_cli(subparsers: Any) -> None:
    """Add ``bag {info,export,rebuild-metadata}`` and ``replay`` to an argparse subparsers."""
    bag = subparsers.add_parser("bag", help="inspect, export or repair a bag")
    bag_commands = bag.add_subparsers(dest="bag_command", required=True, metavar="COMMAND")

    info = bag_commands.add_parser("info", help="topics, counts, duration, completeness, "
                                                "integrity (chunk CRCs)")
    info.add_argument("bag", help="bag directory or its .mcap file")
    info.add_argument("--no-verify", action="store_true",
                      help="describe the bag from its MCAP summaries only (fast); chunk CRCs "
                           "are not checked")
    info.set_defaults(func=cmd_bag_info)

    export = bag_commands.add_parser("export", help="one CSV per topic")
    export.add_argument("bag", help="bag directory or its .mcap file")
    export.add_argument("--csv", required=True, metavar="DIR", help="output directory")
    export.add_argument("--skip-damaged", action="store_true",
                        help="exit 0 although damaged chunks were skipped")
    export.set_defaults(func=cmd_bag_export)

    rebuild = bag_commands.add_parser("rebuild-metadata",
                                      help="regenerate metadata.yaml, repairing a bag cut "
                                           "short or damaged (keeps what is readable)")
    rebuild.add_argument("bag", help="bag directory or its .mcap file")
    rebuild.set_defaults(func=cmd_bag_rebuild)

    replay = subparsers.add_parser("replay", help="republish a bag with its recorded timing")
    replay.add_argument("bag", help="bag directory or its .mcap file")
    from ..cli_common import add_domain_option, add_live_view_option, positive_number
    replay.add_argument("--rate", type=positive_number, default=1.0,
                        help="speed factor, > 0 (default 1)")
    replay.add_argument("--loop", action="store_true", help="start over at the end")
    replay.add_argument("--start-offset", type=float, default=0.0, metavar="S",
                        help="skip the first S seconds")
    replay.add_argument("--topics", nargs="+", metavar="T", help="only these topics")
    replay.add_argument("--remap", action="append", metavar="FROM:=TO",
                        help="publish topic FROM on TO (repeatable)")
    add_domain_option(replay)
    add_live_view_option(replay)
    replay.add_argument("--clock", action="store_true",
                        help="publish /clock from the bag time instead of the recorded one")
    replay.add_argument("--wait-for-subscribers", type=float, default=5.0, metavar="S",
                        help="before the first message, wait up to S seconds until every "
                             "subscriber the ROS graph shows is matched (default 5; 0: no wait)")
    replay.add_argument("--skip-damaged", action="store_true",
                        help="exit 0 although damaged chunks were skipped")
    replay.set_defaults(func=cmd_replay)
