"""Mechanism configs: one YAML per mechanism in ``config/mechanisms/`` (contract section 1).

A config is a small two-level mapping ``section -> key -> value`` in SI units. Each mechanism
family declares the keys it needs as :class:`Field` s; :func:`validate` checks a parsed file
against them and every problem is reported with the file and the dotted key. Flat override
names (``preload=...``) address a key in whatever section it lives in.
"""
from __future__ import annotations

import copy
import math
from typing import Iterable
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import yaml

from .errors import ConfigError

#: Where the shipped configs live: the repository's ``config/``, installed as the package
#: ``cableloop_config`` (see :mod:`cableloop_sim.shipped`; ``$CABLELOOP_CONFIG_DIR`` overrides).
from .shipped import CONFIG_DIR, MECHANISM_DIR, available_mechanisms


@dataclass(frozen=True)
class Field:
    """One config key: its type, a physical-validity check and a one-line meaning."""

    kind: type  # float, int, bool, str, list, dict (name -> value)
    doc: str
    check: Callable[[Any], bool] | None = None
    rule: str = ""  # human-readable form of ``check`` for error messages
    required: bool = True
    default: Any = None
    length: int | None = None  # for list fields: exact length (None: any)
    items: type = float  # for list fields: float (possibly nested lists of numbers) or str


def positive(doc: str, **kw: Any) -> Field:
    return Field(float, doc, lambda v: v > 0, "> 0", **kw)


def nonnegative(doc: str, **kw: Any) -> Field:
    return Field(float, doc, lambda v: v >= 0, ">= 0", **kw)


def real(doc: str, **kw: Any) -> Field:
    return Field(float, doc, None, "", **kw)


def flag(doc: str, **kw: Any) -> Field:
    return Field(bool, doc, None, "", **kw)


def vector(doc: str, length: int | None = None, **kw: Any) -> Field:
    return Field(list, doc, None, "", length=length, **kw)


def _is_range(v: Any) -> bool:
    return isinstance(v, list) and len(v) == 2 and all(isinstance(x, float) for x in v) and v[0] < v[1]


def _ranges(v: Any) -> bool:
    """[low, high] (every item the same), or one [low, high] per item."""
    return _is_range(v) or (isinstance(v, list) and len(v) > 0 and all(_is_range(x) for x in v))


def motion_range(doc: str) -> Field:
    """An optional [low, high] range in metres (or one per actuator/spring); null or absent: the
    default the family derives from its geometry (the whole footprint, see ``Mechanism.limits``)."""
    return Field(list, doc, _ranges, "[low, high] with low < high, or one such pair per item",
                 required=False, default=None)


Schema = Mapping[str, Mapping[str, Field]]


def _sensor_fields() -> dict[str, Field]:
    """The ``sensors`` section: ``<group>_noise|bias|resolution|latency`` and ``sensor_seed``."""
    groups = (("encoder", "slider and spring-carriage encoders", "m"), ("load_cell", "cable load cells", "N"),
              ("mocap", "end-effector position (motion capture, the ground truth)", "m"))
    out: dict[str, Field] = {}
    for group, what, unit in groups:
        out[f"{group}_noise"] = nonnegative(f"{what}: standard deviation of each reading's Gaussian noise, {unit}",
                                            required=False, default=0.0)
        out[f"{group}_bias"] = real(f"{what}: constant offset, {unit}", required=False, default=0.0)
        out[f"{group}_resolution"] = nonnegative(f"{what}: quantisation step (one count; 0: none), {unit}",
                                                 required=False, default=0.0)
        out[f"{group}_latency"] = nonnegative(f"{what}: delay of the readings (rounded up to whole publish periods), s",
                                              required=False, default=0.0)
    out["sensor_seed"] = Field(int, "seed of the sensors' noise (each group draws its own stream)",
                               lambda v: v >= 0, ">= 0", required=False, default=0)
    return out

# Sections shared by every family: masses, cable limits, actuators and simulation settings.
COMMON_SCHEMA: dict[str, dict[str, Field]] = {
    "masses": {
        "end_effector_mass": positive("m_p, end-effector mass, kg"),
        "actuator_mass": nonnegative("m_m, moving mass of each actuator (slider/winch), kg"),
    },
    "cables": {
        "min_tension": nonnegative("f_min, the smallest tension the controller keeps in every cable, N "
                                   "(the monitor calls a cable slack below half of it by default)"),
        "max_tension": positive("f_max, the cable rating, N"),
        "cable_stiffness": positive("EA, axial stiffness of the cable, N (stiffness of a span = EA/L)"),
        "cable_damping": nonnegative("axial damping per unit strain rate, N s (damping of a span = c/L)"),
    },
    "actuators": {
        "max_actuator_force": positive("largest force an actuator can exert, N"),
        "servo_kp": positive("position-servo stiffness, N/m"),
        "servo_kv": nonnegative("position-servo damping, N s/m"),
    },
    "simulation": {
        "gravity": flag("gravity on (-y for planar, -z for spatial mechanisms)", required=False, default=False),
        "timestep": positive("MuJoCo time step, s", required=False, default=0.001),
    },
    # What the simulated robot's sensors report (cableloop_sim.sensors): per group a chain
    # noise -> bias -> quantisation -> latency; all 0 (exact readings) unless set.
    "sensors": _sensor_fields(),
}

# Header keys every file has.
HEADER = {"mechanism": str, "family": str, "description": str}


@dataclass
class MechanismConfig:
    """A validated config: header, sections, and the file it came from."""

    name: str
    family: str
    sections: dict[str, dict[str, Any]]
    source: str
    description: str = ""
    overrides: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, key: str) -> Any:
        """Look a key up by its flat name (``cfg['preload']``)."""
        for values in self.sections.values():
            if key in values:
                return values[key]
        raise KeyError(key)

    def get(self, key: str, default: Any = None) -> Any:
        try:
            return self[key]
        except KeyError:
            return default

    def to_dict(self) -> dict[str, Any]:
        """The config as a plain mapping, in the same layout as the YAML file."""
        out: dict[str, Any] = {"mechanism": self.name, "family": self.family}
        if self.description:
            out["description"] = self.description
        out.update(copy.deepcopy(self.sections))
        return out

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False)


def resolve_path(name_or_path: str | os.PathLike[str]) -> Path:
    """A shipped mechanism name (``planar_symmetric``) or a path to a YAML file."""
    text = os.fspath(name_or_path)
    if not isinstance(name_or_path, os.PathLike) and "/" not in text and not text.endswith((".yaml", ".yml")):
        path = MECHANISM_DIR / f"{text}.yaml"
        if not path.is_file():
            known = ", ".join(available_mechanisms()) or "(none found)"
            raise ConfigError(f"unknown mechanism {text!r}: known mechanisms are {known} (in {MECHANISM_DIR})")
        return path
    path = Path(text)
    if not path.is_file():
        raise ConfigError(f"mechanism config file {text!r} does not exist")
    return path


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads ``2.0e4`` and ``1e-3`` as floats (YAML 1.2 style)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


def read_yaml_file(path: Any, what: str, error: type[ConfigError] = ConfigError) -> tuple[Path, str, Any]:
    """Read the YAML file ``path`` (an as-built file, a campaign spec, ...): its path, text and
    parsed data; a missing, unreadable or malformed file is one ``error`` naming it as ``what``."""
    p = Path(path)
    if not p.is_file():
        raise error(f"{what} {os.fspath(path)!r} does not exist")
    try:
        text = p.read_text()
    except OSError as exc:
        raise error(f"{p}: cannot be read ({exc.strerror})") from exc
    try:
        return p, text, parse_yaml(text, str(p))
    except ConfigError as exc:
        raise error(str(exc)) from exc


def parse_yaml(text: str, source: str) -> Any:
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: not valid YAML ({exc})") from exc


def read_yaml(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot be read ({exc.strerror})") from exc
    data = parse_yaml(text, str(path))
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    return data


def _coerce(value: Any, spec: Field, where: str) -> Any:
    """Type-check one value; ints are accepted for floats, nothing else is converted."""
    if spec.kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{where}: must be finite, got {value!r}")
    elif spec.kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
    elif spec.kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
    elif spec.kind is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
    elif spec.kind is list:
        if not isinstance(value, list):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
        if spec.length is not None and len(value) != spec.length:
            raise ConfigError(f"{where}: expected a list of {spec.length} items, got {len(value)}")
        value = _string_list(value, where) if spec.items is str else _numeric_tree(value, where)
    elif spec.kind is dict:  # per-name values (per-pulley offsets): names checked by their user
        if not isinstance(value, dict):
            raise ConfigError(f"{where}: expected a mapping of names to values, got {value!r}")
        bad = [k for k in value if not isinstance(k, str)]
        if bad:
            raise ConfigError(f"{where}: expected names as keys, got {bad[0]!r}")
        if spec.items is str:
            value = {k: _string_list([v], f"{where[:-1]}.{k}'")[0] for k, v in value.items()}
        else:
            value = {k: _numeric_tree(v, f"{where[:-1]}.{k}'") for k, v in value.items()}
    if spec.check is not None and not spec.check(value):
        raise ConfigError(f"{where}: must be {spec.rule}, got {value!r}")
    return value


def _numeric_tree(value: Any, where: str) -> Any:
    """Lists of numbers (possibly nested, e.g. a list of points) with every leaf finite."""
    if isinstance(value, list):
        return [_numeric_tree(v, where) for v in value]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where}: expected numbers, got {value!r}")
    if not math.isfinite(float(value)):
        raise ConfigError(f"{where}: must be finite, got {value!r}")
    return float(value)


def _string_list(value: list, where: str) -> list[str]:
    bad = [v for v in value if not isinstance(v, str)]
    if bad:
        raise ConfigError(f"{where}: expected a list of strings, got {bad[0]!r}")
    return list(value)


def merge_schema(*schemas: Schema) -> dict[str, dict[str, Field]]:
    out: dict[str, dict[str, Field]] = {}
    for schema in schemas:
        for section, fields in schema.items():
            out.setdefault(section, {}).update(fields)
    return out


def validate(data: Mapping[str, Any], schema: Schema, source: str) -> MechanismConfig:
    """Check a parsed file against a family schema; errors name ``source`` and the dotted key."""
    for key, kind in HEADER.items():
        if key == "description":
            continue
        if key not in data:
            raise ConfigError(f"{source}: missing key {key!r}")
        if not isinstance(data[key], kind):
            raise ConfigError(f"{source}: {key!r} must be a string, got {data[key]!r}")
    unknown = [k for k in data if k not in HEADER and k not in schema]
    if unknown:
        raise ConfigError(f"{source}: unknown key {unknown[0]!r} (sections are {', '.join(schema)})")
    sections: dict[str, dict[str, Any]] = {}
    for section, fields in schema.items():
        raw = data.get(section, {})
        if raw is None:
            raw = {}
        if not isinstance(raw, dict):
            raise ConfigError(f"{source}: {section!r} must be a mapping, got {raw!r}")
        for key in raw:
            if key not in fields:
                raise ConfigError(
                    f"{source}: unknown key '{section}.{key}' (known: {', '.join(fields)})")
        values: dict[str, Any] = {}
        for key, spec in fields.items():
            where = f"{source}: '{section}.{key}'"
            if key in raw and not (raw[key] is None and not spec.required):
                values[key] = _coerce(raw[key], spec, where)
            elif spec.required:
                raise ConfigError(f"{source}: missing key '{section}.{key}' ({spec.doc})")
            else:
                values[key] = copy.deepcopy(spec.default)
        sections[section] = values
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ConfigError(f"{source}: 'description' must be a string")
    return MechanismConfig(str(data["mechanism"]), str(data["family"]), sections, source, description)


#: Flat override names that set several keys at once (a square's half side).
ALIASES: dict[str, tuple[str, ...]] = {"half_side": ("half_width", "half_height")}


def apply_overrides(data: dict[str, Any], schema: Schema, overrides: Mapping[str, Any], source: str) -> dict[str, Any]:
    """Return a copy of ``data`` with flat overrides applied; an inapplicable name is an error."""
    data = copy.deepcopy(data)
    where_is = {key: section for section, fields in schema.items() for key in fields}
    for name, value in overrides.items():
        targets = ALIASES.get(name, (name,))
        missing = [t for t in targets if t not in where_is]
        if missing:
            applicable = sorted(set(where_is) | {a for a, ts in ALIASES.items() if all(t in where_is for t in ts)})
            raise ConfigError(
                f"override {name!r} does not apply to {source} (applicable: {', '.join(applicable)})")
        for target in targets:
            section = where_is[target]
            data.setdefault(section, {})
            if data[section] is None:
                data[section] = {}
            data[section][target] = _override_value(value, schema[section][target])
    return data


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _override_value(value: Any, spec: Field) -> Any:
    """Overrides often arrive as text (a command line, a ROS string parameter, ``preload="1e2"``):
    a string that spells a number is that number for a numeric key, ``true``/``false`` a flag.
    Anything else is left for validation to name."""
    if isinstance(value, str):
        text = value.strip()
        if spec.kind in (float, int) and _NUMBER.fullmatch(text):
            number = float(text)
            return int(number) if spec.kind is int and number.is_integer() else number
        if spec.kind is bool and text.lower() in ("true", "false"):
            return text.lower() == "true"
    return value


def parse_overrides(items: Iterable[str]) -> dict[str, Any]:
    """``["preload=2", "stiffness=-1"]`` -> ``{"preload": 2.0, "stiffness": -1.0}`` (YAML values)."""
    out: dict[str, Any] = {}
    for item in items or ():
        if not isinstance(item, str) or "=" not in item:
            raise ConfigError(f"--set expects NAME=VALUE, got {item!r}")
        key, text = item.split("=", 1)
        key = key.strip()
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", key):
            raise ConfigError(f"--set {item!r}: {key!r} is not a parameter name")
        try:
            value = yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass (reads 1e-5 as a number)
        except yaml.YAMLError as exc:
            raise ConfigError(f"--set {item!r}: the value is not readable ({exc})") from exc
        if isinstance(value, str) and value.strip().lower() in ("nan", "inf", "-inf", "+inf", "infinity"):
            value = float(value)
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"--set {item!r}: {key} must be finite")
        if value is None:
            raise ConfigError(f"--set {item!r}: {key} has no value")
        out[key] = value
    return out
