"""The ``cableloop`` command line (contract section 4).

    cableloop run [--mechanism NAME|PATH] [--params FILE] [--goals circle|square|FILE.csv|none]
                  [--duration S] [--bag DIR | --no-bag] [--real-time | --fast] [--as-built FILE]
    cableloop teleop [--mechanism ...] [--attach]     keyboard -> /cableloop/goal_twist
    cableloop goal X Y [Z]                            one goal to a running suite
    cableloop replay BAG ... | bag info BAG | bag export BAG --csv DIR
    cableloop sim export-xml --mechanism NAME
    cableloop analyze ... | report | design ...
    cableloop config list | config show NAME          the shipped configs
    cableloop --version

Exit codes: 0 done, 1 failed, 2 a wrong command line, 128 + N stopped by signal N (see cli_common).
"""
from __future__ import annotations

import argparse
import sys
import time
from typing import Any, Sequence

from cableloop_sim import CableloopError, __version__
from cableloop_sim.as_built import AsBuiltError
from cableloop_sim.config import parse_overrides

from .cli_common import (USAGE_EXIT, Parser, UsageError, add_domain_option, add_suite_options,
                         check_figure_path, check_recording, default_params_file, domain_id, suite_domain_id,
                         positive_seconds, start_live_view, check_live_view)

#: Exit code of ``cableloop run --fail-on`` when a status reached that level (1: error, 2: usage).
FAIL_ON_EXIT = 3


# ----------------------------------------------------------------------------- run
def check_run_arguments(args: argparse.Namespace) -> Any:
    """Everything about the command line that can be wrong, checked before anything starts;
    returns the recording options (None with --no-bag)."""
    recording = check_recording(args)
    check_live_view(args)
    if args.figure is not None:
        check_figure_path(args.figure)
    return recording


def cmd_run(args: argparse.Namespace) -> int:
    from . import goals as goal_sources
    from .feeder import GoalFeeder
    from .probe import RunProbe
    from .suite import Suite, SuiteConfig, install_signal_handlers
    from .summary import RunStats, write_figure

    recording = check_run_arguments(args)
    mode = "lockstep" if args.fast else "realtime"
    # real time: the simulated robot in its own process, as hardware would be (README, issue 15)
    layout = "in-process" if mode == "lockstep" else args.layout
    nodes = ["kinematics", "driver", "monitor"] + ([] if args.no_bag else ["recorder"])
    params = args.params or default_params_file()
    suite = Suite(SuiteConfig(nodes=nodes, mechanism=args.mechanism, overrides=parse_overrides(args.set),
                              params_file=params, mode=mode, domain_id=suite_domain_id(args), bag_dir=args.bag,
                              run_id=args.run_id, metadata={"goal_source": args.goals, "command": " ".join(sys.argv)},
                              recording=recording, as_built=args.as_built, layout=layout))
    mech = suite.mech
    source = goal_sources.make_source(mech, args.goals, 0.0) if _reads_file(args.goals) else None
    install_signal_handlers(suite)  # before start: a signal while starting still ends in a summary
    _start(suite)
    view = None
    try:
        view = start_live_view(args, suite.domain_id, "run")
        kin = suite["kinematics"]
        speed = 0.6 * kin.limits.max_velocity
        source = source or goal_sources.make_source(mech, args.goals, speed)
        feeder = GoalFeeder(source, mech.dof, timer=(mode != "lockstep"), context=suite.context)
        stats = RunStats(mech, suite["monitor"].slack.rule)  # the monitor's slack rule, for the summary too
        probe = RunProbe(stats, context=suite.context)
        suite.add_node(feeder)
        suite.add_node(probe)
        duration = args.duration if args.duration is not None else (feeder.end_s + 2.0 if feeder.end_s else 10.0)
        built = "" if args.as_built is None else f" (simulated as built: {args.as_built})"
        print(f"cableloop run: {mech.name}{built}, goals {args.goals}, {duration:.1f} s of simulation, mode {mode}, "
              f"domain {suite.domain_id}" + ("" if mode == "lockstep" else f", driver {layout}"
                                                   + ("" if suite.driver_process is None else f" (pid {suite.driver_process.pid})"))
              + ("" if args.no_bag else f", recording to {suite.bag_path}"), flush=True)
        if mode == "lockstep":
            suite.before_cycle(feeder.hook(suite))
            t_end = duration
            while suite.sim_time_ns * 1e-9 < t_end and not suite.stopping:
                suite.advance(min(0.2, t_end - suite.sim_time_ns * 1e-9))
            suite.drain(0.1)
        else:
            suite.spin(should_stop=lambda: suite.sim_time_ns * 1e-9 >= duration)
        probe.close()
        summary = stats.summary()
        # The figure goes in the bag directory, or where --figure says; --no-bag writes no file.
        figure = args.figure or (None if suite.bag_path is None else str(suite.bag_path / "summary.png"))
        if figure is not None:
            summary.figure = write_figure(stats.run_data(), mech, summary.threshold, figure, f"{mech.name}: goals {args.goals}")
        bag = suite.bag_path
    finally:
        if view is not None:
            view.close()
        suite.stop()
    summary.bag = None if bag is None else str(bag)
    print(summary.text())
    lost = suite.driver_exit
    if lost is not None:  # the summary and the bag cover the run up to the loss
        print(f"cableloop run: error: {lost} at t={summary_time(summary)}; the run stopped there", file=sys.stderr)
    if bag is not None:
        print(f"open it:   cableloop bag info {bag}\nreplay it: cableloop replay {bag}")
    if getattr(suite, "stop_signal", None) is not None:
        return _signal_exit(suite)  # a stopped run reports the signal, as shells do
    if lost is not None:
        return 1
    failed = summary.fails(args.fail_on)
    if failed:
        names = ", ".join(f"{h.name} ({h.worst})" for h in failed)
        print(f"cableloop run: --fail-on {args.fail_on}: {names}", file=sys.stderr)
        return FAIL_ON_EXIT
    return 0


def summary_time(summary: Any) -> str:
    duration = getattr(summary, "duration", None)
    return "?" if duration is None else f"{duration:.2f} s"


def _reads_file(goals: str) -> bool:
    """A goal file is read before the suite starts, so that a bad one costs no start-up."""
    return goals.endswith(".csv")


def _start(suite) -> None:
    """Start the suite; the recorder's one-line reason if it cannot start."""
    try:
        suite.start()
    except RuntimeError as exc:
        if isinstance(exc, CableloopError):
            raise
        raise CableloopError(str(exc)) from None


def _signal_exit(suite) -> int:
    """0, or 128 + N when signal N stopped the run (130 Ctrl-C, 143 SIGTERM), as shells report."""
    signum = getattr(suite, "stop_signal", None)
    return 0 if signum is None else 128 + int(signum)


# ----------------------------------------------------------------------------- goal
def cmd_goal(args: argparse.Namespace) -> int:
    """Publish one goal to a running suite and print the kinematics node's answer (its
    ``cableloop_kinematics: goal`` status for this goal): exit 0 if followed, 1 if rejected or
    unanswered. The goal is published only once the kinematics node itself is matched (a
    recorder subscribing first is not enough), and the answer is the one naming this goal."""
    import ast

    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    from msgs_py import topics
    from msgs_py.convert import point_stamped
    from msgs_py.diagnostics import level_name, status_values

    from .client import matched_with
    coords = [args.x, args.y] + ([] if args.z is None else [args.z])
    kin = "cableloop_kinematics"
    ctx = Context()
    domain = domain_id(args)
    rclpy.init(context=ctx, domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = rclpy.create_node("cableloop_goal_cli", context=ctx)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        answers: list = []
        applied: list = []
        sent = {"yes": False}

        def this_goal(values: dict) -> bool:
            try:
                goal = ast.literal_eval(values.get("goal", "None"))
            except (ValueError, SyntaxError):
                return False
            return isinstance(goal, list) and len(goal) <= 3 and \
                all(abs(a - b) <= 1e-12 for a, b in zip(goal + [0.0] * (3 - len(goal)), coords + [0.0] * (3 - len(coords))))

        def on_diag(msg) -> None:
            # an answer is fresh: the node republishes all its statuses once a second (the
            # last goal's answer among them, with its own 'mechanism' status), answers go out
            # on their own
            fresh = not any(s.name == f"{kin}: mechanism" for s in msg.status)
            if sent["yes"] and fresh:
                for s in msg.status:
                    if s.name == f"{kin}: goal" and (this_goal(status_values(s)) or level_name(s.level) == "ERROR"):
                        answers.append(s)

        def on_applied(msg) -> None:
            if sent["yes"] and this_goal({"goal": repr([msg.point.x, msg.point.y, msg.point.z][: len(coords)])}):
                applied.append(msg)
        diag = node.create_subscription(topics.DIAGNOSTICS.msg_class, topics.DIAGNOSTICS.name, on_diag, topics.DIAGNOSTICS.qos)
        record = node.create_subscription(topics.APPLIED_GOAL.msg_class, topics.APPLIED_GOAL.name, on_applied,
                                          topics.APPLIED_GOAL.qos)
        pub = node.create_publisher(topics.GOAL.msg_class, topics.GOAL.name, topics.GOAL.qos)
        deadline = time.monotonic() + args.wait

        def ready() -> bool:
            return (matched_with(node, pub, topics.GOAL.name, kin) and matched_with(node, diag, topics.DIAGNOSTICS.name, kin)
                    and matched_with(node, record, topics.APPLIED_GOAL.name, kin))
        while not ready() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        if not ready():
            print(f"cableloop goal: no kinematics node ({kin}) matched on {topics.GOAL.name} in domain {domain} "
                  f"within {args.wait:g} s", file=sys.stderr)
            return 1
        sent["yes"] = True
        pub.publish(point_stamped(coords, "world", 0))
        deadline = time.monotonic() + args.wait
        while not answers and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        node.destroy_node()
        if not answers:
            seen = "it was applied (on /cableloop/applied/goal) but no status came" if applied else "it was not applied"
            print(f"published goal {coords}; the kinematics node did not answer within {args.wait:g} s ({seen})",
                  file=sys.stderr)
            return 1
        level = level_name(answers[0].level)
        print(f"goal {coords}: {level}: {answers[0].message}")
        return 0 if level == "OK" else 1
    finally:
        rclpy.shutdown(context=ctx)


# ----------------------------------------------------------------------------- teleop
def cmd_teleop(args: argparse.Namespace) -> int:
    from .teleop import run_teleop
    return run_teleop(args)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="cableloop", description="cable-loop-driven parallel mechanisms: "
                    "ROS 2 suite, MuJoCo simulator and thesis analyses")
    parser.add_argument("--version", action="version", version=f"cableloop {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="the main job: drive the simulated robot through goals, record, summarise")
    add_suite_options(run)
    run.add_argument("--goals", default="circle",
                     help="circle | square | calibration (poses with dwells, for cableloop calibrate) | FILE.csv | "
                          "none (teleop only) | BAG (replay a run's inputs)")
    run.add_argument("--duration", type=positive_seconds, metavar="S",
                     help="simulated seconds, > 0 (default: the goal schedule + 2 s)")
    speed = run.add_mutually_exclusive_group()
    speed.add_argument("--real-time", action="store_true", help="pace the simulation to the wall clock (default)")
    speed.add_argument("--fast", action="store_true", help="lock-step, as fast as possible, reproducible")
    run.add_argument("--layout", choices=("driver-process", "in-process"), default="driver-process",
                     help="real time: the simulated robot (driver) in its own process, as hardware would be "
                          "(default), or every node in this one (lock-step always runs in process)")
    run.add_argument("--figure", help="summary figure path (default: summary.png in the bag directory; "
                                      "with --no-bag, no figure unless given)")
    run.add_argument("--fail-on", choices=("error", "warn"),
                     help=f"exit {FAIL_ON_EXIT} if any status reached this level (or worse) during the run")
    run.set_defaults(func=cmd_run)

    goal = sub.add_parser("goal", help="publish one goal to a running suite")
    goal.add_argument("x", type=float)
    goal.add_argument("y", type=float)
    goal.add_argument("z", type=float, nargs="?")
    add_domain_option(goal)
    goal.add_argument("--wait", type=positive_seconds, default=10.0,
                      help="seconds to wait for the kinematics node to be discovered and to answer (default 10; "
                           "it returns as soon as it has the answer)")
    goal.set_defaults(func=cmd_goal)

    tel = sub.add_parser("teleop", help="keyboard teleoperation (publishes /cableloop/goal_twist)")
    add_suite_options(tel)
    tel.add_argument("--attach", action="store_true", help="drive a suite already running (do not start one)")
    tel.add_argument("--speed", type=float, default=0.05, help="teleop speed, m/s")
    tel.set_defaults(func=cmd_teleop)

    import importlib
    import importlib.util
    for module in ("cableloop_ros.config_cli", "cableloop_ros.bag.cli", "cableloop_ros.sim_cli",
                   "cableloop_ros.analysis_cli", "cableloop_ros.live_view", "cableloop_ros.campaign_cli",
                   "cableloop_ros.calibrate_cli"):
        if importlib.util.find_spec(module) is not None:  # each area adds its own subcommands
            importlib.import_module(module).register_cli(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except UsageError as exc:
        print(f"cableloop {args.command}: error: {exc}", file=sys.stderr)
        return USAGE_EXIT
    except CableloopError as exc:
        print(f"cableloop {args.command}: error: {exc}", file=sys.stderr)
        return USAGE_EXIT if isinstance(exc, AsBuiltError) else 1  # an as-built file is part of the command line
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # `cableloop ... | head`: the reader left; no traceback at exit either
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
