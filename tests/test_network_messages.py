"""Robot to robot: messages arrive the delay later, over the links in range, lost at the rate
asked; a robot acts on the last it heard."""

from __future__ import annotations

import numpy as np
import pytest

from masnet_mj.network import delay_ticks
from masnet_mj.network.messages import MessageChannel
from masnet_mj.policies.consensus import consensus_targets
from masnet_mj.policies.targets import MODE_ENCROACH

# Three robots in a row, 0.3 m apart: 0-1 and 1-2 are Voronoi neighbours, 0-2 are not.
ROW = np.array([[0.2, 0.5], [0.5, 0.5], [0.8, 0.5]])


def _channel(n=3, eternal=((0, 2),), *, link_loss=0.0, robot_range=None, in_range=False, delay=0):
    return MessageChannel(
        n,
        np.array(eternal, dtype=np.intp).reshape(-1, 2),
        1.0,
        link_loss=link_loss,
        robot_range=robot_range,
        eternal_in_range=in_range,
        delay_ticks=delay,
        rng=np.random.default_rng(3),
    )


def test_a_robot_holds_where_its_neighbours_were_the_delay_ago():
    # Hand-computed: robot 1 moves 0.01 m in y per tick; with a delay of 2 ticks, at tick 4
    # robot 0 believes robot 1 is where it was at tick 2, (0.5, 0.52), and that its workload
    # is the one it sent then, 2.0; it knows its own position and workload now.
    channel = _channel(delay=2)
    for tick in range(5):
        robots = ROW + np.array([[0.0, 0.0], [0.0, 0.01 * tick], [0.0, 0.0]])
        known = channel.exchange(tick, robots, np.array([1.0, 1.0 + tick / 2, 3.0]))
    np.testing.assert_allclose(known.positions[0, 1], [0.5, 0.52])
    assert known.workloads[0, 1] == 2.0
    np.testing.assert_array_equal(known.positions[1, 1], [0.5, 0.54])
    assert known.workloads[1, 1] == 3.0
    np.testing.assert_array_equal(channel.ages(4), np.full(len(channel.ages(4)), 2))


def test_nobody_is_a_neighbour_before_its_first_message_arrives():
    channel = _channel(delay=3)
    for tick in range(3):
        known = channel.exchange(tick, ROW, np.ones(3))
        np.testing.assert_array_equal(known.adjacency, np.eye(3, dtype=bool))
    known = channel.exchange(3, ROW, np.ones(3))
    # Voronoi neighbours 0-1, 1-2 and the eternal link 0-2: everyone.
    assert known.adjacency.all()


def test_temporary_links_only_within_the_robot_range():
    # 0.3 m apart: a range of 0.35 m keeps 0-1 and 1-2; 0-2 (0.6 m) is eternal and kept.
    known = _channel(robot_range=0.35).exchange(0, ROW, np.ones(3))
    assert known.adjacency.all()
    # Range 0.25 m: no temporary link; the eternal link is held during the task, whatever
    # the distance (the paper's), unless it too is range-limited.
    known = _channel(robot_range=0.25).exchange(0, ROW, np.ones(3))
    assert known.temporary_links.shape == (0, 2)
    assert known.adjacency.tolist() == [
        [True, False, True],
        [False, True, False],
        [True, False, True],
    ]
    known = _channel(robot_range=0.25, in_range=True).exchange(0, ROW, np.ones(3))
    np.testing.assert_array_equal(known.adjacency, np.eye(3, dtype=bool))


def test_a_link_down_under_a_fault_carries_nothing():
    up = np.ones((3, 3), dtype=bool)
    up[0, 1] = up[1, 0] = False
    channel = _channel()
    known = channel.exchange(0, ROW, np.ones(3), links_up=up)
    assert not known.adjacency[0, 1] and not known.adjacency[1, 0] and known.adjacency[1, 2]
    assert channel.sent == 4  # 1-2 and 0-2, both ways


@pytest.mark.parametrize("link_loss", [0.1, 0.5])
def test_messages_are_lost_at_the_link_loss(link_loss):
    rng = np.random.default_rng(0)
    robots = rng.uniform(0.05, 0.95, (40, 2))
    channel = _channel(40, eternal=(), link_loss=link_loss)
    for tick in range(200):
        channel.exchange(tick, robots, np.ones(40))
    assert abs(channel.lost / channel.sent - link_loss) < 4 * np.sqrt(
        link_loss * (1 - link_loss) / channel.sent
    )


def test_everything_lost_leaves_every_robot_alone():
    channel = _channel(link_loss=1.0)
    for tick in range(5):
        known = channel.exchange(tick, ROW, np.arange(3.0))
    np.testing.assert_array_equal(known.adjacency, np.eye(3, dtype=bool))
    assert channel.lost == channel.sent > 0


def test_consensus_drives_toward_where_the_leader_was_heard_of():
    # Robot 1 is the busiest; robot 0 last heard of it at (0.5, 0.52) (two ticks ago), while it
    # is at (0.5, 0.54) now. Robot 0 encroaches (its rho_0 is 1, its own workload being 0):
    # toward the stale position, not the true one.
    channel = _channel(delay=2)
    for tick in range(5):
        robots = ROW + np.array([[0.0, 0.0], [0.0, 0.01 * tick], [0.0, 0.0]])
        known = channel.exchange(tick, robots, np.array([0.0, 5.0, 1.0]))
    targets = consensus_targets(
        robots,
        robots.copy(),
        np.array([0.0, 5.0, 1.0]),
        known.adjacency,
        np.random.default_rng(0),
        0.8,
        known=known,
    )
    assert targets.modes[0] == MODE_ENCROACH and targets.leaders[0] == 1
    np.testing.assert_allclose(targets.positions[0], [0.5, 0.52])
    assert not np.allclose(targets.positions[0], robots[1])


@pytest.mark.parametrize(
    ("delay", "rate", "ticks"),
    [
        (0.0, 50.0, 0),
        (0.1, 50.0, 5),
        (0.5, 50.0, 25),
        (1.0, 50.0, 50),
        (0.001, 50.0, 1),
        (0.03, 50.0, 2),
        (1e300, 50.0, 2001),
    ],
)
def test_delay_in_ticks_is_the_first_tick_at_or_after_the_delay(delay, rate, ticks):
    assert delay_ticks(delay, rate, 2000) == ticks
