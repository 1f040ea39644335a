"""Where the shipped configs are: the mechanism YAMLs (``mechanisms/``) and the ROS parameter
files (``params/``) of the repository's top-level ``config/`` directory.

``config/`` is the one copy: pyproject maps it into the wheel as the package ``cableloop_config``
(``package-dir``), so an installed wheel, an editable install and a checkout all read the same
files, found with :mod:`importlib.resources`. Order of precedence:

1. ``$CABLELOOP_CONFIG_DIR`` (a directory holding ``mechanisms/`` and ``params/``);
2. the ``config/`` beside this package when it runs from a source checkout (``python -m`` from
   the repository, with or without an install): the configs that belong to the code being run;
3. the installed ``cableloop_config`` package.

User files are never looked up here: ``--mechanism ./my_robot.yaml`` and ``--params FILE`` are paths.
"""
from __future__ import annotations

import atexit
import importlib.resources
import os
import shutil
import tempfile
from pathlib import Path

from .errors import ConfigError

#: The package the shipped configs are installed as.
PACKAGE = "cableloop_config"
#: Environment variable naming another config directory.
ENV = "CABLELOOP_CONFIG_DIR"


def _checkout_config() -> Path | None:
    root = Path(__file__).resolve().parent.parent
    config = root / "config"
    if (config / "__init__.py").is_file() and (root / "pyproject.toml").is_file():
        return config
    return None


def _materialise(resource: importlib.resources.abc.Traversable) -> Path:
    """A real directory with the package's files (a package imported from a zip is copied out
    once, for the process's lifetime: rcl reads parameter files by path)."""
    target = Path(tempfile.mkdtemp(prefix="cableloop-config-"))
    atexit.register(shutil.rmtree, target, ignore_errors=True)

    def copy(src: importlib.resources.abc.Traversable, dst: Path) -> None:
        for item in src.iterdir():
            if item.is_dir():
                (dst / item.name).mkdir()
                copy(item, dst / item.name)
            elif item.name.endswith((".yaml", ".yml")):
                (dst / item.name).write_bytes(item.read_bytes())
    copy(resource, target)
    return target


def locate() -> Path:
    """The directory of the shipped configs (see the module docstring for the order)."""
    override = os.environ.get(ENV)
    if override:
        return Path(override)
    checkout = _checkout_config()
    if checkout is not None:
        return checkout
    try:
        resource = importlib.resources.files(PACKAGE)
    except ModuleNotFoundError:
        # Not installed: a path that does not exist, so that lookups say where they looked.
        return Path(__file__).resolve().parent.parent / PACKAGE
    return resource if isinstance(resource, Path) else _materialise(resource)


CONFIG_DIR = locate()
MECHANISM_DIR = CONFIG_DIR / "mechanisms"
PARAMS_DIR = CONFIG_DIR / "params"


def _stems(directory: Path) -> list[str]:
    return sorted(p.stem for p in directory.glob("*.yaml")) if directory.is_dir() else []


def available_mechanisms() -> list[str]:
    """Names of the shipped mechanism configs."""
    return _stems(MECHANISM_DIR)


def available_params_files() -> list[str]:
    """Names of the shipped ROS parameter files (``suite``)."""
    return _stems(PARAMS_DIR)


def shipped_params_file(name: str = "suite") -> Path | None:
    """The shipped ROS parameter file ``params/<name>.yaml``, or None if there is none."""
    path = PARAMS_DIR / f"{name}.yaml"
    return path if path.is_file() else None


def find_shipped(name: str) -> Path:
    """A shipped config by name: a mechanism (``planar_symmetric``) or a parameter file
    (``suite``); ``mechanisms/NAME`` or ``params/NAME`` (with or without ``.yaml``) say which."""
    text = name[:-5] if name.endswith(".yaml") else name
    kind, _, stem = text.rpartition("/")
    places = {"mechanisms": MECHANISM_DIR, "params": PARAMS_DIR}
    if kind and kind not in places:
        raise ConfigError(f"unknown config {name!r}: the shipped configs are mechanisms/NAME and params/NAME")
    for where, directory in places.items():
        if kind in ("", where) and (directory / f"{stem}.yaml").is_file():
            return directory / f"{stem}.yaml"
    known = ", ".join(available_mechanisms() + available_params_files()) or "(none found)"
    raise ConfigError(f"unknown config {name!r}: the shipped configs are {known} (in {CONFIG_DIR})")
