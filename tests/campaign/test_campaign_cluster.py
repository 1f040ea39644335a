"""Campaigns on Dask give the serial results exactly: on a LocalCluster of 2 workers, on a cluster
of separate ``dask scheduler`` / ``dask worker`` processes over TCP on localhost (started and
stopped here), and with a worker killed mid-campaign (Dask reassigns its tasks; every task is
stored once). Timing-sensitive (processes, a kill while tasks run): in the Makefile's SERIAL_TESTS."""
from __future__ import annotations

import copy
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from campaign_helpers import MIXED, assert_same_results, write_spec
from cableloop_sim.campaign import run_campaign

DASK = str(Path(sys.executable).with_name("dask"))


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The reference: the mixed campaign run serially in this process."""
    d = tmp_path_factory.mktemp("serial")
    spec = write_spec(d, MIXED)
    run_campaign(spec, d / "out", workers=0, progress=None, figures=False)
    return d / "out"


class Cluster:
    """A ``dask scheduler`` on a free port of 127.0.0.1 (its address from --scheduler-file) and
    ``dask worker`` processes, each in its own process group (so one can be killed whole)."""

    def __init__(self, tmp: Path):
        self.tmp, self.workers, self.logs = tmp, [], []
        self.file = tmp / "scheduler.json"
        self.scheduler = self._spawn([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                      "--scheduler-file", str(self.file)], "scheduler")
        deadline = time.monotonic() + 60
        while not self.file.is_file() or not self.file.read_text().strip():
            assert self.scheduler.poll() is None, self.log("scheduler")
            assert time.monotonic() < deadline, "the scheduler did not start in 60 s"
            time.sleep(0.1)
        self.address = json.loads(self.file.read_text())["address"]
        assert self.address.startswith("tcp://127.0.0.1:")

    def _spawn(self, cmd: list[str], name: str) -> subprocess.Popen:
        log = open(self.tmp / f"{name}.log", "w")
        self.logs.append(log)
        return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True, cwd=self.tmp)

    def log(self, name: str) -> str:
        return (self.tmp / f"{name}.log").read_text()[-3000:]

    def add_worker(self) -> subprocess.Popen:
        n = len(self.workers)
        w = self._spawn([DASK, "worker", "--scheduler-file", str(self.file), "--nworkers", "1", "--nthreads", "1",
                         "--host", "127.0.0.1", "--no-dashboard", "--name", f"w{n}"], f"worker{n}")
        self.workers.append(w)
        return w

    @staticmethod
    def kill(proc: subprocess.Popen) -> None:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)

    def stop(self) -> None:
        for p in self.workers + [self.scheduler]:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in self.workers + [self.scheduler]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.kill(p)
        for log in self.logs:
            log.close()


@pytest.fixture
def cluster(tmp_path):
    c = Cluster(tmp_path)
    yield c
    c.stop()


def test_a_local_cluster_of_two_workers_gives_the_serial_results(tmp_path, serial):
    spec = write_spec(tmp_path, MIXED)
    run = run_campaign(spec, tmp_path / "out", workers=2, progress=None, figures=False)
    assert run.engine == "Dask LocalCluster of 2 worker processes" and run.reused == 0
    assert_same_results(serial, run.out)


def test_a_scheduler_and_a_worker_over_tcp_give_the_serial_results(tmp_path, serial, cluster):
    cluster.add_worker()
    spec = write_spec(tmp_path, MIXED)
    run = run_campaign(spec, tmp_path / "out", scheduler=cluster.address, workers=1, progress=None, figures=False)
    assert run.engine == f"Dask cluster {cluster.address} (1 workers)"
    assert_same_results(serial, run.out)


def test_a_worker_killed_mid_campaign_loses_and_duplicates_nothing(tmp_path, serial, cluster):
    """Two workers; once a few tasks are stored, one worker is killed (SIGKILL, nanny and all)
    while tasks are in flight. The campaign (the CLI, another process) completes on the other
    with the serial results, every task stored exactly once, no partial file left."""
    cluster.add_worker()
    victim = cluster.add_worker()
    spec = write_spec(tmp_path, MIXED)
    out = tmp_path / "out"
    total = len(list((serial / "tasks").iterdir()))
    cli = subprocess.Popen([sys.executable, "-m", "cableloop_ros.cli", "campaign", str(spec), "--scheduler",
                            cluster.address, "--workers", "2", "--out", str(out)],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 240
        while not (out / "tasks").is_dir() or len(list((out / "tasks").glob("*.*"))) < 2:
            assert cli.poll() is None, cli.stdout.read()
            assert time.monotonic() < deadline, "no task finished in 240 s"
            time.sleep(0.05)
        stored_at_kill = len([p for p in (out / "tasks").iterdir() if not p.name.startswith(".")])
        cluster.kill(victim)
        output, _ = cli.communicate(timeout=300)
    finally:
        if cli.poll() is None:
            cli.kill()
    assert cli.returncode == 0, output
    assert stored_at_kill < total  # the kill came mid-campaign
    assert victim.returncode is not None
    files = sorted(p.name for p in (out / "tasks").iterdir())
    assert len(files) == total and not [f for f in files if f.startswith(".")]
    assert_same_results(serial, out)


def test_an_unreachable_scheduler_is_one_line(tmp_path, capsys):
    import socket
    from cableloop_ros.cli import main
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    spec = copy.deepcopy(MIXED)
    spec.pop("trajectories")
    path = write_spec(tmp_path, spec)
    assert main(["campaign", str(path), "--scheduler", f"tcp://127.0.0.1:{port}", "--quiet",
                 "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and f"cannot reach the Dask scheduler at tcp://127.0.0.1:{port}" in err


def test_design_on_a_local_cluster_is_the_design_in_process(tmp_path, capsys):
    """``cableloop design --workers 2`` evaluates each generation on a LocalCluster and finds what
    the same generation-by-generation search finds in this process (``--workers 0``)."""
    from cableloop_ros.cli import main
    common = ["design", "--payload", "4", "4", "--max-actuator-force", "30", "--grid", "11", "--final-grid", "15",
              "--maxiter", "2", "--popsize", "3", "--quiet"]
    assert main(common + ["--workers", "0", "--out", str(tmp_path / "serial")]) == 0
    assert main(common + ["--workers", "2", "--out", str(tmp_path / "cluster")]) == 0
    a, b = (json.loads((tmp_path / d / "design_planar_symmetric.json").read_text()) for d in ("serial", "cluster"))
    assert a == b and a["evaluations"] > 6
