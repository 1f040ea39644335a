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


@pytest.fixture
def ros_context():
    """``ros_context(domain_id)`` -> an initialised rclpy Context of its own (domain ids 60..79
    belong to the msgs and bag tests), shut down after the test."""
    import rclpy
    from rclpy.context import Context

    contexts = []

    def make(domain_id: int) -> Context:
        assert 60 <= domain_id <= 79
        context = Context()
        rclpy.init(context=context, domain_id=domain_id)
        contexts.append(context)
        return context

    yield make
    for context in contexts:
        if context.ok():
            rclpy.shutdown(context=context)
