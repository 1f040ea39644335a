"""A campaign's spec (``cableloop campaign SPEC.yaml``): the mechanism, the random variables of the
robot as built, the samples and the outputs. Every value is checked here, with a one-line error
naming the spec file and the key::

    mechanism: planar_symmetric       # a shipped name or a config file (relative to the spec)
    overrides: {stiffness: 0.0}       # flat overrides of the nominal mechanism (optional)
    seed: 7                           # sample i is drawn from SeedSequence([seed, i])
    samples: 200
    chunk: 25                         # samples per analytic task
    variables:                        # as-built deviations (cableloop_sim.as_built keys)
      preload: {dist: normal, std: 2.0}             # mean: the nominal value
      cable_stiffness: {dist: uniform, low: 1.8e4, high: 2.2e4}
      pulley_offsets:                               # per frame pulley, m (mean 0)
        A1: {dist: normal, std: 0.002}              # std: one for every axis, or one per axis
        "*": {dist: uniform, half_width: 0.001}     # every other frame pulley
    maps:
      grid: 41                        # points per axis over the footprint (volume)
      payload: [0.0, 0.0]             # external-force box half-widths, N
      probability: 0.99               # the workspace feasible with at least this probability
      rf_quantiles: [0.05, 0.5]
    trajectories:
      samples: 20                     # the first 20 samples (default: all)
      calibrated: calibrated.yaml     # optional: also driven by this model (an as-built file)
      runs:
        - circle: {speed: 0.12, fraction: 0.5, laps: 1}
        - square: {speed: 0.12}
        - goals: path.csv             # t, x, y[, z]
          duration: 8.0               # s of simulation (default: the source's end + 2 s)

Distributions: ``normal`` (``mean``, ``std``), ``uniform`` (``low``/``high``, or ``half_width``
about the mean) and ``fixed`` (``value``); ``mean`` defaults to the nominal value (0 for a
pulley offset). A distribution of zero width gives the nominal robot in every sample.
"""
from __future__ import annotations

import copy
import difflib
import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from ..config import read_yaml_file
from ..errors import ConfigError

DISTRIBUTIONS = {"normal": ("mean", "std"), "uniform": ("mean", "low", "high", "half_width"), "fixed": ("value",)}
TOP_KEYS = ("mechanism", "overrides", "seed", "samples", "chunk", "variables", "maps", "trajectories", "description")
MAP_KEYS = ("grid", "payload", "probability", "rf_quantiles")
TRAJECTORY_KEYS = ("samples", "calibrated", "runs", "compensation")
RUN_KINDS = ("circle", "square", "goals")
RUN_OPTIONS = {"circle": ("speed", "fraction", "laps"), "square": ("speed", "fraction", "dwell")}


class SpecError(ConfigError):
    """A campaign spec that cannot be run (unknown key, bad value); names the file and the key."""


@dataclass(frozen=True)
class Distribution:
    """One random scalar (or a vector of independent components for a pulley offset)."""

    dist: str
    params: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        return {"dist": self.dist, **self.params}


@dataclass(frozen=True)
class Run:
    """One trajectory: ``kind`` circle | square | goals, its options, the duration (None: the
    source's end + 2 s, as ``cableloop run``)."""

    kind: str
    options: dict[str, Any]
    duration: float | None = None
    label: str = ""


@dataclass
class CampaignSpec:
    mechanism: str
    overrides: dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    samples: int = 100
    chunk: int = 25
    variables: dict[str, Distribution] = field(default_factory=dict)
    offsets: dict[str, Distribution] = field(default_factory=dict)  # pulley name or "*" -> distribution
    maps: dict[str, Any] | None = None
    trajectories: dict[str, Any] | None = None
    runs: list[Run] = field(default_factory=list)
    source: str = "<spec>"
    text: str = ""
    base_dir: str = "."
    description: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The resolved spec (what the results are a function of)."""
        out: dict[str, Any] = {"mechanism": self.mechanism, "overrides": copy.deepcopy(self.overrides),
                               "seed": self.seed, "samples": self.samples, "chunk": self.chunk,
                               "variables": {k: d.to_dict() for k, d in self.variables.items()}}
        if self.offsets:
            out["variables"]["pulley_offsets"] = {k: d.to_dict() for k, d in self.offsets.items()}
        if self.maps is not None:
            out["maps"] = copy.deepcopy(self.maps)
        if self.trajectories is not None:
            t = copy.deepcopy(self.trajectories)
            t["runs"] = [{r.kind: r.options, **({"duration": r.duration} if r.duration is not None else {})}
                         for r in self.runs]
            out["trajectories"] = t
        return out

    def fingerprint(self) -> str:
        """A digest of the resolved spec and of the files it reads (mechanism, goals, calibrated
        model): a resumed campaign must be the same campaign."""
        h = hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True, default=str).encode())
        for path in self.files():
            h.update(Path(path).read_bytes())
        return h.hexdigest()[:16]

    def files(self) -> list[str]:
        out = []
        if Path(self.mechanism).is_file():
            out.append(self.mechanism)
        if self.trajectories and self.trajectories.get("calibrated"):
            out.append(self.trajectories["calibrated"])
        out += [r.options["file"] for r in self.runs if r.kind == "goals"]
        return out

    @property
    def trajectory_samples(self) -> int:
        if self.trajectories is None:
            return 0
        n = self.trajectories.get("samples")
        return self.samples if n is None else min(int(n), self.samples)


def _fail(where: str, message: str) -> SpecError:
    return SpecError(f"{where}: {message}")


def _unknown(where: str, key: Any, known: tuple[str, ...]) -> SpecError:
    close = difflib.get_close_matches(str(key), known, n=1, cutoff=0.6)
    hint = f"; did you mean '{close[0]}'?" if close else f" (known: {', '.join(known)})"
    return _fail(where, f"unknown key '{key}'{hint}")


def _number(value: Any, where: str, *, minimum: float | None = None, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
        raise _fail(where, f"expected a finite number, got {value!r}")
    v = float(value)
    if positive and v <= 0:
        raise _fail(where, f"must be > 0, got {value!r}")
    if minimum is not None and v < minimum:
        raise _fail(where, f"must be >= {minimum:g}, got {value!r}")
    return v


def _integer(value: Any, where: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise _fail(where, f"expected a whole number >= {minimum}, got {value!r}")
    return int(value)


def _vector_or_number(value: Any, where: str, **kw: Any) -> Any:
    if isinstance(value, list):
        if not value:
            raise _fail(where, "expected a number or a non-empty list of numbers")
        return [_number(v, f"{where}[{i}]", **kw) for i, v in enumerate(value)]
    return _number(value, where, **kw)


def parse_distribution(data: Any, where: str) -> Distribution:
    if not isinstance(data, Mapping) or "dist" not in data:
        raise _fail(where, "a random variable is a mapping with 'dist' (normal, uniform or fixed), e.g. "
                           "{dist: normal, std: 2.0}")
    dist = data["dist"]
    if dist not in DISTRIBUTIONS:
        raise _fail(f"{where}.dist", f"unknown distribution {dist!r} (known: {', '.join(DISTRIBUTIONS)})")
    allowed = DISTRIBUTIONS[dist]
    params: dict[str, Any] = {}
    for key, value in data.items():
        if key == "dist":
            continue
        if key not in allowed:
            raise _unknown(where, key, ("dist",) + allowed)
        params[key] = _vector_or_number(value, f"{where}.{key}", minimum=0.0 if key in ("std", "half_width") else None)
    if dist == "normal" and "std" not in params:
        raise _fail(where, "a normal distribution needs 'std'")
    if dist == "fixed" and "value" not in params:
        raise _fail(where, "a fixed value needs 'value'")
    if dist == "uniform":
        has_range = "low" in params or "high" in params
        if has_range == ("half_width" in params) or (has_range and not ("low" in params and "high" in params)):
            raise _fail(where, "a uniform distribution needs either 'low' and 'high' or 'half_width' (about the mean)")
        if has_range and "mean" in params:
            raise _fail(where, "'mean' goes with 'half_width', not with 'low'/'high'")
        if has_range:
            lo, hi = params["low"], params["high"]
            pairs = zip(lo if isinstance(lo, list) else [lo], hi if isinstance(hi, list) else [hi])
            if any(a > b for a, b in pairs):
                raise _fail(where, f"'low' {lo!r} is above 'high' {hi!r}")
    return Distribution(str(dist), params)


def _parse_run(item: Any, where: str, base: Path) -> Run:
    if not isinstance(item, Mapping):
        raise _fail(where, "a trajectory is a mapping, e.g. {circle: {speed: 0.12}} or {goals: path.csv}")
    kinds = [k for k in item if k in RUN_KINDS]
    extra = [k for k in item if k not in RUN_KINDS + ("duration", "label")]
    if extra:
        raise _unknown(where, extra[0], RUN_KINDS + ("duration", "label"))
    if len(kinds) != 1:
        raise _fail(where, f"name exactly one of {', '.join(RUN_KINDS)}, got {list(item)}")
    kind = kinds[0]
    value = item[kind]
    duration = item.get("duration")
    if duration is not None:
        duration = _number(duration, f"{where}.duration", positive=True)
    if kind == "goals":
        if not isinstance(value, str):
            raise _fail(f"{where}.goals", f"expected a CSV file name, got {value!r}")
        path = Path(value) if Path(value).is_absolute() else base / value
        if not path.is_file():
            raise _fail(f"{where}.goals", f"goal file {str(path)!r} does not exist")
        options = {"file": str(path)}
    else:
        value = {} if value is None else value
        if not isinstance(value, Mapping):
            raise _fail(f"{where}.{kind}", f"expected a mapping of options ({', '.join(RUN_OPTIONS[kind])})")
        options = {}
        for k, v in value.items():
            if k not in RUN_OPTIONS[kind]:
                raise _unknown(f"{where}.{kind}", k, RUN_OPTIONS[kind])
            options[k] = _number(v, f"{where}.{kind}.{k}", positive=k != "dwell", minimum=0.0)
    label = str(item.get("label") or (Path(options["file"]).stem if kind == "goals" else kind))
    return Run(kind, options, duration, label)


def parse_spec(data: Any, source: str = "<spec>", text: str = "", base_dir: str | os.PathLike[str] = ".") -> CampaignSpec:
    """A :class:`CampaignSpec` from a parsed mapping (see the module docstring)."""
    where = source
    if not isinstance(data, Mapping):
        raise _fail(where, f"a campaign spec is a mapping, got {type(data).__name__}")
    for key in data:
        if key not in TOP_KEYS:
            raise _unknown(where, key, TOP_KEYS)
    base = Path(base_dir)
    mechanism = data.get("mechanism")
    if not isinstance(mechanism, str) or not mechanism:
        raise _fail(where, "'mechanism' (a shipped name or a config file) is required")
    if mechanism.endswith((".yaml", ".yml")) and not Path(mechanism).is_absolute():
        mechanism = str(base / mechanism)
    overrides = data.get("overrides") or {}
    if not isinstance(overrides, Mapping):
        raise _fail(f"{where}: overrides", "expected a mapping of flat overrides, e.g. {stiffness: 0.0}")
    spec = CampaignSpec(mechanism, dict(overrides), source=source, text=text, base_dir=str(base),
                        description=str(data.get("description") or ""))
    spec.seed = _integer(data.get("seed", 0), f"{where}: seed", 0)
    spec.samples = _integer(data.get("samples", 100), f"{where}: samples", 1)
    spec.chunk = _integer(data.get("chunk", 25), f"{where}: chunk", 1)
    variables = data.get("variables") or {}
    if not isinstance(variables, Mapping):
        raise _fail(f"{where}: variables", "expected a mapping of as-built keys to distributions")
    for key, value in variables.items():
        if key == "pulley_offsets":
            if not isinstance(value, Mapping) or not value:
                raise _fail(f"{where}: variables.pulley_offsets", "expected a mapping of pulley names (or '*') to "
                                                                  "distributions")
            spec.offsets = {str(n): parse_distribution(d, f"{where}: variables.pulley_offsets.{n}") for n, d in value.items()}
        else:
            spec.variables[str(key)] = parse_distribution(value, f"{where}: variables.{key}")
    maps = data.get("maps")
    if maps is not None:
        if not isinstance(maps, Mapping):
            raise _fail(f"{where}: maps", "expected a mapping (grid, payload, probability, rf_quantiles)")
        for key in maps:
            if key not in MAP_KEYS:
                raise _unknown(f"{where}: maps", key, MAP_KEYS)
        grid = _integer(maps.get("grid", 41), f"{where}: maps.grid", 2)
        payload = maps.get("payload", 0.0)
        payload = _vector_or_number(payload, f"{where}: maps.payload", minimum=0.0)
        p = _number(maps.get("probability", 0.99), f"{where}: maps.probability", minimum=0.0)
        if p > 1:
            raise _fail(f"{where}: maps.probability", f"must be in [0, 1], got {p:g}")
        q = maps.get("rf_quantiles", [0.05, 0.5])
        if not isinstance(q, list) or not q:
            raise _fail(f"{where}: maps.rf_quantiles", f"expected a list of quantiles in [0, 1], got {q!r}")
        qs = [_number(v, f"{where}: maps.rf_quantiles[{i}]", minimum=0.0) for i, v in enumerate(q)]
        if any(v > 1 for v in qs):
            raise _fail(f"{where}: maps.rf_quantiles", f"quantiles must be in [0, 1], got {q!r}")
        spec.maps = {"grid": grid, "payload": payload, "probability": p, "rf_quantiles": qs}
    traj = data.get("trajectories")
    if traj is not None:
        if not isinstance(traj, Mapping):
            raise _fail(f"{where}: trajectories", "expected a mapping (samples, calibrated, runs)")
        for key in traj:
            if key not in TRAJECTORY_KEYS:
                raise _unknown(f"{where}: trajectories", key, TRAJECTORY_KEYS)
        runs = traj.get("runs")
        if not isinstance(runs, list) or not runs:
            raise _fail(f"{where}: trajectories.runs", "expected a list of trajectories, e.g. [{circle: {}}]")
        spec.runs = [_parse_run(r, f"{where}: trajectories.runs[{i}]", base) for i, r in enumerate(runs)]
        labels = [r.label for r in spec.runs]
        if len(set(labels)) != len(labels):
            raise _fail(f"{where}: trajectories.runs", f"two trajectories have the same label ({labels}); give each a 'label'")
        out: dict[str, Any] = {}
        if traj.get("samples") is not None:
            out["samples"] = _integer(traj["samples"], f"{where}: trajectories.samples", 0)
        calibrated = traj.get("calibrated")
        if calibrated is not None:
            path = Path(calibrated) if Path(str(calibrated)).is_absolute() else base / str(calibrated)
            if not path.is_file():
                raise _fail(f"{where}: trajectories.calibrated", f"model file {str(path)!r} does not exist")
            out["calibrated"] = str(path)
        comp = traj.get("compensation", True)
        if not isinstance(comp, bool):
            raise _fail(f"{where}: trajectories.compensation", f"expected true or false, got {comp!r}")
        out["compensation"] = comp
        spec.trajectories = out
    if spec.maps is None and spec.trajectories is None:
        raise _fail(where, "nothing to compute: give 'maps', 'trajectories' or both")
    return spec


def load_spec(path: str | os.PathLike[str]) -> CampaignSpec:
    """Read and check a campaign spec file."""
    p, text, data = read_yaml_file(path, "campaign spec", SpecError)
    return parse_spec(data, str(p), text, p.parent)
