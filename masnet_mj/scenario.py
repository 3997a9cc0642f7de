"""Scenario files: TOML parsed once into frozen dataclasses and validated.

A scenario is a TOML file with four top-level keys (``name``, ``description``, ``seed``,
``duration``) and one table per concern (``field``, ``sensors``, ``sources``, ``robots``,
``control``, ``policy``, ``safety``). Every key is optional and has the default documented in the
README. Nothing downstream of :func:`load_scenario` reads raw dicts.

Bad input raises :class:`~masnet_mj.exceptions.ScenarioError` naming the file (or ``--set``),
the dotted key and the reason.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Union

from masnet_mj.exceptions import PolicyError, ScenarioError
from masnet_mj.policies.registry import policy_class

#: Side of the square arena V = (0, ARENA_SIZE)^2 [m]. The paper's region is the unit square.
ARENA_SIZE = 1.0
#: Hull radius of a robot [m]; must match ``models/robot.xml`` (checked by the model tests).
ROBOT_RADIUS = 0.02

SENSOR_LAYOUTS = ("grid", "random")
SOURCE_MOTIONS = ("static", "drift", "evasive")
GRAPHS = ("ba", "complete")
SAFETY_MODES = ("none", "mink")

PAPER_SOURCES = ((0.3, 0.3), (0.3, 0.7), (0.7, 0.3), (0.7, 0.7))

Vec2 = tuple[float, float]


def _meta(
    *,
    positive: bool = False,
    nonneg: bool = False,
    choices: tuple[str, ...] | None = None,
    unit: bool = False,
    in_arena: bool = False,
    policy: bool = False,
    doc: str = "",
) -> dict[str, Any]:
    return {
        "positive": positive,
        "nonneg": nonneg,
        "choices": choices,
        "unit": unit,
        "in_arena": in_arena,
        "policy": policy,
        "doc": doc,
    }


@dataclass(frozen=True)
class FieldConfig:
    """Gas density phi(q) = sum_j A_j exp(-k_j |q - mu_j|^2) and the sensors' threshold s0."""

    amplitude: float = field(default=0.6, metadata=_meta(positive=True, doc="A [density]"))
    decay: float = field(default=10.0, metadata=_meta(positive=True, doc="k [1/m^2]"))
    threshold: float = field(default=0.1, metadata=_meta(nonneg=True, doc="s0 [density]"))


@dataclass(frozen=True)
class SensorConfig:
    """Static sensor layout and reading noise."""

    layout: str = field(default="grid", metadata=_meta(choices=SENSOR_LAYOUTS))
    grid: tuple[int, int] = field(default=(100, 100), metadata=_meta(positive=True))
    count: int = field(default=10000, metadata=_meta(positive=True))
    noise_std: float = field(default=0.0, metadata=_meta(nonneg=True))
    noise_seed: int | None = field(default=None, metadata=_meta(nonneg=True))
    layout_seed: int | None = field(default=None, metadata=_meta(nonneg=True))

    @property
    def n_sensors(self) -> int:
        return self.grid[0] * self.grid[1] if self.layout == "grid" else self.count


@dataclass(frozen=True)
class SourceConfig:
    """Pollution sources: initial positions, per-source plume, and motion."""

    positions: tuple[Vec2, ...] = field(default=PAPER_SOURCES, metadata=_meta(in_arena=True))
    amplitudes: tuple[float, ...] | None = field(default=None, metadata=_meta(positive=True))
    decays: tuple[float, ...] | None = field(default=None, metadata=_meta(positive=True))
    motion: str = field(default="static", metadata=_meta(choices=SOURCE_MOTIONS))
    speed: float = field(default=0.02, metadata=_meta(nonneg=True, doc="[m/s]"))
    drift_time: float = field(default=3.0, metadata=_meta(positive=True, doc="[s]"))
    evade_radius: float = field(default=0.25, metadata=_meta(positive=True, doc="[m]"))
    margin: float = field(default=0.1, metadata=_meta(nonneg=True, doc="[m]"))


@dataclass(frozen=True)
class RobotConfig:
    """Number of robots and where they start."""

    count: int = field(default=12, metadata=_meta(positive=True))
    positions: tuple[Vec2, ...] | None = field(default=None, metadata=_meta(in_arena=True))
    start_box: tuple[Vec2, Vec2] = field(
        default=((0.0, 0.0), (0.2, 0.2)), metadata=_meta(in_arena=True)
    )
    min_separation: float = field(default=0.045, metadata=_meta(positive=True, doc="[m]"))


@dataclass(frozen=True)
class ControlConfig:
    """PD law (eq. 8) gains, actuator limit and rates."""

    rate: float = field(default=50.0, metadata=_meta(positive=True, doc="[Hz]"))
    timestep: float = field(default=0.004, metadata=_meta(positive=True, doc="[s]"))
    kp: float = field(default=8.0, metadata=_meta(positive=True, doc="[1/s^2]"))
    kd: float = field(default=5.0, metadata=_meta(nonneg=True, doc="[1/s]"))
    force_limit: float = field(default=0.2, metadata=_meta(positive=True, doc="[N]"))

    @property
    def substeps(self) -> int:
        """Physics steps per control tick."""
        return round(1.0 / (self.rate * self.timestep))


@dataclass(frozen=True)
class PolicyConfig:
    """Target selection: Algorithm 1 (``cvt``), Algorithm 2 (``consensus``), or the exact-boundary
    CVT baseline of the paper's reference [18] (``cvt-exact``)."""

    algorithm: str = field(default="cvt", metadata=_meta(policy=True))
    encroach_gain: float = field(default=0.8, metadata=_meta(positive=True, unit=True))
    graph: str = field(default="ba", metadata=_meta(choices=GRAPHS))
    ba_edges: int = field(default=2, metadata=_meta(positive=True))
    graph_seed: int | None = field(default=None, metadata=_meta(nonneg=True))


@dataclass(frozen=True)
class SafetyConfig:
    """Reference shaping between the policy and the PD law."""

    mode: str = field(default="none", metadata=_meta(choices=SAFETY_MODES))
    max_speed: float = field(default=0.1, metadata=_meta(positive=True, doc="[m/s] per axis"))
    min_distance: float = field(default=0.005, metadata=_meta(nonneg=True, doc="[m]"))


@dataclass(frozen=True)
class Scenario:
    """A whole scenario, validated. ``path`` is where it was read from (for messages)."""

    name: str = "unnamed"
    description: str = ""
    seed: int = field(default=0, metadata=_meta(nonneg=True))
    duration: float = field(default=40.0, metadata=_meta(positive=True, doc="[s]"))
    field: FieldConfig = dataclasses.field(default_factory=FieldConfig)
    sensors: SensorConfig = dataclasses.field(default_factory=SensorConfig)
    sources: SourceConfig = dataclasses.field(default_factory=SourceConfig)
    robots: RobotConfig = dataclasses.field(default_factory=RobotConfig)
    control: ControlConfig = dataclasses.field(default_factory=ControlConfig)
    policy: PolicyConfig = dataclasses.field(default_factory=PolicyConfig)
    safety: SafetyConfig = dataclasses.field(default_factory=SafetyConfig)
    path: str = dataclasses.field(default="<defaults>", metadata={"internal": True})

    @property
    def arena_size(self) -> float:
        """Side of the square arena (0, arena_size)^2 [m]."""
        return ARENA_SIZE

    def resolved_seed(self, explicit: int | None) -> int:
        """A concern's own seed (``sensors.noise_seed``, ...) if given, else the scenario's."""
        return self.seed if explicit is None else explicit

    @property
    def start_region(self) -> tuple[Vec2, Vec2]:
        """``robots.start_box`` shrunk so that a hull centred in it lies inside the arena [m]."""
        (x0, y0), (x1, y1) = self.robots.start_box
        lo, hi = ROBOT_RADIUS, self.arena_size - ROBOT_RADIUS
        return (max(x0, lo), max(y0, lo)), (min(x1, hi), min(y1, hi))

    @property
    def n_ticks(self) -> int:
        """Control ticks in the run."""
        return max(1, round(self.duration * self.control.rate))

    def source_amplitudes(self) -> tuple[float, ...]:
        n = len(self.sources.positions)
        return self.sources.amplitudes or (self.field.amplitude,) * n

    def source_decays(self) -> tuple[float, ...]:
        n = len(self.sources.positions)
        return self.sources.decays or (self.field.decay,) * n


SECTIONS: dict[str, type] = {
    f.name: typing.get_type_hints(Scenario)[f.name]
    for f in dataclasses.fields(Scenario)
    if dataclasses.is_dataclass(typing.get_type_hints(Scenario)[f.name])
}


# --------------------------------------------------------------------------------------------
# Loading.


def load_scenario(
    path: str | Path,
    overrides: typing.Sequence[str] = (),
    *,
    seed: int | None = None,
    duration: float | None = None,
) -> Scenario:
    """Read, override and validate a scenario file.

    Args:
        path: TOML file.
        overrides: ``"section.key=value"`` strings (the CLI's ``--set``); ``value`` is a TOML
            value (``0.5``, ``[0.1, 0.2]``, ``"cvt"``) or a bare word taken as a string.
        seed: Replaces the scenario's ``seed`` if given.
        duration: Replaces the scenario's ``duration`` [s] if given.

    Raises:
        ScenarioError: One line naming the file or ``--set``, the key and the reason.
    """
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(source, "", "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(source, "", f"cannot be read ({exc.__class__.__name__})") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, "", f"malformed TOML: {exc}") from None
    overridden: set[str] = set()
    for item in overrides:
        key, value = parse_override(item)
        _set_dotted(raw, key, value)
        overridden.add(key)
    if seed is not None:
        raw["seed"] = seed
        overridden.add("seed")
    if duration is not None:
        raw["duration"] = duration
        overridden.add("duration")
    return scenario_from_dict(raw, source=source, overridden=overridden)


def parse_override(item: str) -> tuple[str, Any]:
    """Split ``"section.key=value"`` and parse the value as TOML (bare words are strings)."""
    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError("--set", item, "expected section.key=value")
    text = text.strip()
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text
    return key, value


def _set_dotted(raw: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    if len(parts) == 1:
        _check_known("--set", "", parts[0], Scenario)
        raw[parts[0]] = value
        return
    if len(parts) != 2 or parts[0] not in SECTIONS:
        raise ScenarioError("--set", key, f"unknown key. Available sections: {', '.join(SECTIONS)}")
    section, name = parts
    _check_known("--set", section, name, SECTIONS[section])
    table = raw.setdefault(section, {})
    if not isinstance(table, dict):
        raise ScenarioError("--set", section, "is not a table in the scenario file")
    table[name] = value


def _public_fields(cls: type) -> list[dataclasses.Field[Any]]:
    return [f for f in dataclasses.fields(cls) if not f.metadata.get("internal")]


def _check_known(source: str, section: str, name: str, cls: type) -> None:
    names = [f.name for f in _public_fields(cls)]
    if name not in names:
        key = f"{section}.{name}" if section else name
        raise ScenarioError(source, key, f"unknown key. Available keys: {', '.join(names)}")


def scenario_from_dict(
    raw: dict[str, Any], *, source: str = "<dict>", overridden: set[str] | None = None
) -> Scenario:
    """Validate a raw TOML dict into a :class:`Scenario`.

    Args:
        raw: The parsed TOML document.
        source: Name used in error messages for keys not in ``overridden``.
        overridden: Dotted keys whose values came from ``--set``.
    """
    overridden = overridden or set()

    def origin(key: str) -> str:
        return "--set" if key in overridden else source

    top: dict[str, Any] = {"path": source}
    hints = typing.get_type_hints(Scenario)
    for name, value in raw.items():
        _check_known(source, "", name, Scenario)
        if name in SECTIONS:
            if not isinstance(value, dict):
                raise ScenarioError(origin(name), name, "must be a table")
            cls = SECTIONS[name]
            kwargs = {}
            for key, item in value.items():
                _check_known(origin(f"{name}.{key}"), name, key, cls)
                fld = {f.name: f for f in dataclasses.fields(cls)}[key]
                dotted = f"{name}.{key}"
                kwargs[key] = _convert(
                    item, typing.get_type_hints(cls)[key], fld.metadata, origin(dotted), dotted
                )
            top[name] = cls(**kwargs)
        else:
            fld = {f.name: f for f in dataclasses.fields(Scenario)}[name]
            top[name] = _convert(value, hints[name], fld.metadata, origin(name), name)
    scenario = Scenario(**top)
    _cross_check(scenario, origin)
    return scenario


# --------------------------------------------------------------------------------------------
# Type conversion and per-value checks.


def _type_name(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        members = [a for a in typing.get_args(tp) if a is not type(None)]
        return _type_name(members[0])
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_type_name(args[0])}"
        return f"a list of {len(args)} {_type_name(args[0])}"
    return {float: "number", int: "integer", str: "string", bool: "boolean"}.get(tp, str(tp))


def _convert(value: Any, tp: Any, meta: Any, source: str, key: str) -> Any:
    def fail(reason: str) -> typing.NoReturn:
        raise ScenarioError(source, key, reason)

    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        members = [a for a in typing.get_args(tp) if a is not type(None)]
        return _convert(value, members[0], meta, source, key)
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, list):
            fail(f"must be {_type_name(tp)}, got {_toml_type(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            if not value:
                fail("must not be empty")
            items = [_convert(v, args[0], meta, source, f"{key}[{i}]") for i, v in enumerate(value)]
        else:
            if len(value) != len(args):
                fail(f"must be {_type_name(tp)}, got {len(value)} items")
            items = [
                _convert(v, a, meta, source, f"{key}[{i}]")
                for i, (v, a) in enumerate(zip(value, args, strict=True))
            ]
        result = tuple(items)
        if meta.get("in_arena") and len(args) == 2 and args[0] is float and args[1] is float:
            if not all(0.0 <= v <= ARENA_SIZE for v in result):
                fail(f"({result[0]}, {result[1]}) is outside the arena [0, {ARENA_SIZE:g}]^2")
        return result
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            fail(f"must be a number, got {_toml_type(value)}")
        value = float(value)
        if not math.isfinite(value):
            fail(f"must be finite, got {value}")
        _check_sign(value, meta, fail)
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            fail(f"must be an integer, got {_toml_type(value)}")
        _check_sign(value, meta, fail)
        return value
    if tp is str:
        if not isinstance(value, str):
            fail(f"must be a string, got {_toml_type(value)}")
        choices = meta.get("choices")
        if choices and value not in choices:
            fail(f"unknown value {value!r}. Available: {', '.join(choices)}")
        if meta.get("policy"):
            try:
                policy_class(value)
            except PolicyError as exc:
                fail(str(exc))
        return value
    raise TypeError(f"unsupported scenario type {tp!r}")  # pragma: no cover - schema bug


def _check_sign(value: float, meta: Any, fail: typing.Callable[[str], typing.NoReturn]) -> None:
    if meta.get("positive") and value <= 0:
        fail(f"must be positive, got {value}")
    if meta.get("nonneg") and value < 0:
        fail(f"must be non-negative, got {value}")
    if meta.get("unit") and value > 1:
        fail(f"must be at most 1, got {value}")


def _toml_type(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


# --------------------------------------------------------------------------------------------
# Checks that involve several keys.


def _cross_check(s: Scenario, origin: typing.Callable[[str], str]) -> None:
    def fail(key: str, reason: str) -> typing.NoReturn:
        raise ScenarioError(origin(key), key, reason)

    n_sources = len(s.sources.positions)
    for key in ("amplitudes", "decays"):
        values = getattr(s.sources, key)
        if values is not None and len(values) != n_sources:
            fail(f"sources.{key}", f"has {len(values)} values for {n_sources} sources")

    lo, hi = ROBOT_RADIUS, ARENA_SIZE - ROBOT_RADIUS
    if s.robots.positions is not None:
        if len(s.robots.positions) != s.robots.count:
            fail(
                "robots.positions",
                f"has {len(s.robots.positions)} positions for robots.count = {s.robots.count}",
            )
        for i, (x, y) in enumerate(s.robots.positions):
            if not (lo <= x <= hi and lo <= y <= hi):
                fail(
                    "robots.positions", f"robot {i} at ({x}, {y}) leaves its hull outside the arena"
                )
        for i in range(s.robots.count):
            for j in range(i):
                (xi, yi), (xj, yj) = s.robots.positions[i], s.robots.positions[j]
                if math.hypot(xi - xj, yi - yj) < 2 * ROBOT_RADIUS:
                    fail("robots.positions", f"robots {j} and {i} overlap")
    (x0, y0), (x1, y1) = s.robots.start_box
    if not (x0 < x1 and y0 < y1):
        fail("robots.start_box", "must be [[xmin, ymin], [xmax, ymax]] with min < max")
    if s.robots.positions is None:
        (bx0, by0), (bx1, by1) = s.start_region
        width, height = bx1 - bx0, by1 - by0
        if width <= 0 or height <= 0:
            fail("robots.start_box", "leaves no room for a hull inside the arena")
        # Random sequential placement jams near 55 % cover of discs of diameter
        # min_separation over the box grown by half a disc each side; ask for at most 50 %.
        d = s.robots.min_separation
        fits = 0.5 * (width + d) * (height + d) / (math.pi * d * d / 4)
        if s.robots.count > fits:
            fail(
                "robots.min_separation",
                f"{s.robots.count} robots {s.robots.min_separation} m apart do not fit in "
                "robots.start_box",
            )
        if s.robots.min_separation < 2 * ROBOT_RADIUS:
            fail("robots.min_separation", f"must be at least the hull diameter {2 * ROBOT_RADIUS}")

    ratio = 1.0 / (s.control.rate * s.control.timestep)
    if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6 * ratio:
        fail(
            "control.timestep",
            f"the control period 1/{s.control.rate:g} s is not a whole number of "
            f"{s.control.timestep:g} s physics steps",
        )

    if policy_class(s.policy.algorithm).uses_graph and s.policy.graph == "ba":
        # networkx grows the Barabasi-Albert graph from a complete graph of 3 nodes.
        if s.policy.ba_edges > 3:
            fail("policy.ba_edges", "must be at most 3 (the seed graph has 3 nodes)")
        if s.robots.count < 4:
            fail("robots.count", "the Barabasi-Albert graph needs at least 4 robots")
    if s.safety.mode == "mink" and s.control.kd <= 0:
        # The PD law follows mink's reference velocity through kd; with kd = 0 nothing brakes.
        fail("control.kd", "must be positive with safety.mode = 'mink'")
    if s.sources.margin * 2 >= ARENA_SIZE:
        fail("sources.margin", "leaves no room for the sources")
    if s.sources.motion != "static":
        lo_s, hi_s = s.sources.margin, ARENA_SIZE - s.sources.margin
        for i, (x, y) in enumerate(s.sources.positions):
            if not (lo_s <= x <= hi_s and lo_s <= y <= hi_s):
                fail(
                    "sources.positions",
                    f"source {i} at ({x}, {y}) is closer than sources.margin to a wall",
                )
