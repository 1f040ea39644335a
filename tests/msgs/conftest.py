"""rclpy contexts for the tests of tests/msgs (domain ids 60..79 belong to msgs/bag tests)."""
import os

import pytest


@pytest.fixture
def ros_context():
    """``ros_context(domain_id)`` -> an initialised Context of its own, shut down afterwards."""
    import rclpy
    from rclpy.context import Context

    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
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
