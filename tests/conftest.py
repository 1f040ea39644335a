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


@pytest.fixture(scope="session", autouse=True)
def _work_in_a_temporary_directory(tmp_path_factory):
    """The tests run in a temporary working directory, not the checkout: MuJoCo writes its
    MUJOCO_LOG.TXT in the working directory on a warning, and a command that writes relative
    paths (bags/, report/) must not leave files in the repository either."""
    before = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("cwd"))
    yield
    os.chdir(before)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def lease_domain():
    """``lease_domain()`` -> a ROS domain id leased host-wide for this test (``DomainLease``), so
    test runs in parallel (other checkouts, CI) never share one; released at teardown."""
    from cableloop_ros.suite import DomainLease

    leases = []

    def make() -> int:
        leases.append(DomainLease())
        return leases[-1].domain_id

    yield make
    for lease in leases:
        lease.release()


@pytest.fixture
def domain_id(lease_domain) -> int:
    """One leased ROS domain id for the test."""
    return lease_domain()


@pytest.fixture
def ros_context(lease_domain):
    """``ros_context()`` -> an initialised rclpy Context of its own on a leased domain id, shut
    down after the test."""
    import rclpy
    from rclpy.context import Context

    contexts = []

    def make() -> Context:
        context = Context()
        rclpy.init(context=context, domain_id=lease_domain())
        contexts.append(context)
        return context

    yield make
    for context in contexts:
        if context.ok():
            rclpy.shutdown(context=context)
