"""The catalogue of analyses: find one by name, list them in chapter order, run one.

Kept apart from :mod:`.core` (the registry's machinery, results, plotting) so that the chapters
import :mod:`.core` and only this module imports the chapters: the report package has no import
circle. The chapters register themselves on first use, so importing the package stays cheap.
"""
from __future__ import annotations

import math
import re
from typing import Any

from ..errors import InputError
from .core import REGISTRY, THESIS_UNIT, Analysis, MechSpec, Result, coerce_option
from .mechanisms import known_mechanisms
from .progress import Progress, silent


def get_analysis(name: str) -> Analysis:
    _load_chapters()
    if not isinstance(name, str) or name not in REGISTRY:
        close = [n for n in REGISTRY if isinstance(name, str) and (name in n or n in name)]
        hint = f" (did you mean {', '.join(close)}?)" if close else ""
        raise InputError(f"unknown analysis {name!r}{hint}; known analyses: {', '.join(sorted(REGISTRY))}")
    return REGISTRY[name]


def analyses() -> list[Analysis]:
    """Every registered analysis, in chapter order."""
    _load_chapters()
    return sorted(REGISTRY.values(), key=lambda a: (a.chapter, _figure_key(a.figure), a.name))


def _figure_key(ref: str) -> tuple[float, ...]:
    nums = re.findall(r"(\d+)\.(\d+)", ref)
    return tuple(float(a) * 100 + float(b) for a, b in nums[:1]) or (0.0,)


def _load_chapters() -> None:
    from . import ch2, ch3, ch4, ch5, ch6, ch7, friction, limits  # noqa: F401  (they register themselves)


def run_analysis(name: str, mechanism: str | None = None, overrides: dict[str, Any] | None = None,
                 options: dict[str, Any] | None = None, progress: Progress | None = None,
                 quick: bool = False) -> Result:
    """Run analysis ``name`` on ``mechanism`` (default: the figure's) with the thesis's
    parameters, the user's ``overrides`` (``load_mechanism`` names) and ``options``."""
    a = get_analysis(name)
    mech = a.mechanisms[0] if mechanism is None else mechanism
    if mech not in a.mechanisms:
        known = known_mechanisms()
        what = "" if mech in known else f" (not a known mechanism: {', '.join(known)})"
        raise InputError(f"analysis {name!r} works on {', '.join(a.mechanisms)}, not {mech!r}{what}")
    opts = {o.name: coerce_option(o, o.default) for o in a.options}
    if quick:
        opts.update({k: coerce_option(a.option(k), v) for k, v in a.quick.items()})
    for key, value in (options or {}).items():
        opts[key] = coerce_option(a.option(key), value)
    user = dict(overrides or {})
    for key, value in user.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise InputError(f"override {key} must be finite, got {value!r}")
    units = {} if a.as_configured else THESIS_UNIT.get(mech, {})
    spec = MechSpec(mech, {**units, **a.thesis}, user)
    spec.load()  # fail early, with the config's message, on a bad override
    progress = progress or silent()
    try:
        result = a.fn(spec, opts, progress)
    finally:
        progress.close()
    result.summary.setdefault("mechanism", mech)
    result.summary.setdefault("overrides", user)
    return result
