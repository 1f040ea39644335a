"""Real time that says when it cannot keep up, and the real-time layout of ``cableloop run``
(the driver in its own process): stopped by SIGINT/SIGTERM it stops every child and closes its
bag; a killed driver process is reported and ends the run, never a hang (issue 15)."""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time

import pytest

from cableloop_ros.testing import start_suite
from cableloop_sim.supervision import PaceCheck


def test_the_pace_check_judges_the_achieved_factor_with_hysteresis():
    pace = PaceCheck(window=1.0)
    pace.set_target(1.0)  # a real-time driver at 1x
    for k in range(40):  # on time: 1 s of simulation per wall second
        pace.beat(k * 0.05, k * 0.05)
    assert pace.status(1.95) is None and abs(pace.achieved - 1.0) < 1e-9
    for k in range(40, 80):  # the host falls behind: half speed
        pace.beat(k * 0.05, 1.95 + (k - 39) * 0.025)
    st = pace.status(3.95)
    assert st.level == "WARN" and abs(st.values["achieved_rtf"] - 0.5) < 1e-9 and "0.50x real time" in st.message
    for k in range(80, 100):  # 0.93x: between warn and release, still WARN (hysteresis)
        pace.beat(k * 0.05, 2.95 + (k - 79) * 0.0465)
    assert pace.status(4.95).level == "WARN"
    for k in range(100, 140):  # on time again: clears
        pace.beat(k * 0.05, 4.0 + (k - 99) * 0.05)
    assert pace.status(6.95) is None
    pace.set_target(None)  # lock-step / fast: nothing judged
    pace.beat(5.0, 1.0)
    assert pace.status(6.0) is None


def _slow(driver, seconds: float):
    step = driver._step

    def slowed(n: int) -> None:
        time.sleep(seconds)
        step(n)
    return step, slowed


def test_a_slowed_real_time_driver_warns_with_its_achieved_factor_and_clears():
    # a target of 0.5x, which a 2-core host keeps (at 1x the in-process suite runs at 0.7-0.9x
    # there, and the monitor rightly WARNs before anything is slowed)
    handle = start_suite(mode="realtime", parameters={"driver": {"real_time_factor": 0.5}})
    try:
        drv = handle.suite["driver"]
        handle.wait_for_status("driver", "OK", timeout=10)
        step, slowed = _slow(drv, 0.020)  # 20 ms per 4 ms of simulation: 0.2x, under 0.9 x 0.5
        drv._step = slowed
        level, message = handle.wait_for_status("driver", "WARN", timeout=15)
        achieved = float(re.search(r"runs at ([0-9.]+)x real time", message).group(1))
        assert achieved < 0.9 * 0.5 and "(target 0.5x)" in message, message
        drv._step = step
        handle.wait_for_status("driver", "OK", timeout=15)
    finally:
        handle.suite.stop()


def _run(tmp_path, domain_id, *extra):
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    return subprocess.Popen([sys.executable, "-m", "cableloop_ros.cli", "run", "--duration", "60", "--domain-id",
                             str(domain_id), "--bag", str(tmp_path), "--run-id", "r1", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def _banner(proc) -> int:
    line = proc.stdout.readline()
    found = re.search(r"driver driver-process \(pid (\d+)\)", line)
    assert found, line + proc.stderr.read()
    return int(found.group(1))


def _gone(pid: int, within: float = 10.0) -> bool:
    end = time.monotonic() + within
    while time.monotonic() < end:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        try:  # a zombie is gone too
            with open(f"/proc/{pid}/stat") as fh:
                if fh.read().split(")")[-1].split()[0] == "Z":
                    return True
        except FileNotFoundError:
            return True
        time.sleep(0.1)
    return False


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_stopped_real_time_run_stops_its_driver_process_and_closes_the_bag(tmp_path, domain_id, sig, code):
    proc = _run(tmp_path, domain_id)
    try:
        pid = _banner(proc)
        time.sleep(3.0)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, err
    assert "tracking error" in out and "Traceback" not in err
    assert _gone(pid), "the driver process outlived the run"
    info = subprocess.run([sys.executable, "-m", "cableloop_ros.cli", "bag", "info", str(tmp_path / "r1")],
                          capture_output=True, text=True, timeout=120)
    assert info.returncode == 0 and "closed" in info.stdout, info.stdout + info.stderr


def test_a_killed_driver_process_is_reported_and_ends_the_run(tmp_path, domain_id):
    proc = _run(tmp_path, domain_id)
    try:
        pid = _banner(proc)
        time.sleep(3.0)
        os.kill(pid, signal.SIGKILL)
        out, err = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, err
    assert f"the driver process (pid {pid}) was killed by SIGKILL" in err, err
    assert "tracking error" in out  # the summary of the run up to the loss
    info = subprocess.run([sys.executable, "-m", "cableloop_ros.cli", "bag", "info", str(tmp_path / "r1")],
                          capture_output=True, text=True, timeout=120)
    assert info.returncode == 0 and "closed" in info.stdout, info.stdout + info.stderr
