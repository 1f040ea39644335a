"""The wheel works outside the checkout (issue 17), as a user who installs the project into their
own environment uses it: build the wheel (``pip wheel --no-deps``), install it with the pinned
dependencies (constraints.txt) into a fresh virtual environment, then from a directory outside
the checkout: every shipped mechanism loads, ``cableloop run --fast --duration 3 --no-bag``
succeeds (writing no file), ``cableloop analyze --list`` lists every analysis, ``cableloop config``
shows the shipped files, and a user's test file using the ``cableloop_suite`` fixture passes.

``CABLELOOP_SMOKE_PYTHONS`` (interpreters, whitespace-separated) runs the smoke test on each of
them instead of this one (``make test-pythons``).
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
import time
import zipfile
from pathlib import Path

import pytest
from helpers import unavailable

ROOT = Path(__file__).resolve().parents[2]
CONSTRAINTS = ROOT / "constraints.txt"


def _pyproject() -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def _source_copy(dest: Path) -> Path:
    """What the build reads, copied away from the checkout (a stale build/ there could leak
    deleted files into the wheel, and the build must not depend on anything else in the tree)."""
    tool = _pyproject()["tool"]["setuptools"]
    mapped = tool.get("package-dir", {})
    tops = {mapped.get(p, p) for p in tool["packages"] if "." not in p}
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in ["pyproject.toml", "README.md", "LICENSE", *sorted(tops)]:
        src = ROOT / name
        (shutil.copytree(src, dest / name, ignore=ignore) if src.is_dir() else shutil.copy2(src, dest / name))
    return dest


def _run(cmd: list[str], timeout: float = 600, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=timeout, **kw)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> tuple[Path, str]:
    src = _source_copy(tmp_path_factory.mktemp("src"))
    out = tmp_path_factory.mktemp("dist")
    built = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", out, src])
    log = built.stdout + built.stderr
    if built.returncode != 0 and "No matching distribution found for setuptools" in log:
        unavailable("cannot build the wheel here: no setuptools>=77 for the isolated build (no package index)")
    assert built.returncode == 0, log[-3000:]
    (path,) = out.glob("cableloop-*.whl")
    return path, log


def _pythons() -> list[str]:
    listed = os.environ.get("CABLELOOP_SMOKE_PYTHONS", "").split()
    return listed or [sys.executable]


def test_the_wheel_holds_the_configs_license_and_metadata(wheel):
    path, log = wheel
    assert "deprecated" not in log.lower(), log  # e.g. project.license as a TOML table
    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
        meta_name = next(n for n in names if n.endswith(".dist-info/METADATA"))
        meta = zf.read(meta_name).decode()
        shipped = {f"cableloop_config/{p.relative_to(ROOT / 'config').as_posix()}"
                   for p in (ROOT / "config").rglob("*.yaml")}
        assert shipped and shipped <= names, sorted(shipped - names)
        assert not any(n.startswith("config/") for n in names)  # no top-level 'config' package
        # data files beside the code (not Python): every one the source tree has is in the wheel
        data = {p.relative_to(ROOT).as_posix() for package in ("cableloop_ros", "cableloop_sim", "msgs_py")
                for p in (ROOT / package).rglob("*") if p.is_file() and p.suffix in (".json", ".xml", ".yaml")}
        assert data and data <= names, sorted(data - names)
        license_file = next(n for n in names if n.endswith(".dist-info/licenses/LICENSE"))
        assert zf.read(license_file) == (ROOT / "LICENSE").read_bytes()
    assert "License-Expression: Apache-2.0" in meta
    assert "Project-URL:" in meta
    from cableloop_sim import __version__
    assert f"\nVersion: {__version__}\n" in meta


USER_TEST = '''
import rclpy.node
from geometry_msgs.msg import PointStamped


def test_my_client(cableloop_suite):
    node = rclpy.node.Node("my_client", context=cableloop_suite.context)
    goals = node.create_publisher(PointStamped, "/cableloop/goal", 10)
    seen = []
    node.create_subscription(PointStamped, "/cableloop/ee_position", seen.append, 10)
    cableloop_suite.add_node(node)
    cableloop_suite.wait_until(lambda: goals.get_subscription_count() > 0)
    goal = PointStamped()
    goal.header.frame_id = "world"
    goal.point.x = 0.12
    goals.publish(goal)
    cableloop_suite.advance(3.0)
    assert abs(seen[-1].point.x - 0.12) < 2e-3
    assert cableloop_suite.status("cable slack")[0] == "OK"
'''

CHECKS = '''
import importlib, json, pkgutil, sys
import cableloop_sim, cableloop_ros, msgs_py
from cableloop_sim import available_mechanisms, load_mechanism, shipped
root = sys.argv[1]
out = {"files": [m.__file__ for m in (cableloop_sim, cableloop_ros, msgs_py)],
       "config_dir": str(shipped.CONFIG_DIR), "mechanisms": available_mechanisms(), "loaded": {}}
for name in available_mechanisms():
    out["loaded"][name] = load_mechanism(name).dof
modules = []
for pkg in (cableloop_sim, cableloop_ros, msgs_py):
    for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
        importlib.import_module(info.name)
        modules.append(info.name)
out["modules"] = modules
print(json.dumps(out))
'''


def _source_modules() -> set[str]:
    names = set()
    for top in ("cableloop_sim", "cableloop_ros", "msgs_py"):
        for path in (ROOT / top).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            names.add(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names - {"cableloop_sim", "cableloop_ros", "msgs_py"}


def foreign_env() -> dict[str, str]:
    """This process's environment, fit for a *different* virtual environment's Python: without
    PYTHONPATH and the config override, and without what the ROS wheels' bootstrapper
    (``ros_wheels_bootstrapper.pth``) set when this interpreter started: its guard variable and
    the ``LD_LIBRARY_PATH`` entries inside this venv. Inherited, they make the other venv skip its
    own bootstrap and load *this* venv's ROS libraries (on Python 3.13 rclpy then cannot load its
    type support: "Could not import 'rosidl_typesupport_c' for package 'rcl_interfaces'")."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "CABLELOOP_CONFIG_DIR", "_ROS_WHEELS_BOOTSTRAP_COMPLETE")}
    prefix = os.path.realpath(sys.prefix)
    kept = [part for part in env.get("LD_LIBRARY_PATH", "").split(os.pathsep)
            if part and not os.path.realpath(part).startswith(prefix)]
    env.pop("LD_LIBRARY_PATH", None)
    if kept:
        env["LD_LIBRARY_PATH"] = os.pathsep.join(kept)
    return env


@pytest.mark.parametrize("python", _pythons())
def test_the_wheel_works_outside_the_checkout(wheel, python, tmp_path, domain_id):
    path, _ = wheel
    phases: list[tuple[str, float]] = []
    t0 = time.monotonic()
    venv = tmp_path / "venv"
    made = _run([python, "-m", "venv", "--without-pip", venv], timeout=120, env=foreign_env())
    assert made.returncode == 0, made.stderr
    vpy = venv / "bin" / "python"
    # pip of this environment installs into the new one (--python): no ensurepip, one pip cache.
    inst = _run([sys.executable, "-m", "pip", "--python", vpy, "install", "--quiet", "--no-compile",
                 "-c", CONSTRAINTS, f"{path}[test]"], timeout=1200, env=foreign_env())
    assert inst.returncode == 0, (inst.stdout + inst.stderr)[-3000:]
    phases.append(("venv + install", time.monotonic() - t0))

    work = tmp_path / "elsewhere"
    work.mkdir()
    env = foreign_env()
    env.update(MUJOCO_GL="egl", ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONDONTWRITEBYTECODE="1")
    cableloop = venv / "bin" / "cableloop"

    def run(*cmd, cwd=work, timeout=300):
        t0 = time.monotonic()
        done = _run(list(cmd), cwd=cwd, env=env, timeout=timeout)
        phases.append((" ".join(str(c) for c in cmd[1:4])[:40], time.monotonic() - t0))
        return done

    checks = run(vpy, "-c", CHECKS, ROOT)
    assert checks.returncode == 0, checks.stderr[-3000:]
    found = json.loads(checks.stdout.splitlines()[-1])
    site = str(venv)
    assert all(f.startswith(site) for f in found["files"]), found["files"]  # the wheel, not the checkout
    assert found["config_dir"].startswith(site)
    assert found["mechanisms"] == sorted(p.stem for p in (ROOT / "config" / "mechanisms").glob("*.yaml"))
    assert set(found["loaded"]) == set(found["mechanisms"]) and set(found["loaded"].values()) == {2, 3}
    assert set(found["modules"]) == _source_modules()  # every module is in the wheel and imports

    from cableloop_sim import __version__
    version = run(cableloop, "--version")
    assert version.returncode == 0 and version.stdout.strip() == f"cableloop {__version__}"

    listed = run(cableloop, "config", "list")
    assert listed.returncode == 0 and all(m in listed.stdout for m in found["mechanisms"] + ["suite"])
    mech = run(cableloop, "config", "show", "planar_symmetric")
    assert mech.returncode == 0
    assert mech.stdout == (ROOT / "config" / "mechanisms" / "planar_symmetric.yaml").read_text()
    params = run(cableloop, "config", "show", "suite")
    assert params.stdout == (ROOT / "config" / "params" / "suite.yaml").read_text()
    (work / "my_robot.yaml").write_text(mech.stdout)  # a user's copy runs by path

    ran = run(cableloop, "run", "--fast", "--duration", "3", "--no-bag", "--domain-id", domain_id,
              "--mechanism", "./my_robot.yaml")
    assert ran.returncode == 0, ran.stderr[-3000:]
    assert "tracking error" in ran.stdout and "Traceback" not in ran.stderr
    assert sorted(p.name for p in work.iterdir()) == ["my_robot.yaml"]  # --no-bag writes no file

    analyses = run(cableloop, "analyze", "--list")
    assert analyses.returncode == 0, analyses.stderr[-3000:]
    from cableloop_sim.report import analyses as all_analyses
    assert all(a.name in analyses.stdout for a in all_analyses())

    (work / "test_user.py").write_text(textwrap.dedent(USER_TEST))
    tested = run(vpy, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_user.py")
    assert tested.returncode == 0, (tested.stdout + tested.stderr)[-3000:]
    assert "1 passed" in tested.stdout

    # python -m from the checkout, with the wheel installed too: the checkout's code and configs
    here = run(vpy, "-c", "from cableloop_sim import shipped; print(shipped.CONFIG_DIR)", cwd=ROOT)
    assert here.returncode == 0 and Path(here.stdout.strip()) == ROOT / "config"
    print("wheel smoke test phases (s): " + ", ".join(f"{name}: {s:.1f}" for name, s in phases))
