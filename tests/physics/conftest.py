"""Shared set-up of the physics tests: one Simulator per (mechanism, overrides), built once per
session and handed out in a clean state (position mode, no external force)."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from cableloop_sim import load_mechanism

# ``physics_helpers`` sits next to the tests (the suite runs with --import-mode=importlib).
sys.path.insert(0, str(Path(__file__).resolve().parent))


@pytest.fixture(scope="session")
def simulator():
    """``simulator(name, **overrides)`` -> a clean, cached :class:`Simulator`."""
    from cableloop_sim.physics import Simulator

    cache: dict = {}

    def get(name: str, **overrides):
        key = (name, tuple(sorted(overrides.items())))
        if key not in cache:
            cache[key] = Simulator(load_mechanism(name, **overrides))
        sim = cache[key]
        sim.set_actuator_mode("position")
        sim.apply_force(np.zeros(sim.dof))
        return sim

    return get
