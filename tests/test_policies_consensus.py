import numpy as np

from masnet_mj.graph import adjacency
from masnet_mj.policies import MODE_CVT, MODE_ENCROACH, cvt_targets
from masnet_mj.policies.consensus import consensus_targets, encroach_threshold


def test_cvt_targets_are_centroids():
    c = np.random.default_rng(0).uniform(0, 1, (6, 2))
    t = cvt_targets(c)
    np.testing.assert_array_equal(t.positions, c)
    assert np.all(t.modes == MODE_CVT)
    np.testing.assert_array_equal(t.gains, 1.0)


def test_encroach_threshold_is_eq9_clamped():
    own = np.array([0.1, 0.1, 0.1, 0.0, 0.0, 0.2])
    busiest = np.array([0.1, 0.15, 0.5, 0.3, 0.0, 0.2])
    np.testing.assert_allclose(encroach_threshold(own, busiest), [0.0, 0.5, 1.0, 1.0, 0.0, 0.0])


def _line():
    robots = np.array([[0.1, 0.5], [0.3, 0.5], [0.5, 0.5], [0.7, 0.5]])
    centroids = robots + 0.01
    masses = np.array([0.05, 0.1, 0.3, 0.1])
    links = np.array([[0, 1], [1, 2], [2, 3]])
    return robots, centroids, masses, adjacency(4, links)


def test_busiest_robot_never_encroaches():
    robots, centroids, masses, adj = _line()
    for seed in range(50):
        t = consensus_targets(robots, centroids, masses, adj, np.random.default_rng(seed), 0.3)
        assert t.modes[2] == MODE_CVT
        np.testing.assert_array_equal(t.positions[2], centroids[2])


def test_encroaching_robot_heads_to_busiest_neighbour_with_gentle_gain():
    robots, centroids, masses, adj = _line()
    seen = set()
    for seed in range(200):
        t = consensus_targets(robots, centroids, masses, adj, np.random.default_rng(seed), 0.3)
        for i in np.flatnonzero(t.modes == MODE_ENCROACH):
            seen.add(i)
            m = {0: 1, 1: 2, 3: 2}[i]  # busiest in N_i (self included)
            assert t.leaders[i] == m
            np.testing.assert_array_equal(t.positions[i], robots[m])
            assert t.gains[i] == 0.3
    assert seen == {0, 1, 3}


def test_encroach_frequency_matches_rho0():
    # rho0 for robot 0 is |0.1 - 0.05| / 0.05 = 1 (clamped); robot 3: |0.3-0.1|/0.1 -> 1;
    # use a milder case to check the probability itself.
    robots = np.array([[0.2, 0.5], [0.6, 0.5]])
    masses = np.array([0.1, 0.13])  # rho0 = 0.3 for robot 0
    adj = adjacency(2, np.array([[0, 1]]))
    rng = np.random.default_rng(11)
    hits = sum(
        consensus_targets(robots, robots, masses, adj, rng, 0.5).modes[0] == MODE_ENCROACH
        for _ in range(4000)
    )
    assert abs(hits / 4000 - 0.3) < 0.03


def test_idle_robot_always_encroaches_on_busy_neighbour():
    robots = np.array([[0.2, 0.5], [0.6, 0.5]])
    masses = np.array([0.0, 0.2])
    adj = adjacency(2, np.array([[0, 1]]))
    for seed in range(20):
        t = consensus_targets(robots, robots, masses, adj, np.random.default_rng(seed), 0.3)
        assert t.modes[0] == MODE_ENCROACH


def test_equal_workloads_mean_pure_cvt():
    robots = np.random.default_rng(2).uniform(0, 1, (5, 2))
    masses = np.full(5, 0.1)
    adj = np.ones((5, 5), dtype=bool)
    t = consensus_targets(robots, robots + 0.01, masses, adj, np.random.default_rng(0), 0.3)
    assert np.all(t.modes == MODE_CVT)


def test_settle_tolerance_zeroes_small_relative_gaps_only():
    own = np.array([0.1, 0.1, 0.0])
    busiest = np.array([0.105, 0.2, 0.3])
    # Gaps 5 %, 100 % and an idle robot (ratio taken as 1): only the first is settled.
    np.testing.assert_allclose(encroach_threshold(own, busiest, 0.1), [0.0, 1.0, 1.0])
    np.testing.assert_allclose(encroach_threshold(own, busiest, 0.0), [0.05, 1.0, 1.0], rtol=1e-12)


def _consensus_policy(**policy):
    from masnet_mj.policies.consensus import ConsensusPolicy
    from masnet_mj.scenario import PolicyConfig, Scenario

    return ConsensusPolicy(Scenario(policy=PolicyConfig(algorithm="consensus", **policy)))


def _observation(seed):
    from masnet_mj.partition import Partition
    from masnet_mj.policies import Observation

    rng = np.random.default_rng(seed)
    robots = rng.uniform(0.1, 0.9, (12, 2))
    part = Partition(np.zeros(0, int), rng.uniform(0.01, 0.1, 12), robots + 0.01)
    return Observation(robots, np.zeros((12, 2)), part, np.zeros((0, 2)))


def test_decision_period_keeps_modes_and_leaders_between_decisions():
    policy = _consensus_policy(decision_period=0.1)  # 5 ticks at 50 Hz
    rng = np.random.default_rng(0)
    decisions = [policy.decide(_observation(tick), rng).targets for tick in range(10)]
    for tick in range(1, 5):
        np.testing.assert_array_equal(decisions[tick].modes, decisions[0].modes)
        np.testing.assert_array_equal(decisions[tick].leaders, decisions[0].leaders)
    # One draw per robot per tick whatever the period: the stream is where 10 ticks leave it.
    reference = np.random.default_rng(0)
    reference.uniform(size=12 * 10)
    assert rng.uniform() == reference.uniform()


def test_default_keys_decide_as_the_paper_rule():
    policy = _consensus_policy()
    obs = _observation(3)
    from masnet_mj.voronoi import bounded_voronoi

    adj = adjacency(12, policy.eternal_links, bounded_voronoi(obs.positions, 1.0).neighbours)
    expected = consensus_targets(
        obs.positions,
        obs.partition.centroids,
        obs.partition.masses,
        adj,
        np.random.default_rng(5),
        0.8,
    )
    got = policy.decide(obs, np.random.default_rng(5)).targets
    for a, b in zip(got, expected, strict=True):
        np.testing.assert_array_equal(a, b)


def test_reset_starts_a_run_that_decides_as_the_first():
    policy = _consensus_policy(decision_period=0.1, target_smoothing=0.05)

    def run() -> list:
        rng = np.random.default_rng(7)
        return [policy.decide(_observation(tick), rng).targets for tick in range(7)]

    first = run()
    policy.reset()
    again = run()
    for a, b in zip(first, again, strict=True):
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)


def test_a_new_random_stream_without_reset_continues_the_run():
    # The run's ticks are counted from reset(), not from the identity of the random stream:
    # the third tick of a 5-tick decision period keeps the first tick's choice.
    policy = _consensus_policy(decision_period=0.1)
    first = policy.decide(_observation(0), np.random.default_rng(0)).targets
    policy.decide(_observation(1), np.random.default_rng(1))
    third = policy.decide(_observation(2), np.random.default_rng(2)).targets
    np.testing.assert_array_equal(third.modes, first.modes)
    np.testing.assert_array_equal(third.leaders, first.leaders)
    policy.reset()
    fresh = policy.decide(_observation(2), np.random.default_rng(2)).targets
    expected = _consensus_policy(decision_period=0.1).decide(
        _observation(2), np.random.default_rng(2)
    )
    for x, y in zip(fresh, expected.targets, strict=True):
        np.testing.assert_array_equal(x, y)


def test_the_policys_diagram_reads_the_runs_memo():
    import dataclasses

    from masnet_mj.partition import Partition
    from masnet_mj.policies import Observation
    from masnet_mj.policies.consensus import ConsensusPolicy
    from masnet_mj.scenario import PolicyConfig, Scenario
    from masnet_mj.voronoi import PLAIN_DIAGRAM_ABOVE
    from masnet_mj.voronoi_ridges import RidgeMemo

    class Handing(RidgeMemo):
        def __init__(self):
            super().__init__()
            self.handed = []

        def ridges(self, points, radius):
            got = super().ridges(points, radius)
            self.handed.append(got)
            return got

    n = PLAIN_DIAGRAM_ABOVE + 10  # the policy's diagram reads the plain ridges
    scenario = Scenario(policy=PolicyConfig(algorithm="consensus"))
    robots_config = dataclasses.replace(scenario.robots, count=n, start_box=((0, 0), (1, 1)))
    scenario = dataclasses.replace(scenario, robots=robots_config)
    policy = ConsensusPolicy(scenario)
    rng = np.random.default_rng(8)
    robots = rng.uniform(0.05, 0.95, (n, 2))
    part = Partition(np.zeros(0, int), rng.uniform(0.01, 0.1, n), robots + 0.01)
    memo = Handing()
    kept = memo.ridges(robots, 3.0)  # the tracker's of this tick, for a larger disk
    observation = Observation(robots, np.zeros((n, 2)), part, np.zeros((0, 2)), ridges=memo)
    with_memo = policy.decide(observation, np.random.default_rng(1))
    assert len(memo.handed) == 2 and memo.handed[1] is kept  # no second qhull diagram
    policy.reset()
    without = policy.decide(observation._replace(ridges=None), np.random.default_rng(1))
    np.testing.assert_array_equal(with_memo.temporary_links, without.temporary_links)
    for x, y in zip(with_memo.targets, without.targets, strict=True):
        np.testing.assert_array_equal(x, y)
