"""Scenarios: TOML parsed once into frozen dataclasses that validate themselves.

A scenario is a TOML file with four top-level keys (``name``, ``description``, ``seed``,
``duration``) and one table per concern (``field``, ``sensors``, ``sources``, ``robots``,
``control``, ``policy``, ``safety``). Every key is optional and has the default documented in the
README. Nothing downstream of :func:`load_scenario` reads raw dicts.

The dataclasses check their own values when built, from a file or from Python, and raise
:class:`~masnet_mj.exceptions.ScenarioError` with the dotted key and the reason. Its source is
the class being built (``"RobotConfig: robots.count: must be positive, got -3"``) when built
from Python, and the file path or ``--set`` when read by :func:`load_scenario`.

Modules: :mod:`.arena` (arena and hull geometry), :mod:`.values` (one value's type, sign and
range), :mod:`.checks` (checks across keys), :mod:`.algorithms` (the ``policy.algorithm`` names
and traits, which the policies register: the scenario imports no policy), :mod:`.config` (the
dataclasses), :mod:`.loader` (TOML and ``--set``).
"""

from masnet_mj.scenario.arena import ARENA_SIZE, ROBOT_RADIUS, Vec2
from masnet_mj.scenario.config import (
    GAS_MODELS,
    GRAPHS,
    PAPER_SOURCES,
    SAFETY_MODES,
    SECTIONS,
    SENSOR_LAYOUTS,
    SOURCE_MOTIONS,
    ArenaConfig,
    ControlConfig,
    FieldConfig,
    GasConfig,
    Graph,
    PolicyConfig,
    RobotConfig,
    SafetyConfig,
    SafetyMode,
    Scenario,
    SensorConfig,
    SensorLayout,
    SourceConfig,
    SourceMotion,
)
from masnet_mj.scenario.loader import load_scenario, parse_override, scenario_from_dict
from masnet_mj.scenario.shipped import resolve_scenario, shipped
from masnet_mj.scenario.writer import scenario_toml

__all__ = [
    "ARENA_SIZE",
    "GAS_MODELS",
    "GRAPHS",
    "PAPER_SOURCES",
    "ROBOT_RADIUS",
    "SAFETY_MODES",
    "SECTIONS",
    "SENSOR_LAYOUTS",
    "SOURCE_MOTIONS",
    "ArenaConfig",
    "ControlConfig",
    "FieldConfig",
    "GasConfig",
    "Graph",
    "PolicyConfig",
    "RobotConfig",
    "SafetyConfig",
    "SafetyMode",
    "Scenario",
    "SensorConfig",
    "SensorLayout",
    "SourceConfig",
    "SourceMotion",
    "Vec2",
    "load_scenario",
    "parse_override",
    "resolve_scenario",
    "scenario_from_dict",
    "scenario_toml",
    "shipped",
]
