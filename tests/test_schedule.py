"""Scheduled times land on the nearest control tick, computed once, whatever the float rounding."""

import math

import pytest

from masnet_mj.schedule import tick_of


def test_a_time_on_the_grid_is_its_own_tick_despite_a_summed_clock():
    clock = 0.0
    for k in range(1, 3001):
        clock += 0.02  # the drifting clock the loop no longer compares
        assert tick_of(clock, 50.0) == k
    assert clock != 60.0  # it drifted (to 60.00000000000378): the rule absorbs it


@pytest.mark.parametrize("rate", [50.0, 30.0, 7.0, 1000.0])
def test_decimal_times_map_to_the_nearest_tick(rate):
    for k in range(0, 2000, 7):
        t = round(k / rate, 9)  # what a user writes in a file
        assert tick_of(t, rate) == k


def test_off_grid_times_move_by_at_most_half_a_period_and_halves_round_later():
    assert tick_of(15.009, 50.0) == 750  # 0.45 of a period after tick 750
    assert tick_of(15.011, 50.0) == 751  # 0.55 of a period after it
    assert tick_of(0.01, 50.0) == 1  # exactly half: the later tick
    for t in (0.0, 0.004, 0.013, 3.3333, 41.27):
        assert abs(tick_of(t, 50.0) / 50.0 - t) <= 0.5 / 50.0 + 1e-12
    assert tick_of(0.0, 50.0) == 0 and math.isclose(tick_of(1e-12, 50.0), 0)
