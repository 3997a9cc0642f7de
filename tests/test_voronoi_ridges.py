"""A run's memo of the robots' ridges hands back what the plain function computes, and only it."""

from __future__ import annotations

import numpy as np
import pytest

from masnet_mj.voronoi_ridges import RidgeMemo, Ridges, ridges


def _points(seed: int, n: int = 80) -> np.ndarray:
    return np.random.default_rng(seed).uniform(0.05, 0.95, (n, 2))


def _assert_same_ridges(got: Ridges, expected: Ridges) -> None:
    np.testing.assert_array_equal(got.pairs, expected.pairs)
    np.testing.assert_array_equal(got.ends, expected.ends)
    assert got.sound == expected.sound


def test_a_memo_gives_the_plain_functions_ridges() -> None:
    points = _points(0)
    _assert_same_ridges(RidgeMemo().ridges(points, 3.0), ridges(points, 3.0))


def test_the_plain_function_keeps_nothing() -> None:
    points = _points(0)
    assert ridges(points, 3.0) is not ridges(points, 3.0)


def test_a_smaller_disk_on_the_same_points_reuses_the_kept_ridges() -> None:
    memo, points = RidgeMemo(), _points(1)
    first = memo.ridges(points, 3.0)
    assert memo.ridges(points.copy(), 2.0) is first  # the same bytes, not the same array
    assert memo.ridges(points, 3.0) is first


def test_a_larger_disk_is_computed_again_with_rays_that_reach_it() -> None:
    memo, points = RidgeMemo(), _points(1)
    near = memo.ridges(points, 2.0)
    far = memo.ridges(points, 30.0)
    assert far is not near
    _assert_same_ridges(far, ridges(points, 30.0))
    assert np.hypot(*far.ends[:, 1].T).max() > 30.0  # an unbounded ridge leaves the disk
    assert memo.ridges(points, 2.0) is far  # the larger one is kept


def test_other_points_are_computed_again() -> None:
    memo, points = RidgeMemo(), _points(2)
    first = memo.ridges(points, 3.0)
    moved = points.copy()
    moved[0, 0] += 1e-12  # 1e-12 m apart is other points
    again = memo.ridges(moved, 3.0)
    assert again is not first
    _assert_same_ridges(again, ridges(moved, 3.0))
    assert memo.ridges(points, 2.0) is not first  # only the last points are kept


def test_two_memos_do_not_share_an_entry() -> None:
    # Two runs, each with its own memo: one run's robots never evict the other's ridges.
    one, other = RidgeMemo(), RidgeMemo()
    mine, theirs = _points(3), _points(4)
    kept = one.ridges(mine, 3.0)
    other.ridges(theirs, 3.0)
    assert one.ridges(mine, 3.0) is kept


def test_a_failed_diagram_is_not_kept() -> None:
    memo, points = RidgeMemo(), _points(7)
    kept = memo.ridges(points, 3.0)
    collinear = np.column_stack([np.linspace(0.1, 0.9, 5), np.full(5, 0.5)])
    with pytest.raises(ValueError, match="Voronoi diagram failed"):
        memo.ridges(collinear, 3.0)
    assert memo.ridges(points, 3.0) is kept


def test_shared_ridges_are_read_only() -> None:
    got = RidgeMemo().ridges(_points(8), 3.0)
    assert not got.pairs.flags.writeable and not got.ends.flags.writeable
