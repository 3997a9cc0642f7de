import dataclasses

import numpy as np
import pytest

from masnet_mj.exceptions import ScenarioError
from masnet_mj.scenario import ROBOT_RADIUS, Scenario, load_scenario


def _write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _error(tmp_path, text, overrides=()):
    path = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, overrides)
    return str(info.value).replace(str(path), "FILE")


def test_shipped_scenarios_load(scenario_dir):
    for path in sorted(scenario_dir.glob("paper-*.toml")):
        s = load_scenario(path)
        assert s.name == path.stem
        assert s.robots.count == 12
        if s.name.startswith("paper-"):  # the paper's four sources; neutralize-* set their own
            assert s.sources.positions == ((0.3, 0.3), (0.3, 0.7), (0.7, 0.3), (0.7, 0.7))


def test_empty_file_gives_defaults(tmp_path):
    s = load_scenario(_write(tmp_path, ""))
    assert dataclasses.replace(s, path="<defaults>") == Scenario()
    assert s.control.substeps == 5
    assert s.n_ticks == 2000


def test_scenario_is_frozen(tmp_path):
    s = load_scenario(_write(tmp_path, ""))
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.seed = 3  # type: ignore[misc]


def test_overrides_and_seed(tmp_path):
    s = load_scenario(
        _write(tmp_path, "[policy]\nalgorithm = 'cvt'\n"),
        ["policy.algorithm=consensus", "sensors.grid=[20, 30]", "duration=2"],
        seed=9,
    )
    assert s.policy.algorithm == "consensus"
    assert s.sensors.grid == (20, 30)
    assert s.sensors.n_sensors == 600
    assert (s.duration, s.seed) == (2.0, 9)


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match=r"nope\.toml: file not found$"):
        load_scenario(tmp_path / "nope.toml")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("seed = [", "FILE: malformed TOML: "),
        ("colour = 1", "FILE: colour: unknown key. Available keys: name, description, seed, "),
        ("[robots]\ncolour = 1", "FILE: robots.colour: unknown key. Available keys: count, "),
        ("[robots]\ncount = 'x'", "FILE: robots.count: must be an integer, got a string"),
        ("[robots]\ncount = 1.5", "FILE: robots.count: must be an integer, got a number"),
        ("[robots]\ncount = 0", "FILE: robots.count: must be positive, got 0"),
        ("[sensors]\ngrid = [100, -1]", "FILE: sensors.grid[1]: must be positive, got -1"),
        ("[sensors]\ngrid = [100]", "FILE: sensors.grid: must be a list of 2 integer, got 1 items"),
        ("[field]\ndecay = nan", "FILE: field.decay: must be finite, got nan"),
        ("[field]\namplitude = inf", "FILE: field.amplitude: must be finite, got inf"),
        ("duration = -1.0", "FILE: duration: must be positive, got -1.0"),
        (
            "[policy]\nalgorithm = 'lloyd'",
            "FILE: policy.algorithm: unknown value 'lloyd'. Available: cvt, consensus, cvt-exact, power-equitable",
        ),
        (
            "[sources]\npositions = [[0.3, 1.2]]",
            "FILE: sources.positions[0]: (0.3, 1.2) is outside the arena [0, 1]^2",
        ),
        (
            "[robots]\ncount = 2\npositions = [[0.5, 0.5], [0.5, 0.01]]",
            "FILE: robots.positions: robot 1 at (0.5, 0.01) leaves its hull outside the arena",
        ),
        (
            "[robots]\ncount = 2\npositions = [[0.5, 0.5], [0.51, 0.5]]",
            "FILE: robots.positions: robots 0 and 1 overlap",
        ),
        (
            "[robots]\ncount = 3\npositions = [[0.5, 0.5]]",
            "FILE: robots.positions: has 1 positions for robots.count = 3",
        ),
        ("[sources]\namplitudes = [0.6]", "FILE: sources.amplitudes: has 1 values for 4 sources"),
        (
            "[control]\nrate = 30.0",
            "FILE: control.timestep: the control period 1/30 s is not a whole number of 0.004 s physics steps",
        ),
        (
            "[robots]\ncount = 100",
            "FILE: robots.min_separation: 100 robots 0.045 m apart do not fit in robots.start_box",
        ),
        (
            "[policy]\nalgorithm = 'consensus'\nba_edges = 4",
            "FILE: policy.ba_edges: must be at most 3 (the seed graph has 3 nodes)",
        ),
        ("robots = 3", "FILE: robots: must be a table"),
        (
            "[sources]\nmotion = 'drift'\npositions = [[0.05, 0.5]]",
            "FILE: sources.positions: source 0 at (0.05, 0.5) is closer than sources.margin to a wall",
        ),
    ],
)
def test_bad_input_names_file_key_and_reason(tmp_path, text, message):
    assert _error(tmp_path, text).startswith(message)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("robots.count=-3", "--set: robots.count: must be positive, got -3"),
        ("policy.algo=cvt", "--set: policy.algo: unknown key. Available keys: algorithm, "),
        ("nothing", "--set: nothing: expected section.key=value"),
        (
            "camera.fov=3",
            "--set: camera.fov: unknown key. Available sections: arena, field, sensors,",
        ),
        ("policy.algorithm=lloyd", "--set: policy.algorithm: unknown value 'lloyd'. Available: "),
    ],
)
def test_bad_override_names_set(tmp_path, override, message):
    assert _error(tmp_path, "", [override]).startswith(message)


def test_robot_radius_constant_matches_model():
    import numpy as np

    from masnet_mj.world import World

    world = World.build(np.array([[0.5, 0.5]]), np.zeros((0, 2)))
    assert world.hull_radius == ROBOT_RADIUS
    np.testing.assert_allclose(world.model.jnt_range[:2], [[0.02, 0.98], [0.02, 0.98]])


def test_set_of_a_whole_table_merges_into_the_files(scenario_dir):
    from masnet_mj.scenario import load_scenario

    path = scenario_dir / "paper-static-consensus.toml"
    merged = load_scenario(path, ["policy={encroach_gain=0.5}", "safety={max_speed=0.2}"])
    assert merged.policy.algorithm == "consensus" and merged.policy.encroach_gain == 0.5
    assert merged.safety.mode == "mink" and merged.safety.max_speed == 0.2


def test_set_of_a_table_with_an_unknown_key_names_it(scenario_dir):
    import pytest

    from masnet_mj.exceptions import ScenarioError
    from masnet_mj.scenario import load_scenario

    with pytest.raises(ScenarioError) as info:
        load_scenario(scenario_dir / "paper-static-cvt.toml", ["policy={bogus=1}"])
    assert str(info.value).startswith("--set: policy.bogus: unknown key. Available keys: ")


def test_a_scenario_file_is_read_no_further_than_its_bound(tmp_path):
    import pytest

    from masnet_mj.exceptions import ScenarioError
    from masnet_mj.scenario import load_scenario

    with pytest.raises(ScenarioError) as info:
        load_scenario("/dev/zero")
    assert str(info.value) == "/dev/zero: is larger than 1 MiB"


@pytest.mark.parametrize("count", [100, 300, 1000])
def test_swarm_scenarios_scale_the_paper_up(scenario_dir, count):
    from masnet_mj.layout import start_positions

    s = load_scenario(scenario_dir / f"swarm-{count}.toml")
    assert s.name == f"swarm-{count}" and s.robots.count == count
    # The paper's density, 12 robots per square metre, to within a fifth.
    assert 0.8 < count / s.arena_size**2 / 12 < 1.25
    assert s.sensors.n_sensors == pytest.approx(1000 * count, rel=0.01)
    assert len(s.sources.positions) >= 9 and len(set(s.source_decays())) > 1
    assert (s.safety.mode, s.policy.algorithm) == ("mink", "consensus")
    start = start_positions(s)
    (x0, y0), (x1, y1) = s.start_region
    assert np.all((start >= (x0, y0)) & (start <= (x1, y1)))
    assert x1 <= s.arena_size / 4  # packed in the south-west corner, as in the paper
