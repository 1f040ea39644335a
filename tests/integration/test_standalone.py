"""The suite's set-up paths besides the fixture: parameter files, each node run as its own
process (``python -m cableloop_ros.<node>``), and the host-wide ROS domain leases."""
from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cableloop_ros.suite import DomainLease, Suite, SuiteConfig, SuiteError, params_file_mechanism

PARAMS = Path(__file__).resolve().parents[2] / "config" / "params" / "suite.yaml"


def write_params(tmp_path, text: str) -> Path:
    path = tmp_path / "params.yaml"
    path.write_text(text)
    return path


def test_the_shipped_parameter_file_names_the_default_mechanism():
    assert params_file_mechanism(PARAMS) == ("planar_symmetric", {})


def test_mechanism_overrides_in_a_parameter_file_reach_every_node(tmp_path):
    path = write_params(tmp_path, PARAMS.read_text().replace(
        "    mechanism: planar_symmetric", "    mechanism: planar_symmetric\n    preload: 30.0\n    stiffness: 0.0"))
    with Suite(SuiteConfig(params_file=str(path), mode="lockstep")) as suite:
        assert suite.mech.preload == 30.0 and suite.mech.stiffness == 0.0
        for kind in ("kinematics", "driver", "monitor"):
            assert suite[kind].mech.preload == 30.0
        suite.drain(0.05)
        suite.advance(0.1)
        assert list(suite["kinematics"].last_setpoint.spring_forces) == [30.0, 30.0]
    # the caller's overrides win over the file's
    with Suite(SuiteConfig(params_file=str(path), overrides={"preload": 20.0}, mode="lockstep")) as suite:
        assert suite.mech.preload == 20.0 and suite.mech.stiffness == 0.0


@pytest.mark.parametrize("text, words", [
    ("cableloop_driver:\n  ros__parameters:\n    preload: 3.0\n", ["cableloop_driver.ros__parameters.preload", "/**"]),
    ("/**:\n  ros__parameters: [1, 2\n", ["params.yaml", "YAML"]),
    ("- 1\n", ["params.yaml", "mapping"]),
    ("/**:\n  parameters: {}\n", ["ros__parameters"]),
])
def test_a_bad_parameter_file_is_a_clear_error(tmp_path, text, words):
    path = write_params(tmp_path, text)
    with pytest.raises(SuiteError) as err:
        Suite(SuiteConfig(params_file=str(path), mode="lockstep"))
    for word in words:
        assert word in str(err.value)


def test_run_with_a_missing_parameter_file_fails_cleanly(tmp_path, domain_id):
    out = subprocess.run([sys.executable, "-m", "cableloop_ros.cli", "run", "--params", str(tmp_path / "no.yaml"),
                          "--no-bag", "--domain-id", str(domain_id)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 1 and "does not exist" in out.stderr and "Traceback" not in out.stderr


def test_each_node_runs_as_its_own_process(tmp_path, domain_id):
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    procs, logs = [], []
    try:
        for module, extra in (("driver_node", []), ("kinematics_node", ["-p", "use_sim_time:=true"]),
                              ("monitor_node", ["-p", "use_sim_time:=true"])):
            logs.append(open(tmp_path / f"{module}.log", "w"))
            procs.append(subprocess.Popen([sys.executable, "-m", f"cableloop_ros.{module}", "--ros-args",
                                           "--params-file", str(PARAMS), *extra], env=env,
                                          stdout=logs[-1], stderr=subprocess.STDOUT))
        time.sleep(4.0)
        assert all(p.poll() is None for p in procs), [(tmp_path / f"{m}.log").read_text() for m in
                                                      ("driver_node", "kinematics_node", "monitor_node")]
        out = subprocess.run([sys.executable, "-m", "cableloop_ros.cli", "goal", "0.05", "0.02", "--domain-id", str(domain_id),
                              "--wait", "15"], capture_output=True, text=True, timeout=120, env=env)
        assert out.returncode == 0 and "OK: following goal" in out.stdout, out.stdout + out.stderr
    finally:
        for p, sig in zip(procs, (signal.SIGINT, signal.SIGTERM, signal.SIGINT)):  # both stop a node cleanly
            if p.poll() is None:
                p.send_signal(sig)
        codes = []
        for p in procs:
            try:
                codes.append(p.wait(timeout=20))
            except subprocess.TimeoutExpired:
                p.kill()  # never leave a process behind; the assertion below shows its log
                codes.append(p.wait())
        for log in logs:
            log.close()
    logs_text = {m: (tmp_path / f"{m}.log").read_text() for m in ("driver_node", "kinematics_node", "monitor_node")}
    assert codes == [0, 0, 0], logs_text
    for name, text in logs_text.items():
        assert "Traceback" not in text, (name, text)


STUCK_NODE = """
import sys, time
from rclpy.node import Node
from cableloop_ros.spin import run_single_node

class Stuck(Node):
    def __init__(self, **kw):
        super().__init__("stuck", **kw)
        self.create_timer(0.05, self.block)

    def block(self):
        print("blocking", flush=True)
        time.sleep(60)

run_single_node(Stuck, [sys.argv[0]])
"""


@pytest.mark.parametrize("second, code", [(signal.SIGTERM, -signal.SIGTERM), (signal.SIGINT, 0)])
def test_a_second_signal_stops_a_node_stuck_in_a_callback(tmp_path, second, code, domain_id):
    """The first signal asks the spin loop to stop, which a callback that never returns would
    ignore; the second one acts at once (SIGTERM: the default action; SIGINT: KeyboardInterrupt)."""
    script = tmp_path / "stuck.py"
    script.write_text(STUCK_NODE)
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    proc = subprocess.Popen([sys.executable, str(script)], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 60)  # never hang the suite on a dead start
        assert ready and proc.stdout.readline().strip() == "blocking"
        proc.send_signal(signal.SIGINT)
        time.sleep(0.5)
        assert proc.poll() is None  # still inside the callback
        proc.send_signal(second)
        assert proc.wait(timeout=10) == code
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()


def test_domain_leases_are_unique_on_the_host():
    lease = DomainLease()
    try:
        other = subprocess.run([sys.executable, "-c", "from cableloop_ros.suite import DomainLease; "
                                "print(DomainLease().domain_id)"], capture_output=True, text=True, timeout=60)
        assert other.returncode == 0, other.stderr
        assert int(other.stdout) != lease.domain_id
        second = DomainLease()
        assert second.domain_id != lease.domain_id
        second.release()
    finally:
        lease.release()
