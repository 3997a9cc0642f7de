"""The control loop: one straight pass per tick.

    sense -> partition -> policy -> safety (reference) -> observe -> PD force -> mj_step x
    substeps -> sources move

The loop imports the parts; the parts never import the loop. It never branches on a policy's
name: the policy is a :class:`~masnet_mj.policies.Policy` chosen by the registry. Observers (the
recorder) receive :class:`~masnet_mj.tick.RunInfo` once (``Simulation.info``) and a
:class:`~masnet_mj.tick.TickState` per tick, and never change the run.
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from masnet_mj import control, metrics, streams
from masnet_mj.field import sensor_readings
from masnet_mj.health import divergence
from masnet_mj.layout import sensor_positions, start_positions
from masnet_mj.naming import robot_prefix
from masnet_mj.partition import PartitionTracker
from masnet_mj.policies import Observation, make_policy
from masnet_mj.result import RunResult
from masnet_mj.safety import MinkSafety, PassThrough, ReferenceFilter
from masnet_mj.scenario import Scenario
from masnet_mj.series import SeriesAccumulator
from masnet_mj.sources import SourceMotion, make_source_motion
from masnet_mj.stopping import StopRequest
from masnet_mj.tick import FieldSnapshot, RunInfo, TickState
from masnet_mj.world import MESSAGES as _MESSAGES
from masnet_mj.world import World

Observer = Callable[[TickState], None]

#: Robot count above which the mink layer solves one QP per group of binding pairs.
GROUPED_SAFETY_ABOVE = 50


class _Episode(NamedTuple):
    """The state of one call of :meth:`Simulation.run` that is not in MuJoCo's data."""

    sources: SourceMotion
    noise_rng: np.random.Generator
    policy_rng: np.random.Generator
    tracker: PartitionTracker
    #: Readings that never change (static sources, noiseless sensors), else None.
    static_readings: np.ndarray | None


class Simulation:
    """A scenario made ready to run: world built, sensors placed, policy made.

    Every :meth:`run` starts from the same start state, so two calls give the same result.

    Args:
        scenario: A validated scenario.
    """

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = s = scenario
        self.n = s.robots.count
        self.start = start_positions(s)
        self.sensors = sensor_positions(s)
        # Each sensor stands for an equal share of the arena (eq. 4 times Delta A), so masses
        # and H1 approximate the integrals of eq. 1 whatever the sensor count.
        self.cell_area = s.arena_size**2 / len(self.sensors)
        self.amplitudes = np.array(s.source_amplitudes())
        self.decays = np.array(s.source_decays())
        self.policy = make_policy(s)
        self.world = World.build(
            self.start,
            np.array(s.sources.positions, dtype=float),
            timestep=s.control.timestep,
            force_limit=s.control.force_limit,
            arena_size=s.arena_size,
        )
        self.safety = make_reference_filter(s, self.world)
        self.info = RunInfo(s, self.sensors, self.policy.eternal_links, self.world.hull_radius)

    @property
    def eternal_links(self) -> np.ndarray:
        """The policy's eternal links. Shape (e, 2) int."""
        return self.policy.eternal_links

    def run(
        self,
        observers: Sequence[Observer] = (),
        progress: bool = False,
        spill: Path | None = None,
    ) -> RunResult:
        """Run the scenario from its start state to its end, a stop signal, or divergence.

        Args:
            observers: Called with every tick's state, in order.
            progress: Show a progress bar on stderr (only when it is a terminal).
            spill: Keep the per-tick series in this file rather than in memory (a long run
                then holds a bounded amount of memory); it stays until the caller removes it.

        Returns:
            The result, with ``status`` "complete", "interrupted" (SIGINT, SIGTERM or SIGHUP:
            the first ends the run after the current tick, a second SIGINT at once) or
            "diverged" (a non-finite state or a robot outside the arena; ``stop_reason`` says
            why). Every status carries the rows up to where the run stopped.
        """
        episode = self._start()
        n_ticks = self.scenario.n_ticks
        series = SeriesAccumulator(self.n, spill=spill)
        bar = _progress(n_ticks, self.scenario.name) if progress else None
        end = _End()
        messages_before = len(world_messages())
        started = time.perf_counter()
        stop = StopRequest()
        # A diverging run overflows on its way out; the divergence check reports it in one
        # line, so numpy's warnings would only repeat it on stderr.
        quiet = np.errstate(over="ignore", invalid="ignore", divide="ignore")
        try:
            quiet.__enter__()
            for tick in range(n_ticks + 1):
                state = self._decide(episode, tick, final=tick == n_ticks)
                series.add(state)
                for observe in observers:
                    observe(state)
                if state.final or end.check(state, stop, self.info):
                    break
                self._act(episode, state)
                if bar is not None:
                    bar.update(1)
        except KeyboardInterrupt:  # a second Ctrl-C, or no handler outside the main thread
            end.status, end.signum = "interrupted", end.signum or signal.SIGINT
        finally:
            quiet.__exit__(None, None, None)
            stop.release()
            if bar is not None:
                bar.close()
        wall = time.perf_counter() - started
        if not len(series):  # interrupted before the first measurement
            series.add(self._decide(episode, 0, final=True))
        series.close()
        end.messages = world_messages()[messages_before:]
        return self._result(series, episode, wall, end)

    def _start(self) -> _Episode:
        """Reset the world to the start state and make the run's fresh random streams."""
        s = self.scenario
        source_start = np.array(s.sources.positions, dtype=float)
        self.world.reset(self.start, source_start)
        self.policy.reset()
        sources = make_source_motion(
            s.sources.motion,
            source_start,
            speed=s.sources.speed,
            drift_time=s.sources.drift_time,
            evade_radius=s.sources.evade_radius,
            margin=s.sources.margin,
            rng=streams.stream(s.seed, streams.SOURCES),
            size=s.arena_size,
        )
        # Static sources and noiseless sensors read the same every tick: read once, and let the
        # tracker move only the sensors that change cell.
        static_readings = None
        if self._sources_static() and s.sensors.noise_std == 0.0:
            static_readings = self._read(sources.positions)
            static_readings.flags.writeable = False  # handed to every tick's observers
        return _Episode(
            sources=sources,
            noise_rng=streams.stream(s.resolved_seed(s.sensors.noise_seed), streams.NOISE),
            policy_rng=streams.stream(s.seed, streams.POLICY),
            tracker=PartitionTracker(
                self.sensors,
                self.cell_area,
                static_readings=static_readings,
                origin=(s.arena_size / 2, s.arena_size / 2),
            ),
            static_readings=static_readings,
        )

    def _sources_static(self) -> bool:
        return self.scenario.sources.motion == "static" or self.scenario.sources.speed == 0.0

    def _read(self, sources: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """Sensor readings for the sources at ``sources``; noisy when ``rng`` is given."""
        s = self.scenario
        noise = s.sensors.noise_std if rng is not None else 0.0
        return sensor_readings(
            self.sensors, sources, self.amplitudes, self.decays, s.field.threshold, noise, rng
        )

    def _decide(self, episode: _Episode, tick: int, final: bool) -> TickState:
        """Sense, partition, choose targets and shape the reference."""
        world, tracker = self.world, episode.tracker
        positions, velocities = world.positions(), world.velocities()
        sources = episode.sources.positions.copy()
        if episode.static_readings is not None:
            readings = episode.static_readings
            part = tracker.update(positions)
        else:
            readings = self._read(sources, episode.noise_rng)
            part = tracker.update(positions, readings)
        observation = Observation(positions, velocities, part, sources, readings)
        decision = self.policy.decide(observation, episode.policy_rng)
        targets = decision.targets
        reference = self.safety.filter(positions, velocities, targets.positions, targets.gains)
        field_changed = tick == 0 or not self._sources_static()
        return TickState(
            tick=tick,
            # tick / rate rather than the summed physics steps: exact, and the same on replay.
            time=tick / self.scenario.control.rate,
            final=final,
            positions=positions,
            velocities=velocities,
            sources=sources,
            readings=readings,
            partition=part,
            targets=targets,
            reference=reference,
            temporary_links=decision.temporary_links,
            h1=tracker.information_uncertainty(positions),
            h2=metrics.workload_imbalance(part.masses),
            mean_centroid_distance=metrics.mean_centroid_distance(positions, part.centroids),
            min_pair_distance=metrics.min_pair_distance(positions),
            robot_contacts=world.contact_count,
            field=FieldSnapshot(sources, self.amplitudes, self.decays) if field_changed else None,
            arena_size=self.scenario.arena_size,
            policy_cells=decision.cells,
        )

    def _act(self, episode: _Episode, state: TickState) -> None:
        """PD force toward the reference, the physics steps of one tick, then the sources."""
        s, world = self.scenario, self.world
        force = control.pd_force(
            state.positions,
            state.velocities,
            state.reference.positions,
            state.reference.velocities,
            s.control.kp * state.targets.gains,
            s.control.kd,
            world.masses,
            world.force_limit,
        )
        world.step(force, s.control.substeps)
        if not self._sources_static():
            episode.sources.step(1.0 / s.control.rate, world.positions())
            world.set_sources(episode.sources.positions)

    def _result(
        self, series: SeriesAccumulator, episode: _Episode, wall: float, end: _End
    ) -> RunResult:
        # The final measurement's decision is never acted on: its solve is not counted.
        acted = slice(0, max(0, len(series) - 1))
        solve_ms = series.column("safety_solve_ms")[acted]
        pair = series.column("min_pair_distance")
        return RunResult(
            scenario=self.scenario,
            times=series.column("time"),
            h1=series.column("h1"),
            h2=series.column("h2"),
            mean_centroid_distance=series.column("mean_centroid_distance"),
            workloads=series.workloads(),
            positions_final=self.world.positions(),
            sources_final=episode.sources.positions.copy(),
            wall_time_s=wall,
            interrupted=end.status == "interrupted",
            n_sensors=len(self.sensors),
            warnings=self.world.warnings(),
            status=end.status,
            stop_reason=end.reason,
            stop_signal=end.signum,
            extra={
                "min_pair_distance": float(pair.min()),
                "robot_contacts": int(self.world.contact_count),
                "safety_solve_ms_mean": float(np.mean(solve_ms)) if len(solve_ms) else 0.0,
                "safety_failures": int(series.column("safety_failed")[acted].sum()),
                "mujoco_messages": end.messages,
            },
            series={
                "min_pair_distance": pair,
                "robot_contacts": series.column("robot_contacts").astype(np.int64),
                "encroaching": series.column("encroaching").astype(np.int64),
            },
        )


class _End:
    """How a run ended: its status, the stop signal, or the reason it diverged."""

    def __init__(self) -> None:
        self.status = "complete"
        self.signum: int | None = None
        self.reason: str | None = None
        self.messages: list[str] = []

    def check(self, state: TickState, stop: StopRequest, info: RunInfo) -> bool:
        """Whether the run stops after ``state`` (observed; its decision not acted on)."""
        reason = divergence(state, info.arena_size, info.hull_radius)
        if reason is not None:
            self.status, self.reason = "diverged", reason
            return True
        if stop.requested:
            # Stop between ticks: the last row, the observers' last frame and the final
            # positions all describe the same state.
            self.status, self.signum = "interrupted", stop.signum
            return True
        return False


def make_reference_filter(scenario: Scenario, world: World) -> ReferenceFilter:
    """The scenario's safety layer (``safety.mode``)."""
    if scenario.safety.mode == "none":
        return PassThrough()
    if scenario.safety.mode == "mink":
        return MinkSafety(
            world.model,
            world.qpos_adr,
            world.dof_adr,
            [f"{robot_prefix(i)}center" for i in range(world.n_robots)],
            world.hull_geom_ids,
            control_period=1.0 / scenario.control.rate,
            max_speed=scenario.safety.max_speed,
            min_distance=scenario.safety.min_distance,
            kp=scenario.control.kp,
            kd=scenario.control.kd,
            # Above a few dozen robots, independent QPs per group of binding pairs beat one
            # whole-scene QP (docs/swarm.md); below, the whole scene is one small QP.
            grouped=world.n_robots > GROUPED_SAFETY_ABOVE,
        )
    raise ValueError(f"unknown safety mode {scenario.safety.mode!r}")  # pragma: no cover


def world_messages() -> list[str]:
    """MuJoCo's warning texts so far in this process (kept out of ``MUJOCO_LOG.TXT``)."""
    return list(_MESSAGES)


def _progress(total: int, name: str) -> Any:
    from tqdm import tqdm

    # disable=None: a bar on a terminal, silence in logs and CI.
    return tqdm(total=total, desc=name, unit="tick", disable=None, leave=False)
