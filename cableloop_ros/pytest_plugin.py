"""pytest plugin (entry point ``cableloop`` in the ``pytest11`` group): fixtures that start the
cableloop suite in-process on a fresh ROS domain id, for launch-free integration tests.

Fixtures:

* ``cableloop_suite``: a running suite (kinematics, driver, monitor) in lock-step mode on the
  default mechanism, yielded as a :class:`cableloop_ros.testing.SuiteHandle`; configure it with
  ``@pytest.mark.cableloop(mechanism=..., mode=..., nodes=..., overrides=..., parameters=...,
  as_built=...)``; ``as_built`` (an as-built file, or a mapping of deviations) makes the driver
  simulate that robot while the kinematics and monitor nodes keep the nominal model.
* ``cableloop_suite_factory``: ``start(**same options)`` for several suites or custom set-ups;
  everything started is stopped at teardown.

A test in which any node published an internal ERROR (an exception ``@guarded`` caught, i.e. a
bug rather than bad input) fails at teardown, with the errors listed.

Option ``pytest --cableloop-as-built FILE``: every suite these fixtures start simulates the robot
of FILE unless its test names ``as_built`` itself (run a test suite against your robot as built).

Importing this module is cheap: rclpy is only imported when a fixture is used.
"""
from __future__ import annotations

import os
from typing import Any, Callable, Iterator

import pytest


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.getgroup("cableloop").addoption(
        "--cableloop-as-built", metavar="FILE", default=None,
        help="as-built file of the robot every cableloop suite fixture simulates (default: the nominal mechanism)")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "cableloop(**options): options of the cableloop_suite fixture "
                            "(mechanism, mode, nodes, overrides, parameters, as_built)")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture
def cableloop_suite_factory(request: pytest.FixtureRequest) -> Iterator[Callable[..., Any]]:
    from cableloop_ros.testing import start_suite
    started: list[Any] = []
    as_built = request.config.getoption("--cableloop-as-built", default=None)

    def start(**options: Any) -> Any:
        if as_built is not None:
            options.setdefault("as_built", as_built)
        handle = start_suite(**options)
        started.append(handle)
        return handle

    yield start
    errors = []
    for handle in reversed(started):
        errors += internal_errors(handle)
        handle.suite.stop()
    if errors:
        pytest.fail("a node published an internal ERROR (a bug caught by @guarded): " + "; ".join(errors), pytrace=False)


def internal_errors(handle: Any) -> list[str]:
    """Internal ERRORs of a handle's suite: kept by its nodes, and seen by its probe from any node
    (standalone ones too). ``@guarded`` keeps a node alive through a bug; this keeps the bug from
    passing a test unnoticed."""
    found = [f"{node.get_name()}: {text}" for node in handle.suite.nodes.values()
             for text in getattr(node, "internal_errors", ())]
    for stamp, name, level, message in list(handle.probe.status_log):
        if name.endswith(": internal") and level == "ERROR":
            text = f"{name.split(':')[0]}: {message}"
            if text not in found:
                found.append(text)
    return found


@pytest.fixture
def cableloop_suite(request: pytest.FixtureRequest, cableloop_suite_factory: Callable[..., Any]) -> Any:
    marker = request.node.get_closest_marker("cableloop")
    options = dict(marker.kwargs) if marker else {}
    return cableloop_suite_factory(**options)
