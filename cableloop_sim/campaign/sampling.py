"""Sampled robots as built: sample i of a campaign is an as-built description
(:mod:`cableloop_sim.as_built`) drawn from the spec's distributions with its own generator,
``numpy.random.default_rng(SeedSequence([seed, i]))``, so that a sample is the same whichever
task, worker or chunking draws it (resumed, retried or split differently)."""
from __future__ import annotations

from typing import Any

import numpy as np

from ..as_built import AsBuilt, as_built_mechanism, parse_as_built
from ..mechanism import Mechanism
from ..registry import load_mechanism
from .spec import CampaignSpec, Distribution, SpecError


def nominal_mechanism(spec: CampaignSpec) -> Mechanism:
    """The nominal robot of the campaign (mechanism and overrides)."""
    return load_mechanism(spec.mechanism, **spec.overrides)


def pulley_names(mech: Mechanism) -> tuple[str, ...]:
    layout = getattr(mech, "layout", None)
    return tuple(layout.names) if layout is not None else ()


def _draw(d: Distribution, nominal: Any, size: int | None, rng: np.random.Generator) -> Any:
    p = d.params
    shape = None if size is None else (size,)
    mean = np.asarray(p.get("mean", nominal), dtype=float)
    if d.dist == "fixed":
        value = np.broadcast_to(np.asarray(p["value"], dtype=float), shape or ())
    elif d.dist == "normal":
        # a zero std still consumes its draws: the other variables' samples do not depend on it
        value = mean + np.asarray(p["std"], dtype=float) * rng.standard_normal(shape)
    else:
        if "half_width" in p:
            lo, hi = mean - np.asarray(p["half_width"], float), mean + np.asarray(p["half_width"], float)
        else:
            lo, hi = np.asarray(p["low"], float), np.asarray(p["high"], float)
        value = lo + (hi - lo) * rng.random(shape)
    return [float(v) for v in np.atleast_1d(value)] if size is not None else float(value)


def sample_deviations(spec: CampaignSpec, nominal: Mechanism, i: int) -> dict[str, Any]:
    """The as-built deviations of sample ``i`` (variables in sorted key order, then the pulley
    offsets in the mechanism's pulley order)."""
    rng = np.random.default_rng(np.random.SeedSequence([spec.seed, int(i)]))
    out: dict[str, Any] = {}
    config = nominal.config
    for key in sorted(spec.variables):
        d = spec.variables[key]
        nominal_value = config.get(key) if "mean" not in d.params else None
        if nominal_value is None and "mean" not in d.params and d.dist != "fixed" and not (
                d.dist == "uniform" and "low" in d.params):
            raise SpecError(f"{spec.source}: variables.{key}: the nominal {nominal.name} has no value of '{key}' to "
                            "centre on; give 'mean'")
        if isinstance(nominal_value, bool) or (nominal_value is not None and not isinstance(nominal_value, (int, float))):
            raise SpecError(f"{spec.source}: variables.{key}: '{key}' is not a number in {nominal.name} "
                            f"({nominal_value!r}); only numeric keys can be random")
        out[key] = _draw(d, 0.0 if nominal_value is None else float(nominal_value), None, rng)
    if spec.offsets:
        names = pulley_names(nominal)
        if not names:
            raise SpecError(f"{spec.source}: variables.pulley_offsets: {nominal.name} has no frame pulleys")
        unknown = [n for n in spec.offsets if n != "*" and n not in names]
        if unknown:
            raise SpecError(f"{spec.source}: variables.pulley_offsets: {nominal.name} has no pulley {unknown[0]!r} "
                            f"(pulleys: {', '.join(names)}; '*' for every other one)")
        offsets = {}
        for name in names:
            d = spec.offsets.get(name, spec.offsets.get("*"))
            if d is not None:
                offsets[name] = _draw(d, 0.0, nominal.dof, rng)
        out["pulley_offsets"] = offsets
    return out


def sample_robot(spec: CampaignSpec, nominal: Mechanism, i: int) -> Mechanism:
    """The analytic model of sample ``i`` as built (errors name the spec's variables)."""
    return as_built_mechanism(nominal, sample_as_built(spec, nominal, i))


def sample_as_built(spec: CampaignSpec, nominal: Mechanism, i: int) -> AsBuilt:
    return parse_as_built(sample_deviations(spec, nominal, i), f"{spec.source}: variables (sample {i})")
