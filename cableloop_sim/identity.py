"""The identity of a mechanism: one short hash of its resolved config.

Two processes that load the same robot (same file, same overrides, or a different file with the
same values) get the same identity; any difference in a value the model or the simulator reads
gives another. The nodes publish it in their diagnostics so that the monitor can tell when
standalone nodes run different robots. This is the only function that computes it.
"""
from __future__ import annotations

import hashlib
import json
from typing import Any

from .config import MechanismConfig


def _canonical(value: Any) -> Any:
    """Floats as their shortest repr-stable form, ints as floats (a YAML ``250`` and ``250.0``
    describe the same robot), containers recursively."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    return str(value)


def mechanism_identity(mech_or_config: Any) -> str:
    """16 hex digits of the SHA-256 of the resolved config (name, family and every section;
    the free-text description is left out: it changes nothing the model reads)."""
    config = getattr(mech_or_config, "config", mech_or_config)
    if not isinstance(config, MechanismConfig):
        raise TypeError(f"mechanism_identity needs a Mechanism or MechanismConfig, got {type(mech_or_config).__name__}")
    data = config.to_dict()
    data.pop("description", None)
    text = json.dumps(_canonical(data), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]
