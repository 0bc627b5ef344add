"""The step-indexed segment lookup every schedule shares (agents.baselines.schedule_segment)."""

import pytest

from agents.baselines import control_step, edge_steps, schedule_segment

EDGES = (0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 75.0, 500.0)


@pytest.mark.parametrize("step, segment", [(0, 0), (1, 1), (3, 3), (4, 4), (5, 5), (6, 6), (7, 6), (8, 7), (9, 7), (99, 9)])
def test_the_segment_of_a_step_is_the_schedules(step, segment):
    assert schedule_segment(EDGES, step, 5.0) == segment


def test_edges_off_the_grid_start_at_the_next_step():
    assert list(edge_steps((0.0, 7.0, 10.0, 12.5), 5.0)) == [0, 2, 2, 3]
    assert list(edge_steps((0.0, 0.3, 0.7), 0.1)) == [0, 3, 7]  # 0.3 / 0.1 = 2.9999999999999996: on the grid


def test_a_clock_a_few_ulps_off_rounds_to_its_step():
    assert control_step(14.999999999999998, 5.0) == 3 and control_step(24.9999999999999, 5.0) == 5
    assert control_step(15.000000000000002, 5.0) == 3
