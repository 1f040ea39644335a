"""``load_mechanism``: config file -> validated config -> the family's model class."""
from __future__ import annotations

import importlib
import os
from typing import Any

from .config import apply_overrides, available_mechanisms, read_yaml, resolve_path, validate
from .errors import ConfigError
from .mechanism import Mechanism

#: family name (the ``family:`` key of a config) -> "module:Class", imported on first use.
FAMILIES: dict[str, str] = {
    "planar_spring_loaded_symmetric": "cableloop_sim.families.spring_loaded:PlanarSymmetric",
    "spatial_spring_loaded_symmetric": "cableloop_sim.families.spring_loaded:SpatialSymmetric",
    "planar_spring_loaded_nonsymmetric": "cableloop_sim.families.spring_loaded:PlanarNonSymmetric",
    "planar_spool_spring": "cableloop_sim.families.spring_loaded:PlanarSpoolSpring",
    "planar_spool": "cableloop_sim.families.spool:PlanarSpool",
    "spatial_spool": "cableloop_sim.families.spool:SpatialSpool",
    "planar_three_loop": "cableloop_sim.families.three_loop:ThreeLoopSlider",
    "planar_decoupled": "cableloop_sim.families.decoupled:DecoupledSlider",
}

__all__ = ["FAMILIES", "available_mechanisms", "family_class", "flat_keys", "load_mechanism"]


def family_class(family: str, source: str = "") -> type[Mechanism]:
    if family not in FAMILIES:
        raise ConfigError(f"{source}: unknown family {family!r} (known: {', '.join(FAMILIES)})")
    module, cls = FAMILIES[family].split(":")
    return getattr(importlib.import_module(module), cls)


def flat_keys() -> tuple[str, ...]:
    """Every flat override name some family accepts (its config keys, and the aliases such as
    ``half_side``), sorted: the names ``load_mechanism(**overrides)``, ``--set`` and the ROS
    parameters of the mechanism may use. Derived from the schemas, so a new key is never missed."""
    from .config import ALIASES
    keys = {key for family in FAMILIES for fields in family_class(family).full_schema().values() for key in fields}
    keys |= {alias for alias, targets in ALIASES.items() if all(t in keys for t in targets)}
    return tuple(sorted(keys))


def load_mechanism(name_or_path: str | os.PathLike[str], **overrides: Any) -> Mechanism:
    """Load a shipped mechanism by name (``"planar_symmetric"``) or a YAML file by path.

    Flat ``overrides`` (``preload=20.0``, ``half_side=0.3``, ...) replace config values before
    validation; a name that does not apply to the mechanism is a :class:`ConfigError`.
    """
    path = resolve_path(name_or_path)
    data = read_yaml(path)
    family = data.get("family")
    if not isinstance(family, str):
        raise ConfigError(f"{path}: missing key 'family' (one of {', '.join(FAMILIES)})")
    cls = family_class(family, str(path))
    schema = cls.full_schema()
    if overrides:
        data = apply_overrides(data, schema, overrides, str(path))
    config = validate(data, schema, str(path))
    _check_limits(config)
    config.overrides = dict(overrides)
    return cls(config)


def _check_limits(config) -> None:
    """Relations between keys that each look fine alone."""
    lo, hi = config.get("min_tension"), config.get("max_tension")
    if lo is not None and hi is not None and lo > hi:
        raise ConfigError(f"{config.source}: 'cables.min_tension' ({lo:g} N) exceeds 'cables.max_tension' ({hi:g} N)")
