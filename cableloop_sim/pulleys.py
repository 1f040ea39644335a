"""The frame pulleys of a mechanism as data: the seam where a drawn layout becomes the pulleys
the model uses (style.md, "geometry as data").

A family draws its frame pulleys (the pulleys the end-effector's spans reach: A_i, B_i of
ch. 3-5, A_ij of ch. 2) and names them; :func:`frame_pulleys` then applies the config section
``pulleys``, shared by every family that has frame pulleys:

* ``pulley_offsets``: per-pulley position offsets from the drawing, m (``{A1: [0.003, 0.0]}``),
  what an as-built description (:mod:`cableloop_sim.as_built`) changes;
* ``pulley_radius`` / ``pulley_radii`` and ``pulley_kind`` / ``pulley_kinds``: one value for
  every pulley and per-pulley overrides. Radius 0 is the thesis's point pulleys. A radius is
  modelled (issue 11 section 1, in part) for planar frames with ``fixed`` pulleys whose cables
  leave in a fixed direction the family's drawing gives (the rectangle of ch. 3/5): each span
  then runs from P to its tangent point and wraps the arc up to the exit
  (:meth:`Spans.around_planar_pulleys`). Elsewhere (spatial frames, swivel pulleys, ch. 2's
  loops whose cables leave towards the moving sliders) a non-zero radius is refused rather
  than silently ignored.

Defaults reproduce the drawn layout exactly (offset 0, radius 0).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .config import Field, MechanismConfig
from .errors import ConfigError
from .geometry import Spans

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
    positions plus ``offsets``, ``radii`` (n,), ``kinds``; for round pulleys the drawing's
    ``exits`` (unit direction in which each cable leaves its pulley, fixed) and ``senses``
    (+1 wrapped counter-clockwise, -1 clockwise, seen from +z)."""

    names: tuple[str, ...]
    centres: np.ndarray
    offsets: np.ndarray
    radii: np.ndarray
    kinds: tuple[str, ...]
    exits: np.ndarray | None = None
    senses: np.ndarray | None = None

    def index(self, name: str) -> int:
        return self.names.index(name)

    @property
    def round(self) -> bool:
        return bool(np.any(self.radii != 0))

    def spans(self, P: np.ndarray) -> Spans:
        """The spans from poses P (N, dof) to the pulleys: to the centres for point pulleys
        (exactly today's model), to the tangent points with the wrapped arcs otherwise."""
        if not self.round:
            return Spans.from_points(self.centres, P)
        return Spans.around_planar_pulleys(self.centres, self.radii, self.exits, self.senses, P)

    def span_ends(self, p: np.ndarray) -> np.ndarray:
        """Where each span leaves its pulley at one pose p (dof,): the tangent points."""
        if not self.round:
            return self.centres.copy()
        return self.spans(np.asarray(p, dtype=float)[None]).tangent[0]


def frame_pulleys(config: MechanismConfig, names: Sequence[str], drawn: Any, exits: Any = None,
                  home: Any = None) -> PulleyLayout:
    """The frame pulleys ``names`` drawn at ``drawn`` (n, dof), with the config's ``pulleys``
    section applied; errors name the key, the pulley and the file. ``exits`` (n, dof): the
    drawing's fixed direction in which each cable leaves its pulley, without which (or out of
    the plane) a radius cannot be modelled; the wrap senses follow from the spans at ``home``."""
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
    centres = drawn + offsets
    if not np.any(radii != 0):
        return PulleyLayout(names, centres, offsets, radii, tuple(kinds))
    k = int(np.argmax(radii != 0))
    why = None
    if dof != 2:
        why = "spatial frames need swivel pulleys (issue 11 section 1)"
    elif exits is None:
        why = f"{config.name}'s cables leave their pulleys towards moving bodies (no fixed exit direction)"
    elif "swivel" in kinds:
        why = "swivel pulleys are not modelled yet (issue 11 section 1)"
    if why is not None:
        raise ConfigError(f"{src}: pulley {names[k]} has radius {radii[k]:g} m, but pulleys with a radius are not "
                          f"modelled for it yet: {why}; use 0 (point pulleys)")
    exits = np.asarray(exits, dtype=float)
    exits = exits / np.linalg.norm(exits, axis=1, keepdims=True)
    toward = centres - np.asarray(home, dtype=float)[None]
    senses = np.sign(toward[:, 0] * exits[:, 1] - toward[:, 1] * exits[:, 0])  # the turn from P_o's span to the exit
    senses[senses == 0] = 1.0
    layout = PulleyLayout(names, centres, offsets, radii, tuple(kinds), exits, senses)
    dist = np.linalg.norm(centres - np.asarray(home, dtype=float)[None], axis=1)
    if np.any(radii >= dist):
        j = int(np.argmax(radii >= dist))
        raise ConfigError(f"{src}: pulley {names[j]}'s radius {radii[j]:g} m reaches the reference pose")
    return layout


def _per_pulley(config: MechanismConfig, key: str, names: tuple[str, ...]) -> dict[str, Any]:
    values = config.get(key) or {}
    unknown = [k for k in values if k not in names]
    if unknown:
        raise ConfigError(f"{config.source}: 'pulleys.{key}' names pulley {unknown[0]!r}, which {config.name} "
                          f"does not have (its frame pulleys are {', '.join(names)})")
    return dict(values)
