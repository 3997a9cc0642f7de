"""The collision row, written once (masnet_mj.safety.rows): its bound and geometry on
hand-computed pairs, and the rows every solver builds from it equal to mink's own."""

from __future__ import annotations

import mink
import numpy as np
import pytest
from mink_groups import GroupProblems
from test_safety_closed_form import random_layout

from masnet_mj.safety import derive_tuning
from masnet_mj.safety.group_qp import GroupQp
from masnet_mj.safety.groups import pairs_within
from masnet_mj.safety.row_limit import HullPairsLimit
from masnet_mj.safety.rows import PairGeometry, RowRule

HULL = 0.02  # models/robot.xml's hull radius [m]
TUNING = derive_tuning(kp=8.0, kd=5.0, dt=0.02, max_speed=0.1, min_distance=0.005)


def test_the_bound_is_gain_over_dt_times_the_gap_left() -> None:
    rule = RowRule(TUNING)
    scale = TUNING.collision_gain / TUNING.dt
    gaps = np.array([-0.001, 0.0, 0.5 * TUNING.min_distance, TUNING.min_distance, 0.03])
    np.testing.assert_allclose(
        rule.room(gaps), scale * (gaps - TUNING.min_distance), rtol=0, atol=1e-15
    )
    bound = rule.bound(gaps)
    assert bound[0] == 0.0  # overlapping hulls: mink's bound
    assert bound[1] < 0.0 and bound[2] < 0.0  # within min_distance: the pair must part
    assert bound[3] == 0.0 and bound[4] > 0.0


def test_a_pair_is_measured_from_the_first_robot_to_the_second() -> None:
    positions = np.array([[0.1, 0.1], [0.4, 0.5], [0.4, 0.5]])
    pairs = PairGeometry.measure(
        positions, np.array([0, 1]), np.array([1, 2]), np.array([0.04, 0.04])
    )
    np.testing.assert_allclose(pairs.distance, [0.5, 0.0], atol=1e-15)
    np.testing.assert_allclose(pairs.gap, [0.46, -0.04], atol=1e-15)
    # 3-4-5 normal; coincident centres get mju_normalize3's (1, 0).
    np.testing.assert_allclose(pairs.normals(), [[0.6, 0.8], [1.0, 0.0]], atol=1e-15)
    step = np.array([[0.01, 0.0], [0.0, -0.01], [0.0, 0.0]])
    # n . (dq_a - dq_b) = 0.6 * 0.01 + 0.8 * 0.01
    assert pairs.take(np.array([0])).closing(step)[0] == pytest.approx(0.014, abs=1e-15)
    np.testing.assert_array_equal(pairs.take(np.array([1])).pairs, [[1, 2]])
    rule = RowRule(TUNING)
    in_range = rule.in_range(pairs)
    assert not in_range[0] and in_range[1]


@pytest.mark.parametrize("k", [2, 6, 15])
def test_the_rows_are_minks_rows(k: int) -> None:
    """The group QP's rows (normals, bounds, pairs), built in numpy, equal the whole-scene QP's
    (HullPairsLimit's, MuJoCo's distances) over a scene of the same robots, row for row."""
    rng = np.random.default_rng([7, k])
    problem = GroupProblems(np.full((k, 2), HULL), np.full((k, 2), 1.0 - HULL), TUNING).problem(k)
    numpy_qp = GroupQp(
        weight=np.ones((k, 2)),
        damping=1e-12,
        site_offset=np.zeros((k, 2)),
        lower=np.full((k, 2), HULL),
        upper=np.full((k, 2), 1.0 - HULL),
        step_limit=np.full((k, 2), TUNING.max_speed * TUNING.dt),
        hull_radius=np.full(k, HULL),
        tuning=TUNING,
    )
    collision = problem.limits[-1]
    assert isinstance(collision, HullPairsLimit)
    rows_seen = 0
    for gap in (0.001, 0.004, 0.02):  # some pairs within min_distance, some beyond reach
        # A box the layout fits in loosely, so that some pairs are in range and some not.
        p = random_layout(rng, k, 1.5 * np.sqrt(k) * (2 * HULL + gap), gap)
        problem.q[problem.qpos_adr] = p
        problem.configuration.update(problem.q)
        minks: mink.Constraint = collision.compute_qp_inequalities(problem.configuration, TUNING.dt)
        pairs, normal, bound = numpy_qp.pair_rows(
            pairs_within(p, 2 * HULL + TUNING.detection_distance), p
        )
        ours = np.zeros((len(pairs), problem.configuration.model.nv))
        for r, (a, b) in enumerate(pairs):
            ours[r, problem.dof_adr[a]] = normal[r]
            ours[r, problem.dof_adr[b]] = -normal[r]
        if minks.G is None:
            assert len(pairs) == 0
            continue
        assert minks.h is not None
        # Same rows, perhaps in another order: sort both by their bound and coefficients.
        order_mink = np.lexsort(np.column_stack([minks.G, minks.h]).T)
        order_ours = np.lexsort(np.column_stack([ours, bound]).T)
        np.testing.assert_allclose(ours[order_ours], minks.G[order_mink], rtol=0, atol=1e-9)
        np.testing.assert_allclose(bound[order_ours], minks.h[order_mink], rtol=1e-9, atol=1e-12)
        rows_seen += len(pairs)
    assert rows_seen > 0


def _minks_rows(limit: mink.CollisionAvoidanceLimit, configuration: mink.Configuration) -> dict:
    """mink's own finite rows, by their pair of geoms: (G row, bound)."""
    constraint = limit.compute_qp_inequalities(configuration, TUNING.dt)
    assert constraint.G is not None and constraint.h is not None
    return {
        tuple(limit.geom_id_pairs[r]): (constraint.G[r], constraint.h[r])
        for r in np.flatnonzero(np.isfinite(constraint.h))
    }


@pytest.mark.parametrize("k", [3, 12, 40])
def test_the_whole_scenes_rows_are_minks_to_the_bit(k: int) -> None:
    """HullPairsLimit measures only the pairs a KD-tree finds in reach, and writes exactly the
    rows of mink's CollisionAvoidanceLimit over every pair (same floats), except inside the
    minimum distance, where mink's bound is 0 and this one the room of RowRule (negative)."""
    rng = np.random.default_rng([11, k])
    problem = GroupProblems(np.full((k, 2), HULL), np.full((k, 2), 1.0 - HULL), TUNING).problem(k)
    ours = problem.limits[-1]
    assert isinstance(ours, HullPairsLimit)
    model = problem.configuration.model
    hulls = [int(g) for g in ours.hulls]
    minks = mink.CollisionAvoidanceLimit(
        model,
        [(hulls, hulls)],
        gain=TUNING.collision_gain,
        minimum_distance_from_collisions=TUNING.min_distance,
        collision_detection_distance=TUNING.detection_distance,
    )
    rule = RowRule(TUNING)
    compared = inside = 0
    # A grid with every neighbour 2 mm apart (inside min_distance), then random layouts.
    side = int(np.ceil(np.sqrt(k)))
    grid = 0.1 + (2 * HULL + 0.002) * np.argwhere(np.ones((side, side)))[:k]
    layouts = [grid] + [
        random_layout(rng, k, 1.5 * np.sqrt(k) * (2 * HULL + gap), gap) for gap in (0.003, 0.02)
    ]
    for p in layouts:
        problem.q[problem.qpos_adr] = p
        problem.configuration.update(problem.q)
        expected = _minks_rows(minks, problem.configuration)
        constraint = ours.compute_qp_inequalities(problem.configuration, TUNING.dt)
        pairs = ours.candidates(problem.configuration.data)
        got = {}
        if constraint.G is not None:
            assert constraint.h is not None
            # The rows follow the candidates in range, in order; map them back to geom pairs.
            distance = np.linalg.norm(p[pairs[:, 1]] - p[pairs[:, 0]], axis=1) - 2 * HULL
            in_range = pairs[distance < TUNING.detection_distance]
            assert len(in_range) == len(constraint.h)
            got = {
                (hulls[a], hulls[b]): (constraint.G[r], constraint.h[r])
                for r, (a, b) in enumerate(in_range)
            }
        assert got.keys() == expected.keys()
        for key, (row, bound) in got.items():
            np.testing.assert_array_equal(row, expected[key][0])
            gap_here = np.linalg.norm(np.subtract(*p[[hulls.index(g) for g in key]])) - 2 * HULL
            if gap_here < TUNING.min_distance:
                inside += 1
                assert bound == pytest.approx(float(rule.room(gap_here)), abs=1e-12)
                assert expected[key][1] == 0.0
            else:
                assert bound == expected[key][1]
            compared += 1
    assert compared > 0 and inside > 0
