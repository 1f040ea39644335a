"""Project-wide test set-up: environment for ROS 2 and MuJoCo, hypothesis profile, helpers."""
from __future__ import annotations

import os

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import HealthCheck, settings  # noqa: E402

settings.register_profile("cableloop", deadline=None, max_examples=60, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("cableloop")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
