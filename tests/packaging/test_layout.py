"""The packaging metadata agrees with the source tree (fast checks, no build): every package is in
the wheel's list, the shipped configs are package data, one version, dependency ranges that hold
the pinned and the lowest tested versions, and the CABLELOOP_CONFIG_DIR override."""
from __future__ import annotations

import importlib.metadata
import os
import subprocess
import sys
from pathlib import Path

from packaging.requirements import Requirement
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[2]


def _pyproject() -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def _pins(path: Path) -> dict[str, str]:
    """name -> version of the lines of a constraints file that apply to this Python."""
    pins = {}
    for line in path.read_text().splitlines():
        line = line.split("#")[0].strip()
        if line:
            req = Requirement(line)
            if req.marker is None or req.marker.evaluate():
                (spec,) = req.specifier
                pins[req.name.lower()] = spec.version
    return pins


def test_every_package_of_the_source_tree_is_in_the_wheel_list():
    tool = _pyproject()["tool"]["setuptools"]
    listed = set(tool["packages"])
    found = set()
    for top in ("cableloop_sim", "cableloop_ros", "msgs_py"):
        for init in (ROOT / top).rglob("__init__.py"):
            found.add(".".join(init.parent.relative_to(ROOT).parts))
    assert (ROOT / "config" / "__init__.py").is_file() and tool["package-dir"] == {"cableloop_config": "config"}
    found |= {"cableloop_config"} | {f"cableloop_config.{d.name}" for d in (ROOT / "config").iterdir() if d.is_dir()
                                     and d.name != "__pycache__"}
    assert listed == found
    data = tool["package-data"]
    for sub in (ROOT / "config").iterdir():
        if sub.is_dir() and sub.name != "__pycache__":
            files = {p.suffix for p in sub.iterdir() if p.is_file()}
            assert files <= {".yaml"} and data[f"cableloop_config.{sub.name}"] == ["*.yaml"], sub


def test_one_version_everywhere():
    from cableloop_ros.bag.writer import software_version
    from cableloop_sim import __version__
    project = _pyproject()["project"]
    assert "version" not in project and "version" in project["dynamic"]
    assert _pyproject()["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "cableloop_sim.__version__"}
    assert importlib.metadata.version("cableloop") == __version__ == software_version()
    out = subprocess.run([sys.executable, "-m", "cableloop_ros.cli", "--version"], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == f"cableloop {__version__}"


def test_license_is_an_spdx_expression_with_its_text():
    project = _pyproject()["project"]
    assert project["license"] == "Apache-2.0" and project["license-files"] == ["LICENSE"]
    text = (ROOT / "LICENSE").read_text()
    assert text.lstrip().startswith("Apache License") and "END OF TERMS AND CONDITIONS" in text
    assert any(r.startswith("setuptools>=77") for r in _pyproject()["build-system"]["requires"])
    assert project["urls"]


def test_ranges_hold_the_pinned_and_the_lowest_versions():
    """constraints.txt (what make installs) and constraints-lowest.txt (the lower ends, tested by
    make test-lowest) both satisfy pyproject's ranges; each lower bound is the version tested."""
    project = _pyproject()["project"]
    reqs = [Requirement(r) for r in project["dependencies"] + project["optional-dependencies"]["test"]]
    pinned = _pins(ROOT / "constraints.txt")
    lowest = {}
    for line in (ROOT / "constraints-lowest.txt").read_text().splitlines():
        line = line.split("#")[0].strip()
        if line:
            req = Requirement(line)
            lowest[req.name.lower()] = next(iter(req.specifier)).version
    assert {r.name.lower() for r in reqs} <= set(lowest)
    for req in reqs:
        name = req.name.lower()
        assert name in pinned and req.specifier.contains(pinned[name]), (req, pinned.get(name))
        floor = [s.version for s in req.specifier if s.operator == ">="]
        assert floor and Version(floor[0]) == Version(lowest[name]), (req, lowest[name])
    # make installs .venv from constraints.txt and .venv-lowest from constraints-lowest.txt
    used = {(ROOT / ".venv").resolve(): pinned, (ROOT / ".venv-lowest").resolve(): lowest}.get(Path(sys.prefix).resolve())
    if used is None:
        return  # some other environment (e.g. the wheel smoke test's)
    for name, version in used.items():
        try:
            installed = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            continue  # pinned for another Python or an extra that is not installed
        assert installed == version, (name, installed, version)


def test_config_dir_override_and_user_files(tmp_path):
    """CABLELOOP_CONFIG_DIR replaces the shipped configs; a user's file is used by path."""
    mechs = tmp_path / "cfg" / "mechanisms"
    mechs.mkdir(parents=True)
    text = (ROOT / "config" / "mechanisms" / "planar_symmetric.yaml").read_text()
    (mechs / "my_bot.yaml").write_text(text.replace("mechanism: planar_symmetric", "mechanism: my_bot"))
    env = dict(os.environ, CABLELOOP_CONFIG_DIR=str(tmp_path / "cfg"))
    code = ("from cableloop_sim import available_mechanisms, load_mechanism; "
            "print(available_mechanisms(), load_mechanism('my_bot').dof)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120,
                         cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["['my_bot']", "2"]
    shown = subprocess.run([sys.executable, "-m", "cableloop_ros.cli", "config", "show", "my_bot"],
                           capture_output=True, text=True, env=env, timeout=60, cwd=tmp_path)
    assert shown.returncode == 0 and "mechanism: my_bot" in shown.stdout
