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

* ``friction_kind`` / ``friction_kinds`` and ``pulley_friction`` / ``pulley_frictions``:
  each pulley's friction law (:mod:`cableloop_sim.friction`: capstan or bearing), modelled where
  the family's statics take the transmission-side tensions (``friction=True``); a capstan needs
  the wrap angle, so the drawing's exit directions. Elsewhere a non-zero coefficient is refused.

Defaults reproduce the drawn layout exactly (offset 0, radius 0, no friction).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .config import Field, MechanismConfig
from .errors import ConfigError
from .friction import FRICTION_KINDS, FRICTION_SCHEMA, FrictionLaw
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
    **FRICTION_SCHEMA,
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
    #: each pulley's friction law (empty: frictionless, the thesis's robots)
    friction: tuple[FrictionLaw, ...] = ()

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

    @property
    def frictionless(self) -> bool:
        return all(law.frictionless for law in self.friction)

    def wraps(self, spans: Spans) -> np.ndarray:
        """The angle theta_j (rad) the cable turns through over pulley j, (N, m): the wrapped arc
        of a round pulley; for a point pulley the angle between the span's direction s_j (P to
        the pulley) and the exit direction; 0 where the drawing gives no exit (bearing laws only)."""
        if spans.wrap is not None:
            return spans.wrap
        if self.exits is None:
            return np.zeros(spans.length.shape)
        cos = np.einsum("nkd,kd->nk", spans.unit, self.exits)
        return np.arccos(np.clip(cos, -1.0, 1.0))

    def friction_ratios(self, spans: Spans) -> np.ndarray:
        """T_high / T_low of every pulley while it slips at the spans' pose, (N, m)."""
        theta = self.wraps(spans)
        return np.stack([law.ratio(theta[:, j]) for j, law in enumerate(self.friction)], axis=1)

    def span_ends(self, p: np.ndarray) -> np.ndarray:
        """Where each span leaves its pulley at one pose p (dof,): the tangent points."""
        if not self.round:
            return self.centres.copy()
        return self.spans(np.asarray(p, dtype=float)[None]).tangent[0]


def frame_pulleys(config: MechanismConfig, names: Sequence[str], drawn: Any, exits: Any = None,
                  home: Any = None, friction: bool = False) -> PulleyLayout:
    """The frame pulleys ``names`` drawn at ``drawn`` (n, dof), with the config's ``pulleys``
    section applied; errors name the key, the pulley and the file. ``exits`` (n, dof): the
    drawing's fixed direction in which each cable leaves its pulley, without which (or out of
    the plane) a radius cannot be modelled; the wrap senses follow from the spans at ``home``.
    ``friction``: whether the family's statics model the pulleys' friction (else a non-zero
    coefficient is refused)."""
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
    laws = _friction_laws(config, names, friction, exits is not None)
    if exits is not None:
        exits = np.asarray(exits, dtype=float)
        exits = exits / np.linalg.norm(exits, axis=1, keepdims=True)
    if not np.any(radii != 0):
        return PulleyLayout(names, centres, offsets, radii, tuple(kinds), exits, None, laws)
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
    toward = centres - np.asarray(home, dtype=float)[None]
    senses = np.sign(toward[:, 0] * exits[:, 1] - toward[:, 1] * exits[:, 0])  # the turn from P_o's span to the exit
    senses[senses == 0] = 1.0
    layout = PulleyLayout(names, centres, offsets, radii, tuple(kinds), exits, senses, laws)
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


def _friction_laws(config: MechanismConfig, names: tuple[str, ...], modelled: bool,
                   has_wrap: bool) -> tuple[FrictionLaw, ...]:
    """Each pulley's :class:`~cableloop_sim.friction.FrictionLaw` from the config; () when every
    coefficient is 0 (the frictionless code path, exactly today's numbers)."""
    src = config.source
    kind = str(config.get("friction_kind", "capstan"))
    kinds = [kind] * len(names)
    for name, value in _per_pulley(config, "friction_kinds", names).items():
        if value not in FRICTION_KINDS:
            raise ConfigError(f"{src}: 'pulleys.friction_kinds.{name}' must be capstan or bearing, got {value!r}")
        kinds[names.index(name)] = value
    coeffs = [float(config.get("pulley_friction", 0.0))] * len(names)
    for name, value in _per_pulley(config, "pulley_frictions", names).items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
            raise ConfigError(f"{src}: 'pulleys.pulley_frictions.{name}' must be a coefficient >= 0, got {value!r}")
        coeffs[names.index(name)] = float(value)
    laws = tuple(FrictionLaw(k, c) for k, c in zip(kinds, coeffs))
    for name, law in zip(names, laws):
        if law.kind == "bearing" and law.coefficient >= 1:
            raise ConfigError(f"{src}: pulley {name}'s bearing loss {law.coefficient:g} must be below 1 (a fraction "
                              f"of the tension lost per pulley)")
    if all(law.frictionless for law in laws):
        return ()
    k = next(j for j, law in enumerate(laws) if not law.frictionless)
    if not modelled:
        raise ConfigError(f"{src}: pulley {names[k]} has friction coefficient {laws[k].coefficient:g}, but pulley "
                          f"friction is not modelled for {config.name}'s family ({config.family}) yet; use 0")
    if not has_wrap:
        wrapped = [names[j] for j, law in enumerate(laws) if law.needs_wrap]
        if wrapped:
            raise ConfigError(f"{src}: pulley {wrapped[0]} has a capstan friction law, but {config.name}'s drawing "
                              f"gives no direction in which its cables leave their pulleys (no wrap angle); use "
                              f"friction_kind: bearing (a loss fraction per pulley)")
    return laws
