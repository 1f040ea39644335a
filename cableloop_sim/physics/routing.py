"""Which module lays out the routing of each mechanism family, and the one function that builds
and compiles a family's MuJoCo model. Below :mod:`.simulator` and the package, so both import it
without a circle; the family modules are imported on first use (MuJoCo stays unimported until then).
"""
from __future__ import annotations

import importlib
from typing import Any

from ..errors import NotApplicableError
from .builder import ModelBuilder

#: mechanism family -> the module of ``cableloop_sim.physics`` that lays out its routing.
ROUTINGS: dict[str, str] = {
    "planar_spring_loaded_symmetric": "spring_loaded",
    "spatial_spring_loaded_symmetric": "spring_loaded",
    "planar_spring_loaded_nonsymmetric": "spring_loaded",
    "planar_spool_spring": "spring_loaded",
    "planar_spool": "spool",
    "spatial_spool": "spool",
    "planar_three_loop": "three_loop",
    "planar_decoupled": "decoupled",
}


def build_model(mech: Any, timestep: float | None = None):
    """Build and compile the model of ``mech``: a :class:`~.builder.BuiltModel` (spec, model,
    cable calibration)."""
    family = getattr(mech, "family", "")
    if family not in ROUTINGS:
        raise NotApplicableError(f"{mech.name}: no MuJoCo routing for family {family!r} (known: {', '.join(ROUTINGS)})")
    module = importlib.import_module(f"{__package__}.{ROUTINGS[family]}")
    builder = ModelBuilder(mech, timestep)
    module.build(builder)
    return builder.finish()
