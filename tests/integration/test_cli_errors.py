"""Off the happy path of the command line (issue 9 section 6): each bad command line is one line
naming the problem, exit 2 (usage) or 1 (a bad file's contents), checked before anything starts;
--no-bag writes no file; teleop --run-id names its bag; goal-file headers are honoured; a
signal ends a run with 128 + N after its summary; MuJoCo's log stays out of the checkout."""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cableloop_ros.cli import main
from cableloop_ros.cli_common import MAX_DOMAIN_ID

ROOT = Path(__file__).resolve().parents[2]
CLI = [sys.executable, "-m", "cableloop_ros.cli"]


def cli(*args: str, timeout: float = 240, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=timeout, **kw)


def run_main(capsys, *argv: str) -> tuple[int, str, str]:
    """The CLI in this process (fast: nothing starts for these): exit code, stdout, stderr."""
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    return int(code), out, err


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "soon"])
def test_a_duration_that_is_not_a_positive_number_is_a_usage_error(capsys, value):
    code, _, err = run_main(capsys, "run", "--no-bag", "--duration", value)
    line = one_line(err)
    assert code == 2 and "--duration" in line and value in line


def test_bag_directories_that_cannot_hold_a_bag(capsys, tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    for bag, why in [("/proc/x", "cannot create"), (str(afile), "is a file"), ("/dev/null", "not a directory"),
                     (str(afile / "sub"), "cannot create")]:
        code, _, err = run_main(capsys, "run", "--bag", bag)
        line = one_line(err)
        assert code == 2 and f"--bag {bag}" in line and why in line, line


def test_an_existing_run_id_is_refused_before_anything_starts(capsys, tmp_path):
    old = tmp_path / "r1"
    old.mkdir()
    (old / "metadata.yaml").write_text("kept")
    code, _, err = run_main(capsys, "run", "--bag", str(tmp_path), "--run-id", "r1")
    line = one_line(err)
    assert code == 2 and "--run-id r1" in line and "already exists" in line
    assert (old / "metadata.yaml").read_text() == "kept" and sorted(p.name for p in old.iterdir()) == ["metadata.yaml"]
    code, _, err = run_main(capsys, "run", "--bag", str(tmp_path), "--run-id", "../up")
    assert code == 2 and "--run-id" in one_line(err)


def test_an_unwritable_figure_is_refused_before_the_run(capsys, tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    for figure, why in [("/proc/summary.png", "cannot be written"), (str(afile / "f.png"), "not a directory"),
                        (str(tmp_path), "is a directory"), (str(tmp_path / "f.xyz"), "unknown image format")]:
        t0 = time.monotonic()
        code, _, err = run_main(capsys, "run", "--bag", str(tmp_path / "bags"), "--run-id", "r", "--figure", figure)
        line = one_line(err)
        assert code == 2 and f"--figure {figure}" in line and why in line, line
        assert time.monotonic() - t0 < 5.0  # before the run, not after it
    assert not (tmp_path / "bags" / "r").exists()  # no bag was started


def test_domain_ids_outside_the_dds_port_range_are_usage_errors(capsys, monkeypatch):
    for value in (str(MAX_DOMAIN_ID + 1), "300", "-1", "x"):
        code, _, err = run_main(capsys, "run", "--no-bag", "--domain-id", value)
        assert code == 2 and "--domain-id" in one_line(err)
    code, _, err = run_main(capsys, "goal", "0.1", "0", "--domain-id", "300")
    assert code == 2 and "--domain-id" in one_line(err)
    monkeypatch.setenv("ROS_DOMAIN_ID", "300")
    code, _, err = run_main(capsys, "run", "--no-bag")
    assert code == 2 and "ROS_DOMAIN_ID" in one_line(err)
    code, _, err = run_main(capsys, "replay", "nowhere")  # checked before the bag is opened
    assert code == 2 and "ROS_DOMAIN_ID" in one_line(err)
    monkeypatch.delenv("ROS_DOMAIN_ID")
    code, _, err = run_main(capsys, "replay", "nowhere", "--domain-id", "300")
    assert code == 2 and "--domain-id" in one_line(err)
    from cableloop_ros.cli import build_parser
    assert build_parser().parse_args(["run", "--domain-id", str(MAX_DOMAIN_ID)]).domain_id == MAX_DOMAIN_ID


@pytest.mark.parametrize("value", ["0", "-2", "nan", "inf", "fast"])
def test_a_replay_rate_that_is_not_a_positive_number_is_a_usage_error(capsys, value):
    code, _, err = run_main(capsys, "replay", "nowhere", "--rate", value)
    assert code == 2 and "--rate" in one_line(err)


def test_a_goal_file_that_is_not_utf8_is_one_line_and_starts_nothing(tmp_path, domain_id):
    bad = tmp_path / "goals.csv"
    bad.write_bytes("t,x,y\n0.5,0.1,0.05\n# caf\u00e9\n".encode("latin-1"))
    out = cli("run", "--fast", "--goals", str(bad), "--bag", str(tmp_path / "bags"), "--domain-id", str(domain_id),
              timeout=120)
    line = one_line(out.stderr)
    assert out.returncode == 1 and str(bad) in line and "UTF-8" in line
    assert not any((tmp_path / "bags").iterdir())  # refused before a bag was opened


def test_goal_file_headers_are_honoured_or_refused(tmp_path):
    from cableloop_ros.goals import from_csv
    from cableloop_sim import InputError, load_mechanism
    mech = load_mechanism("planar_symmetric")
    f = tmp_path / "g.csv"
    f.write_text("x,y,t\n0.10,0.05,0.5\n-0.10,0.00,2.0\n")
    got = from_csv(mech, f)
    assert [t for t, _ in got] == [0.5, 2.0]
    assert np.allclose([g for _, g in got], [[0.10, 0.05], [-0.10, 0.0]])
    f.write_text("# comment\nT [s], Y [m], X [m]\n1.0,0.02,0.03\n")
    (t, g), = from_csv(mech, f)
    assert t == 1.0 and np.allclose(g, [0.03, 0.02])
    f.write_text("0.5,0.1,0.05\n")  # no header: t, x, y
    (t, g), = from_csv(mech, f)
    assert t == 0.5 and np.allclose(g, [0.1, 0.05])
    for header in ("a,b,c", "t,x", "t,x,z", "t,x,y,y"):
        f.write_text(f"{header}\n0.5,0.1,0.05\n")
        with pytest.raises(InputError, match="does not name the columns t, x, y"):
            from_csv(mech, f)
    spatial = load_mechanism("spatial_symmetric")
    f.write_text("z,t,x,y\n0.01,0.5,0.02,0.03\n")
    (t, g), = from_csv(spatial, f)
    assert t == 0.5 and np.allclose(g, [0.02, 0.03, 0.01])


def test_no_bag_writes_no_file_unless_a_figure_is_asked_for(tmp_path, domain_id):
    work = tmp_path / "work"
    work.mkdir()
    out = cli("run", "--fast", "--duration", "0.5", "--no-bag", "--domain-id", str(domain_id), cwd=work)
    assert out.returncode == 0, out.stderr
    assert list(work.iterdir()) == [] and "figure" not in out.stdout
    fig = tmp_path / "figs" / "run.png"
    out = cli("run", "--fast", "--duration", "0.5", "--no-bag", "--figure", str(fig), "--domain-id", str(domain_id),
              cwd=work)
    assert out.returncode == 0, out.stderr
    assert fig.stat().st_size > 10_000 and f"figure              {fig}" in out.stdout
    assert list(work.iterdir()) == []


def test_teleop_records_under_its_run_id(tmp_path, domain_id):
    from cableloop_ros.bag.info import bag_info
    proc = subprocess.Popen([*CLI, "teleop", "--bag", str(tmp_path), "--run-id", "my_teleop", "--domain-id",
                             str(domain_id)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        deadline = time.monotonic() + 60
        while not (tmp_path / "my_teleop" / "metadata.yaml").exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        time.sleep(1.0)
        out, err = proc.communicate(input="q", timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["my_teleop"]
    info = bag_info(tmp_path / "my_teleop")
    assert not info.cut_short and info.run_metadata["run_id"] == "my_teleop"
    assert f"recorded {tmp_path / 'my_teleop'}" in out
    code = subprocess.run([*CLI, "teleop", "--attach", "--run-id", "x"], capture_output=True, text=True, timeout=60)
    assert code.returncode == 2 and "--run-id" in one_line(code.stderr)


def test_a_closed_pipe_on_stdout_is_no_traceback():
    with subprocess.Popen([*CLI, "analyze", "--list"], stdout=subprocess.PIPE, stderr=subprocess.PIPE) as proc:
        proc.stdout.close()  # the reader is gone, as with `| head -1`
        err = proc.stderr.read().decode()
        proc.wait(timeout=60)
    assert "Traceback" not in err and "BrokenPipe" not in err, err
    assert proc.returncode == 128 + signal.SIGPIPE


def test_mujoco_log_goes_to_a_temporary_directory_not_the_checkout():
    import mujoco
    start = time.time()
    model = mujoco.MjModel.from_xml_string('<mujoco><worldbody><body><freejoint/><geom size="0.1"/>'
                                           '</body></worldbody></mujoco>')
    data = mujoco.MjData(model)
    data.qvel[:] = math.nan
    mujoco.mj_step(model, data)  # MuJoCo warns (unstable simulation) and logs to ./MUJOCO_LOG.TXT
    log = Path.cwd() / "MUJOCO_LOG.TXT"
    assert log.is_file() and "unstable" in log.read_text()
    assert ROOT not in Path.cwd().resolve().parents and Path.cwd().resolve() != ROOT
    stray = ROOT / "MUJOCO_LOG.TXT"
    assert not stray.exists() or os.path.getmtime(stray) < start


def test_a_signal_while_the_suite_starts_still_ends_in_a_summary(tmp_path, domain_id):
    """SIGTERM as soon as the recorder opened the bag (the nodes are still being created):
    the run stops cleanly, prints its (empty) summary and exits 143."""
    proc = subprocess.Popen([*CLI, "run", "--goals", "circle", "--duration", "120", "--bag", str(tmp_path),
                             "--run-id", "early", "--domain-id", str(domain_id)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not (tmp_path / "early" / "metadata.yaml").exists() and time.monotonic() < deadline:
        time.sleep(0.01)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "Traceback" not in err and "tracking error" in out


def test_the_summary_of_a_run_with_no_messages():
    from cableloop_ros.summary import RunStats
    from cableloop_sim import load_mechanism
    from cableloop_sim.supervision import SlackRule

    mech = load_mechanism("planar_symmetric")
    stats = RunStats(mech, SlackRule.for_mechanism(mech))
    text = stats.summary().text()
    assert "duration (sim)      0.00 s" in text and "slack events        0" in text
    data = stats.run_data()  # the figure of an empty run has empty series of the right width
    assert data.target.shape == (0, mech.dof) and data.tensions.shape == (0, len(mech.cable_names))
