"""The scenario's frozen dataclasses: one per TOML table, and :class:`Scenario` holding them.

Each class validates itself in ``__post_init__``: every value on its own
(:mod:`~masnet_mj.scenario.values`), then the section's cross-key checks, then, in
:class:`Scenario`, the checks across sections (:mod:`~masnet_mj.scenario.checks`). So
``RobotConfig(count=-3)`` raises ``ScenarioError("RobotConfig", "robots.count", "must be
positive, got -3")``, with the same reason a TOML file gets.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from typing import ClassVar, Literal

from masnet_mj.model_files import physics
from masnet_mj.scenario.arena import ARENA_SIZE, Vec2, hull_region
from masnet_mj.scenario.checks import (
    check_control,
    check_faults,
    check_gas,
    check_network,
    check_network_policy,
    check_policy,
    check_robots,
    check_scenario,
    check_sources,
)
from masnet_mj.scenario.fault_config import FaultConfig, faults_from
from masnet_mj.scenario.limits import check_limits
from masnet_mj.scenario.values import check_fields, meta
from masnet_mj.schedule import tick_of

SensorLayout = Literal["grid", "random"]
SourceMotion = Literal["static", "drift", "evasive"]
Graph = Literal["ba", "complete"]
EncroachRule = Literal["random", "expected"]
SafetyMode = Literal["none", "mink"]
SafetyCoupling = Literal["joint", "split"]
GasModel = Literal["analytic", "neutralization"]
GasInitial = Literal["plumes", "empty"]

SENSOR_LAYOUTS: tuple[str, ...] = typing.get_args(SensorLayout)
SOURCE_MOTIONS: tuple[str, ...] = typing.get_args(SourceMotion)
GRAPHS: tuple[str, ...] = typing.get_args(Graph)
SAFETY_MODES: tuple[str, ...] = typing.get_args(SafetyMode)
GAS_MODELS: tuple[str, ...] = typing.get_args(GasModel)

PAPER_SOURCES = ((0.3, 0.3), (0.3, 0.7), (0.7, 0.3), (0.7, 0.7))


@dataclass(frozen=True)
class ArenaConfig:
    """The square arena V = (0, size)^2 that walls, joint ranges, sensors and sources follow."""

    SECTION: ClassVar[str] = "arena"

    size: float = field(default=ARENA_SIZE, metadata=meta(positive=True, doc="side [m]"))

    def __post_init__(self) -> None:
        check_fields(self, self.SECTION)


@dataclass(frozen=True)
class FieldConfig:
    """Gas density phi(q) = sum_j A_j exp(-k_j |q - mu_j|^2) and the sensors' threshold s0."""

    SECTION: ClassVar[str] = "field"

    amplitude: float = field(default=0.6, metadata=meta(positive=True, doc="A [density]"))
    decay: float = field(default=10.0, metadata=meta(positive=True, doc="k [1/m^2]"))
    threshold: float = field(default=0.1, metadata=meta(nonneg=True, doc="s0 [density]"))

    def __post_init__(self) -> None:
        check_fields(self, self.SECTION)


@dataclass(frozen=True)
class SensorConfig:
    """Static sensor layout and reading noise."""

    SECTION: ClassVar[str] = "sensors"

    layout: SensorLayout = "grid"
    grid: tuple[int, int] = field(default=(100, 100), metadata=meta(positive=True))
    count: int = field(default=10000, metadata=meta(positive=True))
    noise_std: float = field(default=0.0, metadata=meta(nonneg=True))
    noise_seed: int | None = field(default=None, metadata=meta(nonneg=True))
    layout_seed: int | None = field(default=None, metadata=meta(nonneg=True))

    def __post_init__(self) -> None:
        check_fields(self, self.SECTION)

    @property
    def n_sensors(self) -> int:
        return self.grid[0] * self.grid[1] if self.layout == "grid" else self.count


@dataclass(frozen=True)
class SourceConfig:
    """Pollution sources: initial positions, per-source plume, and motion."""

    SECTION: ClassVar[str] = "sources"

    positions: tuple[Vec2, ...] = field(default=PAPER_SOURCES, metadata=meta(in_arena=True))
    amplitudes: tuple[float, ...] | None = field(default=None, metadata=meta(positive=True))
    decays: tuple[float, ...] | None = field(default=None, metadata=meta(positive=True))
    motion: SourceMotion = "static"
    speed: float = field(default=0.02, metadata=meta(nonneg=True, doc="[m/s]"))
    drift_time: float = field(default=3.0, metadata=meta(positive=True, doc="[s]"))
    evade_radius: float = field(default=0.25, metadata=meta(positive=True, doc="[m]"))
    margin: float = field(default=0.1, metadata=meta(nonneg=True, doc="[m]"))

    def __post_init__(self) -> None:
        check_fields(self, self.SECTION)
        check_sources(self)


@dataclass(frozen=True)
class RobotConfig:
    """Number of robots and where they start."""

    SECTION: ClassVar[str] = "robots"

    count: int = field(default=12, metadata=meta(positive=True))
    positions: tuple[Vec2, ...] | None = field(default=None, metadata=meta(in_arena=True))
    start_box: tuple[Vec2, Vec2] = field(
        default=((0.0, 0.0), (0.2, 0.2)), metadata=meta(in_arena=True)
    )
    min_separation: float = field(default=0.045, metadata=meta(positive=True, doc="[m]"))

    def __post_init__(self) -> None:
        check_fields(self, self.SECTION)
        check_robots(self)


@dataclass(frozen=True)
class ControlConfig:
    """PD law (eq. 8) gains, actuator limit and rates; physics defaults from the model files."""

    SECTION: ClassVar[str] = "control"

    rate: float = field(default=50.0, metadata=meta(positive=True, doc="[Hz]"))
    timestep: float = field(default=physics().timestep, metadata=meta(positive=True, doc="[s]"))
    kp: float = field(default=8.0, metadata=meta(positive=True, doc="[1/s^2]"))
    kd: float = field(default=5.0, metadata=meta(nonneg=True, doc="[1/s]"))
    force_limit: float = field(
        default=physics().force_limit, metadata=meta(positive=True, doc="[N]")
    )

    def __post_init__(self) -> None:
        check_fields(self, self.SECTION)
        check_control(self)

    @property
    def substeps(self) -> int:
        """Physics steps per control tick."""
        return round(1.0 / (self.rate * self.timestep))


@dataclass(frozen=True)
class PolicyConfig:
    """Target selection: Algorithm 1 (``cvt``), Algorithm 2 (``consensus``), or the exact-boundary
    CVT baseline of the paper's reference [18] (``cvt-exact``).

    ``algorithm`` is any name in the policy registry
    (:func:`~masnet_mj.policies.registry.register_policy`), an installed plug-in's name, or a
    ``"package.module:ClassName"`` (:mod:`masnet_mj.policies.plugins`), so it is a ``str``, not a
    ``Literal``.
    """

    SECTION: ClassVar[str] = "policy"

    algorithm: str = field(default="cvt", metadata=meta(policy=True))
    encroach_gain: float = field(default=0.8, metadata=meta(positive=True, unit=True))
    graph: Graph = "ba"
    ba_edges: int = field(default=2, metadata=meta(positive=True))
    graph_seed: int | None = field(default=None, metadata=meta(nonneg=True))
    settle_tolerance: float = field(
        default=0.0,
        metadata=meta(nonneg=True, unit=True, doc="|M_m - M_i| / M_i below which rho_0 = 0"),
    )
    decision_period: float = field(
        default=0.0, metadata=meta(nonneg=True, doc="[s] between decisions; 0: every tick")
    )
    target_smoothing: float = field(
        default=0.0, metadata=meta(nonneg=True, doc="[s] time constant on targets; 0: none")
    )
    encroach: EncroachRule = "random"
    hold_distance: float = field(
        default=0.0, metadata=meta(nonneg=True, doc="[m] target distance below which a robot holds")
    )

    def __post_init__(self) -> None:
        check_fields(self, self.SECTION)
        check_policy(self)


@dataclass(frozen=True)
class SafetyConfig:
    """Reference shaping between the policy and the PD law."""

    SECTION: ClassVar[str] = "safety"

    mode: SafetyMode = "none"
    max_speed: float = field(default=0.1, metadata=meta(positive=True, doc="[m/s] per axis"))
    min_distance: float = field(default=0.005, metadata=meta(nonneg=True, doc="[m]"))
    coupling: SafetyCoupling = field(
        default="joint",
        metadata=meta(doc="mink: one QP per group of robots in range, or each robot its own"),
    )

    def __post_init__(self) -> None:
        check_fields(self, self.SECTION)


@dataclass(frozen=True)
class GasConfig:
    """How the gas evolves (``docs/mission.md``): the paper's fixed plumes (``analytic``), or a
    density on the sensor grid that leaks, spreads, decays and is sprayed (``neutralization``)."""

    SECTION: ClassVar[str] = "gas"

    model: GasModel = "analytic"
    initial: GasInitial = field(
        default="plumes", metadata=meta(doc="gas at t = 0: the [field] plumes, or none")
    )
    leak_rate: float = field(
        default=0.0, metadata=meta(nonneg=True, doc="[density/s] peak of each source's leak")
    )
    leak_until: float | None = field(
        default=None, metadata=meta(nonneg=True, doc="[s] the leak stops; unset: never")
    )
    diffusion: float = field(default=0.0, metadata=meta(nonneg=True, doc="D [m^2/s]"))
    wind: tuple[float, float] = field(default=(0.0, 0.0), metadata=meta(doc="[m/s]"))
    decay_rate: float = field(default=0.0, metadata=meta(nonneg=True, doc="[1/s]"))
    spray_rate: float = field(
        default=0.01, metadata=meta(nonneg=True, doc="[density m^2/s] per robot")
    )
    spray_radius: float = field(default=0.05, metadata=meta(positive=True, doc="[m]"))
    tank: float | None = field(
        default=None, metadata=meta(positive=True, doc="[density m^2] per robot; unset: no limit")
    )

    def __post_init__(self) -> None:
        check_fields(self, self.SECTION)


@dataclass(frozen=True)
class NetworkConfig:
    """The network between the sensors and the robots and among the robots (docs/network.md).

    Every key's default is a perfect network (nothing lost, nothing late, no range): the run is
    then the one without a ``[network]`` section, bit for bit (:attr:`perfect`).
    """

    SECTION: ClassVar[str] = "network"

    loss: float = field(
        default=0.0,
        metadata=meta(
            nonneg=True, unit=True, doc="probability a sensor's reading of a period is lost"
        ),
    )
    delay: float = field(
        default=0.0,
        metadata=meta(nonneg=True, doc="[s] latency of readings and of robot-to-robot messages"),
    )
    sensor_range: float | None = field(
        default=None, metadata=meta(positive=True, doc="[m] farthest a sensor reaches; unset: any")
    )
    robot_range: float | None = field(
        default=None,
        metadata=meta(
            positive=True, doc="[m] robot-to-robot radius of temporary links; unset: any"
        ),
    )
    eternal_in_range: bool = field(
        default=False,
        metadata=meta(doc="eternal links also carry only within robot_range (false: always)"),
    )
    link_loss: float = field(
        default=0.0,
        metadata=meta(nonneg=True, unit=True, doc="probability a robot-to-robot message is lost"),
    )
    seed: int | None = field(
        default=None, metadata=meta(nonneg=True, doc="seed of the losses; unset: the scenario's")
    )

    def __post_init__(self) -> None:
        check_fields(self, self.SECTION)
        check_network(self)

    @property
    def perfect(self) -> bool:
        """Whether nothing is lost, late or out of range: the loop then models no network."""
        return (
            self.loss == 0.0
            and self.delay == 0.0
            and self.sensor_range is None
            and self.robot_range is None
            and self.link_loss == 0.0
        )


@dataclass(frozen=True)
class Scenario:
    """A whole scenario, validated. ``path`` is where it was read from (for messages)."""

    name: str = field(default="unnamed", metadata=meta(plain_name=True))
    description: str = ""
    seed: int = field(default=0, metadata=meta(nonneg=True))
    duration: float = field(default=40.0, metadata=meta(positive=True, doc="[s]"))
    arena: ArenaConfig = dataclasses.field(default_factory=ArenaConfig)
    field: FieldConfig = dataclasses.field(default_factory=FieldConfig)
    sensors: SensorConfig = dataclasses.field(default_factory=SensorConfig)
    sources: SourceConfig = dataclasses.field(default_factory=SourceConfig)
    robots: RobotConfig = dataclasses.field(default_factory=RobotConfig)
    control: ControlConfig = dataclasses.field(default_factory=ControlConfig)
    policy: PolicyConfig = dataclasses.field(default_factory=PolicyConfig)
    safety: SafetyConfig = dataclasses.field(default_factory=SafetyConfig)
    gas: GasConfig = dataclasses.field(default_factory=GasConfig)
    network: NetworkConfig = dataclasses.field(default_factory=NetworkConfig)
    faults: tuple[FaultConfig, ...] = dataclasses.field(
        default=(), metadata=meta(empty_ok=True, doc="[[faults]] tables, docs/mission.md")
    )
    path: str = dataclasses.field(default="<defaults>", metadata={"internal": True})

    def __post_init__(self) -> None:
        object.__setattr__(self, "faults", faults_from(self.faults, type(self).__name__))
        check_fields(self)
        check_scenario(self)
        check_gas(self)
        check_faults(self)
        check_network_policy(self)
        check_limits(self)

    @property
    def arena_size(self) -> float:
        """Side of the square arena (0, arena_size)^2 [m] (``arena.size``)."""
        return self.arena.size

    def resolved_seed(self, explicit: int | None) -> int:
        """A concern's own seed (``sensors.noise_seed``, ...) if given, else the scenario's."""
        return self.seed if explicit is None else explicit

    @property
    def start_region(self) -> tuple[Vec2, Vec2]:
        """``robots.start_box`` shrunk so that a hull centred in it lies inside the arena [m]."""
        return hull_region(self.robots.start_box, self.arena_size)

    @property
    def n_ticks(self) -> int:
        """Control ticks in the run: the duration's tick (:func:`masnet_mj.schedule.tick_of`),
        at least one."""
        return max(1, tick_of(self.duration, self.control.rate))

    def source_amplitudes(self) -> tuple[float, ...]:
        """Each source's amplitude A_j: ``sources.amplitudes``, else ``field.amplitude``."""
        n = len(self.sources.positions)
        return self.sources.amplitudes or (self.field.amplitude,) * n

    def source_decays(self) -> tuple[float, ...]:
        """Each source's decay k_j [1/m^2]: ``sources.decays``, else ``field.decay``."""
        n = len(self.sources.positions)
        return self.sources.decays or (self.field.decay,) * n


#: The TOML tables, by name, and the dataclass each is read into.
SECTIONS: dict[str, type] = {
    f.name: typing.get_type_hints(Scenario)[f.name]
    for f in dataclasses.fields(Scenario)
    if dataclasses.is_dataclass(typing.get_type_hints(Scenario)[f.name])
}
