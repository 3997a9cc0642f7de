"""A bad value gets the same reason whichever way it comes in: a TOML file, ``--set``, or the
dataclasses' constructors from Python. Only the source in front of the key differs."""

import dataclasses
import math

import numpy as np
import pytest

from masnet_mj.exceptions import ScenarioError
from masnet_mj.scenario import (
    SECTIONS,
    ArenaConfig,
    ControlConfig,
    PolicyConfig,
    RobotConfig,
    Scenario,
    SensorConfig,
    SourceConfig,
    load_scenario,
)

# (settings as dotted keys, key named by the error, class that rejects it from Python, reason)
BAD = [
    ({"robots.count": 0}, "robots.count", "RobotConfig", "must be positive, got 0"),
    ({"robots.count": -3}, "robots.count", "RobotConfig", "must be positive, got -3"),
    ({"robots.count": "3"}, "robots.count", "RobotConfig", "must be an integer, got a string"),
    ({"robots.count": True}, "robots.count", "RobotConfig", "must be an integer, got a boolean"),
    ({"robots.count": 1.5}, "robots.count", "RobotConfig", "must be an integer, got a number"),
    ({"seed": -1}, "seed", "Scenario", "must be non-negative, got -1"),
    ({"name": 3}, "name", "Scenario", "must be a string, got an integer"),
    ({"duration": -1}, "duration", "Scenario", "must be positive, got -1.0"),
    ({"field.decay": math.nan}, "field.decay", "FieldConfig", "must be finite, got nan"),
    ({"field.amplitude": math.inf}, "field.amplitude", "FieldConfig", "must be finite, got inf"),
    ({"control.rate": "fast"}, "control.rate", "ControlConfig", "must be a number, got a string"),
    (
        {"sensors.noise_std": -0.1},
        "sensors.noise_std",
        "SensorConfig",
        "must be non-negative, got -0.1",
    ),
    (
        {"policy.encroach_gain": 1.5},
        "policy.encroach_gain",
        "PolicyConfig",
        "must be at most 1, got 1.5",
    ),
    ({"sensors.grid": (100, -1)}, "sensors.grid[1]", "SensorConfig", "must be positive, got -1"),
    (
        {"sensors.grid": (100,)},
        "sensors.grid",
        "SensorConfig",
        "must be a list of 2 integer, got 1 items",
    ),
    (
        {"sensors.grid": "100"},
        "sensors.grid",
        "SensorConfig",
        "must be a list of 2 integer, got a string",
    ),
    ({"sources.positions": ()}, "sources.positions", "SourceConfig", "must not be empty"),
    (
        {"sources.positions": ((0.3, "a"),)},
        "sources.positions[0][1]",
        "SourceConfig",
        "must be a number, got a string",
    ),
    (
        {"sensors.layout": "hex"},
        "sensors.layout",
        "SensorConfig",
        "unknown value 'hex'. Available: grid, random",
    ),
    ({"sources.motion": 3}, "sources.motion", "SourceConfig", "must be a string, got an integer"),
    (
        {"sources.motion": "orbit"},
        "sources.motion",
        "SourceConfig",
        "unknown value 'orbit'. Available: static, drift, evasive",
    ),
    (
        {"policy.graph": "ring"},
        "policy.graph",
        "PolicyConfig",
        "unknown value 'ring'. Available: ba, complete",
    ),
    (
        {"safety.mode": "qp"},
        "safety.mode",
        "SafetyConfig",
        "unknown value 'qp'. Available: none, mink",
    ),
    (
        {"policy.algorithm": "lloyd"},
        "policy.algorithm",
        "PolicyConfig",
        "unknown value 'lloyd'. Available: cvt, consensus, cvt-exact, power-equitable",
    ),
    ({"arena.size": 0}, "arena.size", "ArenaConfig", "must be positive, got 0.0"),
    (
        {"arena.size": 2.0, "sources.positions": ((0.3, 2.5),)},
        "sources.positions[0]",
        "SourceConfig",
        "(0.3, 2.5) is outside the arena [0, 2]^2",
    ),
    (
        {"sources.positions": ((0.3, 1.2),)},
        "sources.positions[0]",
        "SourceConfig",
        "(0.3, 1.2) is outside the arena [0, 1]^2",
    ),
    (
        {"sources.amplitudes": (0.6,)},
        "sources.amplitudes",
        "SourceConfig",
        "has 1 values for 4 sources",
    ),
    (
        {"sources.decays": (1, 2, 3, 4, 5)},
        "sources.decays",
        "SourceConfig",
        "has 5 values for 4 sources",
    ),
    ({"sources.margin": 0.5}, "sources.margin", "SourceConfig", "leaves no room for the sources"),
    (
        {"sources.motion": "drift", "sources.positions": ((0.05, 0.5),)},
        "sources.positions",
        "SourceConfig",
        "source 0 at (0.05, 0.5) is closer than sources.margin to a wall",
    ),
    (
        {"robots.start_box": ((0.2, 0.2), (0.1, 0.3))},
        "robots.start_box",
        "RobotConfig",
        "must be [[xmin, ymin], [xmax, ymax]] with min < max",
    ),
    (
        {"robots.start_box": ((0.99, 0.99), (1.0, 1.0))},
        "robots.start_box",
        "RobotConfig",
        "leaves no room for a hull inside the arena",
    ),
    (
        {"robots.count": 100},
        "robots.min_separation",
        "RobotConfig",
        "100 robots 0.045 m apart do not fit in robots.start_box",
    ),
    (
        {"robots.min_separation": 0.03},
        "robots.min_separation",
        "RobotConfig",
        "must be at least the hull diameter 0.04",
    ),
    (
        {"robots.count": 2, "robots.positions": ((0.5, 0.5), (0.51, 0.5))},
        "robots.positions",
        "RobotConfig",
        "robots 0 and 1 overlap",
    ),
    (
        {"robots.count": 2, "robots.positions": ((0.5, 0.5), (0.5, 0.01))},
        "robots.positions",
        "RobotConfig",
        "robot 1 at (0.5, 0.01) leaves its hull outside the arena",
    ),
    (
        {"robots.count": 3, "robots.positions": ((0.5, 0.5),)},
        "robots.positions",
        "RobotConfig",
        "has 1 positions for robots.count = 3",
    ),
    (
        {"control.rate": 30.0},
        "control.timestep",
        "ControlConfig",
        "the control period 1/30 s is not a whole number of 0.004 s physics steps",
    ),
    (
        {"control.timestep": 0.003},
        "control.timestep",
        "ControlConfig",
        "the control period 1/50 s is not a whole number of 0.003 s physics steps",
    ),
    (
        {"policy.algorithm": "consensus", "policy.ba_edges": 4},
        "policy.ba_edges",
        "PolicyConfig",
        "must be at most 3 (the seed graph has 3 nodes)",
    ),
    (
        {"policy.algorithm": "consensus", "robots.count": 3},
        "robots.count",
        "Scenario",
        "the Barabasi-Albert graph needs at least 4 robots",
    ),
    (
        {"safety.mode": "mink", "control.kd": 0.0},
        "control.kd",
        "Scenario",
        "must be positive with safety.mode = 'mink'",
    ),
    (
        {"policy.decision_period": 0.03},
        "policy.decision_period",
        "Scenario",
        "0.03 s is not a whole number of control periods (1/50 s)",
    ),
    (
        {"policy.encroach": "expected", "policy.decision_period": 0.5},
        "policy.decision_period",
        "Scenario",
        "must be 0 with policy.encroach = 'expected' (it makes no choice to keep)",
    ),
    (
        {"policy.encroach": "mean"},
        "policy.encroach",
        "PolicyConfig",
        "unknown value 'mean'. Available: random, expected",
    ),
    (
        {"policy.hold_distance": -0.1},
        "policy.hold_distance",
        "PolicyConfig",
        "must be non-negative, got -0.1",
    ),
    (
        {"policy.settle_tolerance": 1.5},
        "policy.settle_tolerance",
        "PolicyConfig",
        "must be at most 1, got 1.5",
    ),
    ({"gas.spray_rate": -1}, "gas.spray_rate", "GasConfig", "must be non-negative, got -1.0"),
    (
        {"gas.model": "fancy"},
        "gas.model",
        "GasConfig",
        "unknown value 'fancy'. Available: analytic, neutralization",
    ),
    (
        {"gas.model": "neutralization", "policy.algorithm": "cvt-exact"},
        "policy.algorithm",
        "Scenario",
        "'cvt-exact' integrates the analytic plumes, so it needs gas.model = 'analytic'",
    ),
    (
        {"gas.model": "neutralization", "sensors.layout": "random"},
        "sensors.layout",
        "Scenario",
        "must be 'grid' with gas.model = 'neutralization'",
    ),
    # The explicit step's stability: D = 0.01 m^2/s on a 0.01 m grid at 50 Hz is 4 D dt/h^2 = 8.
    (
        {"gas.model": "neutralization", "gas.diffusion": 0.01},
        "gas.diffusion",
        "Scenario",
        "the explicit gas step is unstable: 4 D dt / h^2 + (|wx| + |wy|) dt / h = 8 > 1 "
        "(dt = 1/control.rate = 0.02 s, h = 0.01 m); lower gas.diffusion or gas.wind, or raise "
        "control.rate",
    ),
    (
        {"gas.model": "neutralization", "gas.wind": (0.3, 0.3)},
        "gas.wind",
        "Scenario",
        "the explicit gas step is unstable: 4 D dt / h^2 + (|wx| + |wy|) dt / h = 1.2 > 1 "
        "(dt = 1/control.rate = 0.02 s, h = 0.01 m); lower gas.diffusion or gas.wind, or raise "
        "control.rate",
    ),
    ({"network.loss": -0.1}, "network.loss", "NetworkConfig", "must be non-negative, got -0.1"),
    ({"network.loss": 1.5}, "network.loss", "NetworkConfig", "must be at most 1, got 1.5"),
    ({"network.loss": "0.3"}, "network.loss", "NetworkConfig", "must be a number, got a string"),
    ({"network.link_loss": 2}, "network.link_loss", "NetworkConfig", "must be at most 1, got 2.0"),
    ({"network.delay": -1}, "network.delay", "NetworkConfig", "must be non-negative, got -1.0"),
    ({"network.delay": math.inf}, "network.delay", "NetworkConfig", "must be finite, got inf"),
    (
        {"network.robot_range": 0},
        "network.robot_range",
        "NetworkConfig",
        "must be positive, got 0.0",
    ),
    (
        {"network.sensor_range": -0.2},
        "network.sensor_range",
        "NetworkConfig",
        "must be positive, got -0.2",
    ),
    ({"network.seed": 1.5}, "network.seed", "NetworkConfig", "must be an integer, got a number"),
    (
        {"network.eternal_in_range": 1},
        "network.eternal_in_range",
        "NetworkConfig",
        "must be a boolean, got an integer",
    ),
    (
        {"network.eternal_in_range": True},
        "network.eternal_in_range",
        "NetworkConfig",
        "limits the eternal links to network.robot_range, which is not set",
    ),
    (
        {"network.loss": 0.1, "policy.algorithm": "cvt-exact"},
        "policy.algorithm",
        "Scenario",
        "'cvt-exact' decides from the true state, so it cannot run over a [network] that loses, "
        "delays or limits anything. Available: cvt, consensus",
    ),
]
IDS = [f"{key}:{reason[:30]}" for _, key, _, reason in BAD]


def _toml(value):
    """``value`` written as a TOML value."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, tuple):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)  # TOML spells them nan and inf, as Python prints them.
    return repr(value)


def _toml_document(settings):
    top = [f"{key} = {_toml(v)}" for key, v in settings.items() if "." not in key]
    sections = {}
    for key, value in settings.items():
        if "." in key:
            section, name = key.split(".")
            sections.setdefault(section, []).append(f"{name} = {_toml(value)}")
    tables = [f"[{section}]\n" + "\n".join(lines) for section, lines in sections.items()]
    return "\n".join(top) + "\n" + "\n".join(tables) + "\n"


def _build_in_python(settings):
    top, sections = {}, {}
    for key, value in settings.items():
        if "." in key:
            section, name = key.split(".")
            sections.setdefault(section, {})[name] = value
        else:
            top[key] = value
    built = {section: SECTIONS[section](**kwargs) for section, kwargs in sections.items()}
    return Scenario(**top, **built)


@pytest.mark.parametrize(("settings", "key", "cls", "reason"), BAD, ids=IDS)
def test_toml_file_names_the_file(tmp_path, settings, key, cls, reason):
    path = tmp_path / "bad.toml"
    path.write_text(_toml_document(settings))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value) == f"{path}: {key}: {reason}"


@pytest.mark.parametrize(("settings", "key", "cls", "reason"), BAD, ids=IDS)
def test_set_names_set_for_the_keys_it_sets(tmp_path, settings, key, cls, reason):
    path = tmp_path / "empty.toml"
    path.write_text("")
    overrides = [f"{k}={_toml(v)}" for k, v in settings.items()]
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, overrides)
    # Every value came from --set, so the error names --set and a key it set: the key to
    # change, or, for a cross-key check whose key kept the file's default, the key that was set
    # (--set control.rate=30 names control.rate, not control.timestep).
    named = key if key.partition("[")[0] in settings else info.value.key
    assert named.partition("[")[0] in settings
    assert str(info.value) == f"--set: {named}: {reason}"


@pytest.mark.parametrize(("settings", "key", "cls", "reason"), BAD, ids=IDS)
def test_python_constructor_names_its_class(settings, key, cls, reason):
    with pytest.raises(ScenarioError) as info:
        _build_in_python(settings)
    assert (info.value.source, info.value.key, info.value.reason) == (cls, key, reason)
    assert str(info.value) == f"{cls}: {key}: {reason}"


def test_table_covers_every_section_class():
    rejecting = {cls for _, _, cls, _ in BAD}
    assert rejecting == {cls.__name__ for cls in SECTIONS.values()} | {"Scenario"}


def test_error_names_where_the_offending_key_came_from(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("[robots]\ncount = 2\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, ["robots.positions=[[0.5, 0.5], [0.51, 0.5]]"])
    assert str(info.value) == "--set: robots.positions: robots 0 and 1 overlap"

    path.write_text("[robots]\npositions = [[0.5, 0.5]]\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, ["robots.count=3"])
    # the file's positions are fine alone: the --set count caused the error, and is named
    assert str(info.value) == "--set: robots.count: has 1 positions for robots.count = 3"


def test_scenario_rejects_a_section_of_the_wrong_class():
    with pytest.raises(ScenarioError) as info:
        Scenario(robots=ControlConfig())  # type: ignore[arg-type]
    assert str(info.value) == "Scenario: robots: must be a RobotConfig, got ControlConfig"


def test_python_values_take_the_form_toml_gives(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("duration = 2\n[control]\nrate = 50\n[sensors]\ngrid = [20, 30]\n")
    from_toml = load_scenario(path)
    from_python = Scenario(
        duration=2,
        control=ControlConfig(rate=50),
        sensors=SensorConfig(grid=[20, 30]),  # type: ignore[arg-type]
        path=str(path),
    )
    assert from_python == from_toml
    assert type(from_python.duration) is float and type(from_python.control.rate) is float
    assert from_python.sensors.grid == (20, 30)
    hash(from_python)  # lists became tuples: the frozen scenario stays hashable


def test_numpy_scalars_are_plain_numbers():
    robots = RobotConfig(count=np.int64(5), min_separation=np.float32(0.05))  # type: ignore[arg-type]
    assert (type(robots.count), type(robots.min_separation)) == (int, float)
    assert robots.count == 5


def test_graph_limits_apply_only_to_graph_policies():
    assert PolicyConfig(algorithm="cvt", ba_edges=4).ba_edges == 4
    assert Scenario(robots=RobotConfig(count=3)).robots.count == 3
    assert PolicyConfig(algorithm="consensus", graph="complete", ba_edges=4).graph == "complete"


def test_sections_know_their_table_name():
    for name, cls in SECTIONS.items():
        assert cls.SECTION == name  # type: ignore[attr-defined]


def test_defaults_are_valid_and_frozen():
    scenario = Scenario()
    assert dataclasses.replace(scenario, seed=3).seed == 3
    with pytest.raises(ScenarioError, match=r"^Scenario: seed: must be non-negative, got -3$"):
        dataclasses.replace(scenario, seed=-3)
    with pytest.raises(ScenarioError, match=r"^SourceConfig: sources.margin: "):
        Scenario(sources=SourceConfig(margin=0.6))


def test_arena_checks_follow_the_arena_size():
    # A section alone does not know the arena: the scenario checks its points against it.
    far = SourceConfig(positions=((1.5, 1.5),), margin=0.6)
    assert Scenario(arena=ArenaConfig(size=2.0), sources=far).sources == far
    with pytest.raises(ScenarioError) as info:
        Scenario(sources=far)
    assert (
        str(info.value)
        == "SourceConfig: sources.positions[0]: (1.5, 1.5) is outside the arena [0, 1]^2"
    )
    box = RobotConfig(count=100, start_box=((0.0, 0.0), (1.5, 1.5)))
    assert Scenario(arena=ArenaConfig(size=2.0), robots=box).start_region == (
        (0.02, 0.02),
        (1.5, 1.5),
    )


def test_toml_nested_hundreds_deep_is_one_line(tmp_path):
    from masnet_mj.exceptions import ScenarioError
    from masnet_mj.scenario import load_scenario

    deep = "[" * 600 + "]" * 600
    path = tmp_path / "deep.toml"
    path.write_text(f"x = {deep}\n")
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    assert str(caught.value) == f"{path}: malformed TOML: nested too deeply"
    with pytest.raises(ScenarioError) as caught:
        load_scenario(_plain(tmp_path), [f"sources.positions={deep}"])
    assert str(caught.value) == "--set: sources.positions: nested too deeply"


def _plain(tmp_path):
    path = tmp_path / "plain.toml"
    path.write_text('name = "plain"\n')
    return path


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"duration": -1.0}, "--duration: must be positive, got -1.0"),
        ({"seed": -1}, "--seed: must be non-negative, got -1"),
    ],
)
def test_the_seed_and_duration_options_are_named_as_typed(options, message):
    from masnet_mj.exceptions import ScenarioError
    from masnet_mj.scenario import load_scenario, resolve_scenario

    with pytest.raises(ScenarioError) as caught:
        load_scenario(resolve_scenario("paper-static-cvt"), **options)
    assert str(caught.value) == message
    key = next(iter(options))
    with pytest.raises(ScenarioError) as caught:  # the same value as a --set item
        load_scenario(resolve_scenario("paper-static-cvt"), [f"{key}={options[key]}"])
    assert str(caught.value).startswith(f"--set: {key}: ")
