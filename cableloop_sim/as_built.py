"""The robot as built: a description of how one physical robot differs from its nominal
mechanism, and the config of that robot (issue 11 section 4).

An as-built file is a flat YAML mapping of deviations relative to the nominal config::

    mechanism: planar_symmetric        # optional: the nominal mechanism it describes (checked)
    description: bench robot, March    # optional
    pulley_offsets: {A1: [0.003, 0.0]} # m, added to each named frame pulley's nominal position
    cable_stiffness: 1.5e4             # every other key replaces the nominal value
    servo_kp: 5.0e5
    encoder_noise: 1.0e-5

What may deviate (:func:`as_built_keys`): the frame pulleys (offsets; radii and kinds where
:mod:`cableloop_sim.pulleys` models a radius), the cables' elasticity, the springs, the masses, the actuators
(servo gains, force limit), the sensors, ch. 7's assembly preloads, and gravity (a robot that
is not level). The geometry keys of the drawing (``half_side`` ...) are not deviations (a
misplaced pulley is an offset), and the controller's settings (``min_tension``, ``max_tension``)
and the simulator's ``timestep`` are not properties of the robot: naming one is an error, as is
an unknown key (with the closest known one suggested).

:func:`apply_as_built` is the one place that turns a nominal config and a description into the
as-built config; the MuJoCo builder (through the driver node) and every tool build the as-built
robot from it, and the analytic model of the as-built robot is simply the mechanism of that
config (:func:`as_built_mechanism`): assembled, like the nominal one, at the reference pose P_o
(its cable loops closed and its encoders zeroed there), so the two differ everywhere except at
P_o where they agree by construction.

Only the simulated robot is as built: the kinematics and monitor nodes keep the nominal model.
The mechanism identity the nodes report and compare is the nominal model's: the driver is
driven by, and answers for, the model the other nodes run; the robot it simulates is recorded
beside it (the bag's ``as_built`` records), not in the identity, so that an as-built driver is
not a mechanism mismatch while a driver loaded with another nominal mechanism still is.
"""
from __future__ import annotations

import copy
import difflib
import os
from dataclasses import dataclass, field
from typing import Any, Mapping

from .config import ALIASES, COMMON_SCHEMA, CONFIG_DIR, MechanismConfig, read_yaml_file, validate
from .errors import ConfigError
from .pulleys import PULLEY_SCHEMA

#: The shipped example (config/as_built/).
EXAMPLE = CONFIG_DIR / "as_built" / "planar_symmetric_example.yaml"
#: Header keys of an as-built file (not deviations).
HEADER_KEYS = ("mechanism", "description")
#: Whole config sections that describe the physical robot.
PHYSICAL_SECTIONS = ("masses", "springs", "actuators", "sensors", "preloads", "pulleys")
#: Single physical keys of otherwise non-physical sections.
PHYSICAL_KEYS = ("cable_stiffness", "cable_damping", "gravity")
#: Keys added to the nominal value instead of replacing it.
RELATIVE_KEYS = ("pulley_offsets",)
#: Known keys that are not deviations of the robot, with the reason.
NOT_AS_BUILT = {
    "min_tension": "the controller's tension floor, not a property of the robot",
    "max_tension": "the cable rating the controller plans with, not a deviation of the robot",
    "timestep": "a simulator setting (use the driver's 'timestep' parameter)",
}


class AsBuiltError(ConfigError):
    """An as-built description that cannot be applied (unknown or inapplicable key, bad value)."""


@dataclass(frozen=True)
class AsBuilt:
    """A parsed as-built description: its deviations, where it came from, its text (stored in bags)."""

    deviations: dict[str, Any]
    source: str = "<as-built>"
    text: str = ""
    mechanism: str | None = None
    description: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.mechanism:
            out["mechanism"] = self.mechanism
        if self.description:
            out["description"] = self.description
        out.update(copy.deepcopy(self.deviations))
        return out


def parse_as_built(data: Any, source: str = "<as-built>", text: str = "") -> AsBuilt:
    """An :class:`AsBuilt` from a parsed mapping (keys are checked against a mechanism by
    :func:`apply_as_built`, which knows the family)."""
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise AsBuiltError(f"{source}: an as-built description is a mapping of deviations, got {type(data).__name__}")
    bad = [k for k in data if not isinstance(k, str)]
    if bad:
        raise AsBuiltError(f"{source}: key {bad[0]!r} is not a name")
    mechanism = data.get("mechanism")
    if mechanism is not None and not isinstance(mechanism, str):
        raise AsBuiltError(f"{source}: 'mechanism' must be the nominal mechanism's name, got {mechanism!r}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise AsBuiltError(f"{source}: 'description' must be a string")
    deviations = {k: copy.deepcopy(v) for k, v in data.items() if k not in HEADER_KEYS}
    return AsBuilt(deviations, source, text, mechanism, description)


def load_as_built(path: str | os.PathLike[str]) -> AsBuilt:
    """Read an as-built file (see the module docstring)."""
    p, text, data = read_yaml_file(path, "as-built file", AsBuiltError)
    return parse_as_built(data, str(p), text)


def as_built_keys(schema: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """The deviations an as-built description may name for a family schema."""
    keys = [k for section in PHYSICAL_SECTIONS for k in schema.get(section, {})]
    keys += [k for section in schema.values() for k in section if k in PHYSICAL_KEYS]
    return keys


def _all_known() -> set[str]:
    """Every config key of any family (to tell a misspelling from an inapplicable key)."""
    from .registry import FAMILIES, family_class
    out = set(ALIASES) | {k for s in COMMON_SCHEMA.values() for k in s} | set(PULLEY_SCHEMA["pulleys"])
    for family in FAMILIES:
        out |= {k for s in family_class(family).full_schema().values() for k in s}
    return out


def _check_key(key: str, allowed: list[str], where: str, family: str) -> None:
    if key in allowed:
        return
    if key in NOT_AS_BUILT:
        raise AsBuiltError(f"{where}: '{key}' is {NOT_AS_BUILT[key]}; an as-built file describes the robot only")
    known = _all_known()
    if key in known:
        if key in PULLEY_SCHEMA["pulleys"]:
            raise AsBuiltError(f"{where}: '{key}' does not apply: {family} has no frame pulleys")
        geometry = key in ALIASES or any(key in s.get("geometry", {}) for s in _schemas())
        if geometry:
            raise AsBuiltError(f"{where}: '{key}' is the nominal drawing's geometry; describe a misplaced "
                               "pulley with pulley_offsets: {NAME: [dx, dy]} instead")
        raise AsBuiltError(f"{where}: '{key}' does not apply to {family} (it may name: {', '.join(allowed)})")
    close = difflib.get_close_matches(key, allowed + list(HEADER_KEYS), n=1, cutoff=0.6)
    hint = f"; did you mean '{close[0]}'?" if close else f" (known: {', '.join(allowed)})"
    raise AsBuiltError(f"{where}: unknown key '{key}'{hint}")


def _schemas() -> list[Mapping[str, Mapping[str, Any]]]:
    from .registry import FAMILIES, family_class
    return [family_class(f).full_schema() for f in FAMILIES]


def apply_as_built(nominal: MechanismConfig, as_built: AsBuilt | Mapping[str, Any] | None) -> MechanismConfig:
    """The config of the robot as built: ``nominal`` with the deviations of ``as_built`` applied
    (``pulley_offsets`` added per pulley to the nominal ones, every other key replacing the
    nominal value), validated like any config. ``None`` or an empty description returns an
    equal copy. Errors are :class:`AsBuiltError` s naming the as-built file and the key."""
    from .registry import _check_limits, family_class
    if as_built is None:
        as_built = AsBuilt({})
    elif not isinstance(as_built, AsBuilt):
        as_built = parse_as_built(as_built)
    where = as_built.source
    if as_built.mechanism is not None and as_built.mechanism != nominal.name:
        raise AsBuiltError(f"{where}: describes mechanism {as_built.mechanism!r}, but the nominal mechanism is "
                           f"{nominal.name!r} ({nominal.source})")
    schema = family_class(nominal.family, nominal.source).full_schema()
    allowed = as_built_keys(schema)
    section_of = {k: s for s, fields in schema.items() for k in fields}
    data = nominal.to_dict()
    for key, value in as_built.deviations.items():
        _check_key(key, allowed, where, nominal.family)
        section = data.setdefault(section_of[key], {})
        if key in RELATIVE_KEYS:
            section[key] = _add_offsets(section.get(key) or {}, value, f"{where}: '{key}'")
        else:
            section[key] = value
    source = f"{where} (as built of {nominal.source})" if as_built.deviations else nominal.source
    try:
        config = validate(data, schema, source)
        _check_limits(config)
        family_class(config.family)(config)  # the robot must be buildable: pulleys named, shapes right
    except AsBuiltError:
        raise
    except ConfigError as exc:
        raise AsBuiltError(str(exc)) from exc
    config.overrides = dict(nominal.overrides)
    return config


def _add_offsets(nominal: Mapping[str, Any], deviation: Any, where: str) -> dict[str, Any]:
    if not isinstance(deviation, Mapping):
        raise AsBuiltError(f"{where}: expected a mapping of pulley names to offsets, e.g. {{A1: [0.003, 0.0]}}, "
                           f"got {deviation!r}")
    out = copy.deepcopy(dict(nominal))
    for name, vec in deviation.items():
        if not isinstance(vec, list) or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in vec):
            raise AsBuiltError(f"{where}: the offset of {name} must be a list of numbers (m), got {vec!r}")
        if name in out:
            base = out[name]
            if not isinstance(base, list) or len(base) != len(vec):
                raise AsBuiltError(f"{where}: the offset of {name} has {len(vec)} numbers, the nominal one {base!r}")
            out[name] = [float(a) + float(b) for a, b in zip(base, vec)]
        else:
            out[name] = [float(v) for v in vec]
    return out


def as_built_mechanism(nominal: Any, as_built: AsBuilt | Mapping[str, Any] | None):
    """The analytic model of the robot as built (a :class:`~cableloop_sim.mechanism.Mechanism`
    of the nominal one's family built from :func:`apply_as_built`)."""
    from .registry import family_class
    config = apply_as_built(nominal.config, as_built)
    mech = family_class(config.family)(config)
    mech.as_built = as_built if isinstance(as_built, AsBuilt) or as_built is None else parse_as_built(as_built)
    return mech


def config_differences(nominal: Mapping[str, Any], built: Mapping[str, Any]) -> list[tuple[str, Any, Any]]:
    """``(section.key[.name], nominal value, as-built value)`` for every value that differs
    between two configs in the layout of :meth:`MechanismConfig.to_dict` (the bag's records)."""
    out: list[tuple[str, Any, Any]] = []
    for section in list(dict.fromkeys([*nominal, *built])):
        a, b = nominal.get(section), built.get(section)
        if section == "description":
            continue
        if isinstance(a, Mapping) or isinstance(b, Mapping):
            a, b = a or {}, b or {}
            for key in list(dict.fromkeys([*a, *b])):
                va, vb = a.get(key), b.get(key)
                if isinstance(va, Mapping) or isinstance(vb, Mapping):
                    va, vb = va or {}, vb or {}
                    out += [(f"{section}.{key}.{n}", va.get(n), vb.get(n))
                            for n in dict.fromkeys([*va, *vb]) if not _same(va.get(n), vb.get(n))]
                elif not _same(va, vb):
                    out.append((f"{section}.{key}", va, vb))
        elif not _same(a, b):
            out.append((section, a, b))
    return out


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return float(a) == float(b)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


def as_built_from(value: Any) -> AsBuilt | None:
    """The as-built description a suite or driver is given: None (the nominal robot), a file
    path (:func:`load_as_built`) or the deviations themselves (:func:`parse_as_built`)."""
    if value is None:
        return None
    if isinstance(value, (str, os.PathLike)):
        return load_as_built(value)
    return parse_as_built(value, "<as-built deviations>")

