"""The real-time driver's catch-up rule (``driver_node.catch_up``): a late tick makes up a small
lateness at once and a long stall over a few ticks, and the backlog stays bounded whenever the
host can step faster than real time."""
from __future__ import annotations

import pytest

from cableloop_ros.driver_node import CATCH_UP_CHUNKS, catch_up


def test_catch_up_steps_what_is_due_within_its_bounds():
    for behind in range(0, 300):
        n = catch_up(behind)
        assert 0 <= n <= min(behind, 50)
        assert n >= min(behind, CATCH_UP_CHUNKS)  # a small lateness is made up at once
        if behind > CATCH_UP_CHUNKS:
            assert n >= min(behind / 2, 50)  # a long stall: at least half the backlog per tick


@pytest.mark.parametrize("busy_periods", [0.5, 2.0, 3.75, 10.0, 30.0])
def test_the_backlog_stays_bounded_when_the_executor_is_busy(busy_periods):
    """Each turn of the executor, other callbacks hold it for ``busy_periods`` publish periods and
    every stepped period costs 0.2 of one (the host runs 5x faster than real time): simulated,
    the lag settles instead of growing."""
    behind, worst = 0.0, []
    for turn in range(2000):
        n = catch_up(int(behind))
        behind += busy_periods + 0.2 * n - n  # time passes while busy and while stepping
        behind = max(behind, 0.0) + 1.0  # the timer period itself
        worst.append(behind)
    assert max(worst[1000:]) <= max(worst[:1000]) + 1e-9  # no growth in the second half
    assert max(worst[1000:]) < 4 * (busy_periods + 1) + CATCH_UP_CHUNKS + 2
