"""``cableloop teleop``: keyboard teleoperation in a terminal, publishing ``/cableloop/goal_twist``.

Keys: w/s +-y, a/d -+x, r/f +-z (spatial), space or x stop, +/- speed, q quit. The current
velocity is re-sent at 20 Hz (the kinematics node stops 0.1 s after the last twist).
"""
from __future__ import annotations

import argparse
import os
import select
import sys
import time
from typing import Any

import numpy as np

KEYS = {"w": (0, 1.0), "s": (0, -1.0), "a": (0, -1.0), "d": (0, 1.0), "r": (0, 1.0), "f": (0, -1.0)}
AXIS = {"w": 1, "s": 1, "a": 0, "d": 0, "r": 2, "f": 2}
HELP = "w/s: +y/-y  a/d: -x/+x  r/f: +z/-z  space/x: stop  +/-: speed  q: quit"


class KeyMap:
    """Turns key presses into a velocity command of ``dof`` components."""

    def __init__(self, dof: int, speed: float):
        self.dof, self.speed = dof, float(speed)
        self.velocity = np.zeros(dof)
        self.quit = False

    def press(self, key: str) -> np.ndarray:
        if key in AXIS and AXIS[key] < self.dof:
            self.velocity = np.zeros(self.dof)
            self.velocity[AXIS[key]] = KEYS[key][1] * self.speed
        elif key in (" ", "x"):
            self.velocity = np.zeros(self.dof)
        elif key == "+":
            self.speed *= 1.25
            self.velocity *= 1.25
        elif key == "-":
            self.speed /= 1.25
            self.velocity /= 1.25
        elif key in ("q", "\x03", "\x04"):
            self.quit = True
            self.velocity = np.zeros(self.dof)
        return self.velocity.copy()


def run_teleop(args: argparse.Namespace) -> int:
    from cableloop_sim.config import parse_overrides

    from .cli_common import (UsageError, check_live_view, check_recording, default_params_file,
                             start_live_view, suite_domain_id)
    from .probe import Probe
    from .suite import Suite, SuiteConfig, install_signal_handlers

    record = not args.attach and not args.no_bag
    if args.attach and (args.run_id is not None or args.output is not None):
        raise UsageError("--run-id and -o name the bag: they need a suite that records (not --attach)")
    recording = None if args.attach else check_recording(args)
    check_live_view(args)
    nodes = [] if args.attach else ["kinematics", "driver", "monitor"] + (["recorder"] if record else [])
    suite = Suite(SuiteConfig(nodes=nodes, mechanism=args.mechanism, overrides=parse_overrides(args.set),
                              params_file=args.params or default_params_file(), mode="realtime",
                              domain_id=suite_domain_id(args), bag_dir=args.bag, run_id=args.run_id,
                              metadata={"goal_source": "teleop"},
                              recording=recording, as_built=None if args.attach else args.as_built))
    suite.start()
    view = None
    try:
        view = start_live_view(args, suite.domain_id, "teleop")
    except BaseException:
        suite.stop()
        raise
    probe = suite.add_node(Probe(context=suite.context))
    keys = KeyMap(suite.mech.dof, args.speed)
    suite.spin_background()
    _wait_for_kinematics(probe)
    install_signal_handlers(suite)
    tty = _RawTerminal() if sys.stdin.isatty() else None
    print(HELP, flush=True)
    try:
        last = 0.0
        while not keys.quit and not suite.stopping:
            key = _read_key(0.05)
            if key:
                keys.press(key)
            now = time.monotonic()
            if now - last >= 0.05:
                probe.publish_twist(keys.velocity)
                last = now
                ee = probe.latest.get("/cableloop/ee_position")
                if ee is not None:
                    sys.stdout.write(f"\r v = {np.round(keys.velocity, 3)} m/s   ee = "
                                     f"({ee.point.x:+.3f}, {ee.point.y:+.3f}, {ee.point.z:+.3f})   ")
                    sys.stdout.flush()
    finally:
        if tty is not None:
            tty.restore()
        print()
        bag = suite.bag_path
        if view is not None:
            view.close()
        suite.stop()
        if bag is not None:
            print(f"recorded {bag}")
    signum = getattr(suite, "stop_signal", None)
    return 0 if signum is None else 128 + int(signum)


def _wait_for_kinematics(probe: Any, timeout: float = 10.0) -> None:
    """Before the keys work: the twist publisher matched with the kinematics node (a new
    process's first messages are lost until discovery is done; with --attach the node is in
    another process)."""
    from msgs_py import topics

    from .client import matched_with
    publisher = probe._pubs[topics.GOAL_TWIST.name]
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if matched_with(probe, publisher, topics.GOAL_TWIST.name, "cableloop_kinematics"):
            return
        time.sleep(0.05)
    print(f"cableloop teleop: warning: no kinematics node on {topics.GOAL_TWIST.name} after "
          f"{timeout:g} s; keys are sent anyway", file=sys.stderr, flush=True)


def _read_key(timeout: float) -> str | None:
    ready, _, _ = select.select([sys.stdin], [], [], timeout)
    if not ready:
        return None
    ch = os.read(sys.stdin.fileno(), 1)
    return ch.decode(errors="ignore") if ch else "q"


class _RawTerminal:
    """cbreak mode for single-key reads; restored on exit."""

    def __init__(self) -> None:
        import termios
        import tty
        self.fd = sys.stdin.fileno()
        self.saved: Any = termios.tcgetattr(self.fd)
        tty.setcbreak(self.fd)

    def restore(self) -> None:
        import termios
        termios.tcsetattr(self.fd, termios.TCSADRAIN, self.saved)
