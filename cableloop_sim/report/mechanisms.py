"""Mechanisms the analyses use. The two thesis variants they need besides the contract's seven
are shipped configs too: ``planar_simple_spool`` (the Fig. 3.1a concept of Sec. 3.2, family
``planar_spool_spring``) and ``planar_three_loop_thesis`` (the example geometry of Sec. 2.7)."""
from __future__ import annotations

from typing import Any

from ..config import ALIASES, available_mechanisms, read_yaml, resolve_path
from ..mechanism import Mechanism
from ..registry import family_class, load_mechanism


def load_any(name: str, **overrides: Any) -> Mechanism:
    """``load_mechanism`` (kept as the analyses' single entry point)."""
    return load_mechanism(name, **overrides)


def _schema(name: str) -> dict[str, Any]:
    path = resolve_path(name)
    return family_class(read_yaml(path).get("family", ""), str(path)).full_schema()


def applicable(name: str, key: str) -> bool:
    """Whether a flat override name applies to mechanism ``name``."""
    flat = {k for fields in _schema(name).values() for k in fields}
    return all(t in flat for t in ALIASES.get(key, (key,)))


def known_mechanisms() -> list[str]:
    return available_mechanisms()
