"""Fixtures of the bag tests: sample messages (the rclpy contexts come from tests/conftest.py)."""
import pytest



@pytest.fixture
def samples():
    """(topic, message) pairs: 3 messages of every msgs_py topic, interleaved."""
    from bag.helpers import sample
    from msgs_py import topics as T
    return [(t.name, sample(t.name, i)) for i in range(3) for t in T.ALL_TOPICS]
