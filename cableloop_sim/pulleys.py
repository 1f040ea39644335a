"""The frame pulleys of a mechanism as data: the seam where a drawn layout becomes the pulleys
the model uses (style.md, "geometry as data").

A family draws its frame pulleys (the pulleys the end-effector's spans reach: A_i, B_i of
ch. 3-5, A_ij of ch. 2) and names them; :func:`frame_pulleys` then applies the config section
``pulleys``, shared by every family that has frame pulleys:

* ``pulley_offsets``: per-pulley position offsets from the drawing, m (``{A1: [0.003, 0.0]}``),
  what an as-built description (:mod:`cableloop_sim.as_built`) changes;
* ``pulley_radius`` / ``pulley_radii`` and ``pulley_kind`` / ``pulley_kinds``: one value for
  every pulley and per-pulley overrides. Only radius 0 (point pulleys, the thesis's robots) is
  modelled so far: a radius needs the tangent points and wrapped arcs of issue 11 section 1, and
  until then a non-zero radius is refused rather than silently ignored.

Defaults reproduce the drawn layout exactly (offset 0, radius 0).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .config import Field, MechanismConfig
from .errors import ConfigError

PULLEY_KINDS = ("fixed", "swivel")

PULLEY_SCHEMA = {"pulleys": {
    "pulley_offsets": Field(dict, "per-pulley position offsets from the drawn layout, m ({A1: [dx, dy]}; "
                                  "an as-built robot's deviations)", required=False, default={}),
    "pulley_radius": Field(float, "radius of every frame pulley, m (0: point pulleys, the thesis's robots)",
                           lambda v: v >= 0, ">= 0", required=False, default=0.0),
    "pulley_radii": Field(dict, "per-pulley radius overrides, m ({A1: 0.01})", required=False, default={}),
    "pulley_kind": Field(str, "fixed (axis normal to the plane) or swivel (turns about an axis through its anchor)",
                         lambda v: v in PULLEY_KINDS, "fixed or swivel", required=False, default="fixed"),
    "pulley_kinds": Field(dict, "per-pulley kind overrides ({A1: swivel})", required=False, default={}, items=str),
}}


@dataclass(frozen=True)
class PulleyLayout:
    """The frame pulleys as built from the config: ``names``, ``centres`` (n, dof) = the drawn
    positions plus ``offsets``, ``radii`` (n,), ``kinds``."""

    names: tuple[str, ...]
    centres: np.ndarray
    offsets: np.ndarray
    radii: np.ndarray
    kinds: tuple[str, ...]

    def index(self, name: str) -> int:
        return self.names.index(name)


def frame_pulleys(config: MechanismConfig, names: Sequence[str], drawn: Any) -> PulleyLayout:
    """The frame pulleys ``names`` drawn at ``drawn`` (n, dof), with the config's ``pulleys``
    section applied; errors name the key, the pulley and the file."""
    drawn = np.asarray(drawn, dtype=float)
    names = tuple(names)
    src = config.source
    dof = drawn.shape[1]
    offsets = np.zeros_like(drawn)
    for name, value in _per_pulley(config, "pulley_offsets", names).items():
        vec = np.asarray(value, dtype=float)
        if vec.shape != (dof,):
            raise ConfigError(f"{src}: 'pulleys.pulley_offsets.{name}' must be [{', '.join(('dx', 'dy', 'dz')[:dof])}] "
                              f"({dof} numbers, m), got {value!r}")
        offsets[names.index(name)] = vec
    radii = np.full(len(names), float(config.get("pulley_radius", 0.0)))
    for name, value in _per_pulley(config, "pulley_radii", names).items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
            raise ConfigError(f"{src}: 'pulleys.pulley_radii.{name}' must be a radius >= 0 (m), got {value!r}")
        radii[names.index(name)] = float(value)
    kinds = [str(config.get("pulley_kind", "fixed"))] * len(names)
    for name, value in _per_pulley(config, "pulley_kinds", names).items():
        if value not in PULLEY_KINDS:
            raise ConfigError(f"{src}: 'pulleys.pulley_kinds.{name}' must be fixed or swivel, got {value!r}")
        kinds[names.index(name)] = value
    if np.any(radii != 0):
        k = int(np.argmax(radii != 0))
        raise ConfigError(f"{src}: pulley {names[k]} has radius {radii[k]:g} m, but pulleys with a radius are not "
                          "modelled yet (issue 11 section 1: tangent points and wrapped arcs); use 0 (point pulleys)")
    return PulleyLayout(names, drawn + offsets, offsets, radii, tuple(kinds))


def _per_pulley(config: MechanismConfig, key: str, names: tuple[str, ...]) -> dict[str, Any]:
    values = config.get(key) or {}
    unknown = [k for k in values if k not in names]
    if unknown:
        raise ConfigError(f"{config.source}: 'pulleys.{key}' names pulley {unknown[0]!r}, which {config.name} "
                          f"does not have (its frame pulleys are {', '.join(names)})")
    return dict(values)
