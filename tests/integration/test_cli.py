"""The ``cableloop`` command line as a user runs it: run (summary, figure, bag), SIGTERM and
SIGKILL shutdown, goal, teleop in a terminal, and clean errors."""
from __future__ import annotations

import os
import pty
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cableloop_ros.bag.info import bag_info
from cableloop_ros.bag.reader import iter_decoded
from msgs_py import topics

CLI = [sys.executable, "-m", "cableloop_ros.cli"]


def cli(*args: str, timeout: float = 240, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=timeout, **kw)


def test_run_prints_a_summary_writes_a_figure_and_records_a_bag(tmp_path, domain_id):
    goals = tmp_path / "goals.csv"
    goals.write_text("t,x,y\n0.1,0.1,0.05\n1.5,-0.05,0.1\n")
    out = cli("run", "--fast", "--goals", str(goals), "--duration", "3", "--bag", str(tmp_path), "--run-id", "r1",
              "--domain-id", str(domain_id))
    assert out.returncode == 0, out.stderr
    for words in ("tracking error", "lowest tension", "slack events        0", "bag"):
        assert words in out.stdout
    bag = tmp_path / "r1"
    assert (bag / "summary.png").stat().st_size > 10_000
    info = bag_info(bag)
    assert info.mechanism == "planar_symmetric" and not info.cut_short
    counts = {t.name: t.message_count for t in info.topics}
    assert counts[topics.GOAL.name] == 2 and counts[topics.SLIDER_SETPOINTS.name] >= 700
    meta = info.run_metadata
    saved = tmp_path / "from_bag.yaml"  # the mechanism travels with the run: it loads back from the bag
    saved.write_text(meta["mechanism_config"])
    from cableloop_sim import load_mechanism
    again = load_mechanism(saved)
    assert again.config.sections == load_mechanism("planar_symmetric").config.sections
    assert "software_version" in meta and "cableloop_driver" in meta["params_file"]
    rms = float(out.stdout.split("rms ")[1].split(" mm")[0])
    assert rms < 2.0


def test_run_rejects_a_bad_goal_file_and_mechanism_cleanly(tmp_path, domain_id):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,y\n0.1,nan,0.0\n")
    out = cli("run", "--fast", "--goals", str(bad), "--no-bag", "--domain-id", str(domain_id))
    assert out.returncode == 1 and "finite" in out.stderr and "Traceback" not in out.stderr
    out = cli("run", "--mechanism", "no_such_robot", "--no-bag", "--domain-id", str(domain_id))
    assert out.returncode == 1 and "unknown mechanism 'no_such_robot'" in out.stderr and "Traceback" not in out.stderr
    out = cli("run", "--set", "preload=-3", "--no-bag", "--domain-id", str(domain_id))
    assert out.returncode == 1 and "springs.preload" in out.stderr


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_shuts_run_down_cleanly_and_closes_the_bag(tmp_path, sig, domain_id):
    proc = subprocess.Popen([*CLI, "run", "--goals", "circle", "--duration", "120", "--bag", str(tmp_path),
                             "--run-id", "sig", "--domain-id", str(domain_id)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    bag = tmp_path / "sig"
    banner = proc.stdout.readline()  # printed once the suite is running (however loaded the machine)
    assert banner.startswith("cableloop run:"), banner
    time.sleep(3.0)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    # stopped before its duration: 128 + N as shells report it (130 Ctrl-C, 143 SIGTERM), no traceback
    assert proc.returncode == 128 + sig, err
    assert "Traceback" not in err
    assert "tracking error" in out  # the summary is still printed
    assert (bag / "summary.png").is_file()
    info = bag_info(bag)
    assert not info.cut_short, info.problems
    assert {t.name: t.message_count for t in info.topics}[topics.CABLE_TENSIONS.name] > 300


def test_sigkill_of_the_suite_still_leaves_a_closed_bag(tmp_path, domain_id):
    """The recorder is its own process: when the suite dies it finishes the bag."""
    proc = subprocess.Popen([*CLI, "run", "--goals", "circle", "--duration", "120", "--bag", str(tmp_path),
                             "--run-id", "kill", "--domain-id", str(domain_id)], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    bag = tmp_path / "kill"
    banner = proc.stdout.readline()  # printed once the suite is running
    assert banner.startswith("cableloop run:"), banner
    time.sleep(3.0)
    proc.kill()
    proc.wait(timeout=10)
    proc.stdout.close()
    deadline = time.monotonic() + 30
    while bag_info(bag).cut_short and time.monotonic() < deadline:
        time.sleep(0.5)
    info = bag_info(bag)
    assert not info.cut_short
    n = sum(1 for _ in iter_decoded(bag, topics=[topics.EE_POSITION.name]))
    assert n > 300


def test_goal_command_reaches_a_running_suite(cableloop_suite_factory, lease_domain):
    h = cableloop_suite_factory(mode="realtime")
    out = cli("goal", "0.1", "-0.05", "--domain-id", str(h.suite.domain_id), timeout=60)
    assert out.returncode == 0, out.stderr
    assert "OK: following goal (0.1, -0.05)" in out.stdout
    h.wait_until(lambda: np.allclose(h.target(), [0.1, -0.05], atol=1e-9), timeout=20.0, what="the goal")
    out = cli("goal", "0.4", "0.0", "--domain-id", str(h.suite.domain_id), timeout=60)  # outside the footprint
    assert out.returncode == 1 and "WARN" in out.stdout and "outside the footprint" in out.stdout
    out = cli("goal", "0.1", "-0.05", "--domain-id", str(lease_domain()), "--wait", "1", timeout=60)
    assert out.returncode == 1 and "no kinematics node" in out.stderr


def test_teleop_in_a_terminal_publishes_twists_from_keys(cableloop_suite_factory):
    h = cableloop_suite_factory(mode="realtime")
    master, slave = pty.openpty()
    proc = subprocess.Popen([*CLI, "teleop", "--attach", "--domain-id", str(h.suite.domain_id), "--speed", "0.04"],
                            stdin=slave, stdout=slave, stderr=slave, close_fds=True)
    os.close(slave)
    output = b""

    def read_for(seconds: float) -> None:
        nonlocal output
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            r, _, _ = select.select([master], [], [], 0.05)
            if r:
                try:
                    output += os.read(master, 4096)
                except OSError:
                    return
    def read_until(text: bytes, timeout: float) -> None:
        end = time.monotonic() + timeout
        while text not in output and time.monotonic() < end and proc.poll() is None:
            read_for(0.1)
    try:
        # keys typed before teleop puts the terminal in cbreak mode are discarded by it (as in a
        # real terminal), and its start-up takes seconds on a loaded host: type once the key
        # help, printed after the terminal is set up, is there
        read_until(b"w/s", 90.0)
        read_for(0.5)
        start = h.target().copy()
        os.write(master, b"d")  # +x
        # 20 mm at 0.04 m/s is 0.5 s of simulation; on a host that cannot keep real time the
        # driver holds its clock for the controller (max_setpoint_lag), so wait in simulated time
        end = time.monotonic() + 15.0
        while h.target()[0] - start[0] <= 0.025 and time.monotonic() < end:
            read_for(0.1)
        moved = h.target().copy()
        os.write(master, b" ")  # stop
        read_for(0.8)
        os.write(master, b"q")
        proc.wait(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    assert proc.returncode == 0, output.decode(errors="replace")
    assert b"w/s" in output  # the key help was shown
    assert moved[0] - start[0] > 0.02 and abs(moved[1] - start[1]) < 1e-3
    twists = h.probe.messages(topics.GOAL_TWIST.name)
    assert any(abs(m.twist.linear.x - 0.04) < 1e-12 for m in twists)


def test_sim_export_xml_and_bag_commands(tmp_path):
    out = cli("sim", "export-xml", "--mechanism", "spatial_symmetric", "--out", str(tmp_path / "m.xml"), timeout=120)
    assert out.returncode == 0, out.stderr
    import mujoco
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "m.xml"))
    assert model.ntendon >= 6
    sample = Path(__file__).resolve().parents[2] / "bags" / "samples" / "planar_symmetric_sample"
    out = cli("bag", "info", str(sample), timeout=120)
    assert out.returncode == 0 and "planar_symmetric" in out.stdout
    out = cli("bag", "export", str(sample), "--csv", str(tmp_path / "csv"), timeout=120)
    assert out.returncode == 0 and (tmp_path / "csv").is_dir() and any((tmp_path / "csv").iterdir())
    out = cli("bag", "info", str(tmp_path), timeout=120)
    assert out.returncode == 1 and "Traceback" not in out.stderr
