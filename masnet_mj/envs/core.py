"""The MAS-net driven by actions, one control tick per step: what both environments share.

An action is every robot's target; it replaces the policy's decision of the tick
(``Simulation.step(targets)``), so it goes through the same safety layer (mink, unless the
scenario or the ``safety=False`` option turns it off) and the same PD law as Algorithms 1-2.
The simulation's own policy only holds every robot where it is, a placeholder that the
action replaces before anything acts on it.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from masnet_mj import graph
from masnet_mj.envs.observations import ObservationShape, Observer
from masnet_mj.policies import Decision, Observation, Policy, Targets, plain_targets
from masnet_mj.scenario import Scenario, load_scenario, resolve_scenario
from masnet_mj.simulation import Simulation
from masnet_mj.tick import TickState


class _Hold(Policy):
    """Every robot's target is where it is: the placeholder an action replaces."""

    placeholder = True

    def decide(self, observation: Observation, rng: np.random.Generator) -> Decision:
        return Decision(_targets(observation.positions.copy()))


def _targets(points: np.ndarray) -> Targets:
    """``plain_targets(points)`` without the copy, its gains, modes and leaders made once per
    robot count (read-only: a tick's state cannot change another's)."""
    return Targets(points, *_constant_columns(len(points)))


@functools.lru_cache(maxsize=8)
def _constant_columns(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """plain_targets' gains, modes and leaders for n robots, read-only."""
    targets = plain_targets(np.zeros((n, 2)))
    columns = (targets.gains, targets.modes, targets.leaders)
    for column in columns:
        column.flags.writeable = False
    return columns


def load(
    scenario: str | Path | Scenario,
    overrides: Sequence[str] = (),
    duration: float | None = None,
    safety: bool = True,
) -> Scenario:
    """The scenario an environment runs: a shipped name, a TOML path or a Scenario.

    Args:
        scenario: ``"paper-static-cvt"``, a path, or a loaded Scenario.
        overrides: ``--set`` style overrides (``"robots.count=8"``).
        duration: Episode length [s]; None keeps the scenario's.
        safety: False turns the safety layer off (``safety.mode = "none"``).
    """
    extra = [] if safety else ["safety.mode=none"]
    if isinstance(scenario, Scenario):
        if not overrides and duration is None and safety:
            return scenario
        scenario = scenario.path
    return load_scenario(resolve_scenario(str(scenario)), [*overrides, *extra], duration=duration)


def make_core(
    scenario: str | Path | Scenario = "paper-static-cvt",
    *,
    overrides: Sequence[str] = (),
    duration: float | None = None,
    safety: bool = True,
    h2_weight: float = 0.0,
    neighbours: int = 6,
    map_cells: int = 8,
    map_side: float | None = None,
    comm_radius: float | None = None,
) -> Core:
    """The environments' options, in one place (both environments take them as keywords).

    Args:
        scenario: A shipped scenario's name, a TOML path, or a Scenario.
        overrides: ``--set`` style overrides (``["robots.count=8"]``).
        duration: Episode length [s] (truncation); None keeps the scenario's.
        safety: False turns the safety layer off: actions reach the PD law as they are.
        h2_weight: Weight of the H2 term of the reward (0: H1 only).
        neighbours: Neighbour slots per robot in the observation.
        map_cells: Side K of each robot's K x K local map.
        map_side: Side of the local map [m]; None: a quarter of the arena.
        comm_radius: Farthest neighbour a robot hears [m]; None: any.
    """
    loaded = load(scenario, overrides, duration, safety)
    shape = ObservationShape(
        neighbours=neighbours,
        map_cells=map_cells,
        map_side=loaded.arena_size / 4 if map_side is None else map_side,
        comm_radius=float("inf") if comm_radius is None else comm_radius,
    )
    return Core(loaded, shape, h2_weight)


def check_render_mode(render_mode: str | None) -> None:
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")


class StepResult(NamedTuple):
    """One environment step's outcome, for the whole team."""

    observation: dict[str, np.ndarray]
    reward: float
    terminated: bool
    truncated: bool
    info: dict[str, Any]


class Core:
    """A Simulation stepped by actions, with the robots' observations and the reward.

    Reward: the decrease of the team's H1 over the step, as a fraction of H1 at the episode's
    start, so that an episode's return is the share of the initial uncertainty removed; with
    ``h2_weight`` w > 0, minus w times the increase of H2 over H2 at the start. A start with H1
    (or H2) zero uses 1 instead (nothing to remove).

    An episode is truncated at the scenario's duration and terminated if the run diverges.
    """

    def __init__(self, scenario: Scenario, shape: ObservationShape, h2_weight: float = 0.0) -> None:
        self.shape = shape
        self.h2_weight = h2_weight
        self.sim = Simulation(scenario, policy=_Hold(scenario))
        self.n = scenario.robots.count
        self.size = scenario.arena_size
        self._build_observer()
        self.state: TickState | None = None
        self._h1_scale = self._h2_scale = 1.0

    def _build_observer(self) -> None:
        # The MAS-net's eternal links, held for the whole task whatever decides, and the
        # observer that holds them (and their matrix) for the episodes on these sensors.
        self.eternal = graph.scenario_links(self.sim.scenario)
        self.observer = Observer(
            self.sim.sensors, self.size, self.shape, eternal=self.eternal, robots=self.n
        )

    def reset(self, seed: int | None) -> dict[str, np.ndarray]:
        """A new episode (the scenario with master seed ``seed``, or its own); tick 0 seen."""
        before = self.sim.scenario.seed
        state = self.sim.reset(seed)
        if self.sim.scenario.seed != before:  # rebuilt: new sensors, links may follow
            self._build_observer()
        self.state = state
        self._h1_scale = state.h1 if state.h1 > 0 else 1.0
        self._h2_scale = state.h2 if state.h2 > 0 else 1.0
        return self.observe(state)

    def observe(self, state: TickState) -> dict[str, np.ndarray]:
        """Every robot's observation of ``state`` (:mod:`masnet_mj.envs.observations`)."""
        part = state.partition
        return self.observer.observe_tick(
            state.positions, state.velocities, part.assignment, part.masses, state.readings
        )

    def step(self, targets: np.ndarray) -> StepResult:
        """One control tick with every robot driving to ``targets``, shape (n, 2) [m]."""
        assert self.state is not None
        before = self.state
        # np.clip makes a new array: the action is not kept.
        positions = np.clip(np.asarray(targets, dtype=float).reshape(self.n, 2), 0.0, self.size)
        state = self.sim.step(_targets(positions))
        self.state = state
        reward = (before.h1 - state.h1) / self._h1_scale
        if self.h2_weight > 0:
            reward -= self.h2_weight * (state.h2 - before.h2) / self._h2_scale
        status = self.sim.result().status if self.sim.done else "running"
        terminated = status == "diverged"
        truncated = self.sim.done and not terminated
        info: dict[str, Any] = {"tick": state.tick, "time": state.time, "status": status}
        info.update(h1=state.h1, h2=state.h2)
        return StepResult(self.observe(state), float(reward), terminated, truncated, info)

    def working(self) -> np.ndarray:
        """Which robots take part now (faults: failed or not yet joined robots do not)."""
        assert self.state is not None
        if self.state.working is None:
            return np.ones(self.n, dtype=bool)
        return self.state.working


__all__ = ["Core", "StepResult", "check_render_mode", "load", "make_core"]
