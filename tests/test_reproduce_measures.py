"""Per-run measures of the claims, and the verdict rule."""

from __future__ import annotations

import numpy as np
import pytest

from masnet_mj.reproduce import Claim, measures, verdict


def test_idle_robots_count_workloads_far_below_the_mean():
    assert measures.idle_robots(np.array([1.0, 1.0, 1.0, 0.01])) == 1
    assert measures.idle_robots(np.zeros(4)) == 0


def test_matched_distance_ignores_the_robots_order():
    a = np.array([[0.1, 0.1], [0.9, 0.9], [0.5, 0.2]])
    assert measures.matched_distance(a, a[::-1]) == 0.0
    assert np.isclose(measures.matched_distance(a, a + np.array([0.0, 0.01])), 0.01)


def test_robots_per_source_sums_to_the_robots():
    robots = np.array([[0.1, 0.1], [0.2, 0.1], [0.9, 0.9]])
    sources = np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert measures.robots_per_source(robots, sources).tolist() == [2, 1, 0]


def test_tail_speed_of_a_uniform_motion_is_its_speed():
    t = np.linspace(0, 10, 101)
    positions = np.zeros((101, 2, 2))
    positions[:, :, 0] = 0.03 * t[:, None]
    assert np.isclose(measures.tail_speed(t, positions), 0.03)


def test_mode_switch_rate_counts_changes_per_robot_per_second():
    t = np.arange(8.0)
    modes = np.array([[0, 0]] * 6 + [[1, 0], [0, 0]])  # tail: rows 6, 7 -> one switch
    assert measures.mode_switch_rate(t, modes) == 0.5


def test_verdict_is_computed_from_the_share_of_seeds_meeting_the_whole_criterion():
    assert verdict(0.9) == "reproduced" and verdict(0.5) == "partly"
    assert verdict(0.4) == "not reproduced"


def _claim(*parts: tuple[bool, ...]) -> Claim:
    return Claim("C0", "", "", "", parts, {})


def test_a_claim_passes_only_on_what_it_says():
    # C7 as measured: part (a) on 19 of 20 seeds, part (b) on none. The old rule (any part
    # on >= 50 % of the seeds) said "partly"; no seed meets the claim.
    c7 = _claim((True,) * 19 + (False,), (False,) * 20)
    assert c7.fractions == (0.95, 0.0) and c7.met == 0.0
    assert c7.verdict == "not reproduced"
    # Each part on 60 % of the seeds, but on different seeds: 20 % meet both.
    a = (True, True, True, False, False)
    b = (False, False, True, True, True)
    assert _claim(a, b).met == pytest.approx(0.2) and _claim(a, b).verdict == "not reproduced"
    # The same shares on the same seeds: 60 % meet both -> partly.
    assert _claim(a, a).met == pytest.approx(0.6) and _claim(a, a).verdict == "partly"
    assert _claim((True,) * 10, (True,) * 9 + (False,)).verdict == "reproduced"
