"""The control loop: one straight pass per tick.

    sense -> partition -> policy -> safety (reference) -> observe -> PD force -> mj_step x
    substeps -> sources move

The loop imports the parts; the parts never import the loop. It never branches on a policy's
name: the policy is a :class:`~masnet_mj.policies.Policy` chosen by the registry. Observers (the
recorder) receive :class:`~masnet_mj.tick.RunInfo` once (``Simulation.info``) and a
:class:`~masnet_mj.tick.TickState` per tick, and never change the run.

A run is an episode driven one tick at a time: :meth:`Simulation.reset` measures tick 0,
each :meth:`~Simulation.step` acts on the last tick's decision and measures the next, until
:attr:`~Simulation.done`; :meth:`~Simulation.result` gives the :class:`RunResult`.
:meth:`~Simulation.run` is exactly that loop, with stop signals and a progress bar.
"""

from __future__ import annotations

import dataclasses
import signal
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from masnet_mj import control, metrics, mujoco_messages, streams
from masnet_mj.ending import RunEnd
from masnet_mj.exceptions import SimulationError
from masnet_mj.faults import FaultSchedule, partition_working, remove_from_collisions
from masnet_mj.fields import FieldModel, JobMeter, make_field_model
from masnet_mj.layout import sensor_positions, start_positions
from masnet_mj.network import NetworkModel
from masnet_mj.partition import Partition, PartitionTracker
from masnet_mj.partitions_meter import PartitionsMeter
from masnet_mj.policies import Observation, Policy, Targets, make_policy
from masnet_mj.recovery import RecoveryMeter
from masnet_mj.result import RunResult
from masnet_mj.safety.base import Reference
from masnet_mj.safety.factory import make_reference_filter
from masnet_mj.scenario import Scenario
from masnet_mj.series import SeriesAccumulator
from masnet_mj.sources import SourceMotion, make_source_motion
from masnet_mj.stopping import StopRequest
from masnet_mj.tick import Meter, RunInfo, TickState
from masnet_mj.voronoi import DeferredCells
from masnet_mj.voronoi_ridges import RidgeMemo
from masnet_mj.world import World

Observer = Callable[[TickState], None]


@dataclass
class _Episode:
    """The state of one run (one :meth:`Simulation.reset` and its steps) not in MuJoCo's data."""

    sources: SourceMotion
    noise_rng: np.random.Generator
    policy_rng: np.random.Generator
    tracker: PartitionTracker
    #: Readings that never change (static sources, noiseless sensors), else None.
    static_readings: np.ndarray | None
    #: The faults and the fleet state (None: no faults); "tracker": the working robots' one.
    faults: FaultSchedule | None
    trackers: dict[str, PartitionTracker]
    #: The robots' Voronoi ridges, computed once a tick for all that read them.
    ridges: RidgeMemo
    series: SeriesAccumulator
    meters: list[Meter]
    observers: tuple[Observer, ...]
    #: The stop signals' request while :meth:`Simulation.run` listens for them, else None.
    stop: StopRequest | None
    #: What reaches each robot (a ``[network]`` that is not perfect), else None: the truth.
    network: NetworkModel | None = None
    end: RunEnd = field(default_factory=RunEnd)
    #: MuJoCo's messages of this run (:mod:`masnet_mj.mujoco_messages`).
    messages: list[str] = field(default_factory=list)
    #: The last tick measured, and whether the run stops there.
    state: TickState | None = None
    done: bool = False
    #: Wall time spent in reset() and step() [s].
    wall: float = 0.0
    result: RunResult | None = None


class Simulation:
    """A scenario made ready to run: world built, sensors placed, policy made.

    Every run (:meth:`run`, or :meth:`reset` then :meth:`step` until :attr:`done`) starts
    from the same start state, so two runs give the same result.

    Args:
        scenario: A validated scenario.
        policy: A policy object to decide instead of the scenario's ``policy.algorithm``
            (kept when :meth:`reset` changes the seed); None builds the scenario's.
    """

    def __init__(self, scenario: Scenario, *, policy: Policy | None = None) -> None:
        self._given_policy = policy
        self._episode: _Episode | None = None
        # Set by run() around its reset: the episode then listens for stop signals.
        self._stop: StopRequest | None = None
        self._build(scenario)

    def _build(self, scenario: Scenario) -> None:
        """Everything a run needs that follows from the scenario (its seed included)."""
        self.scenario = s = scenario
        self.n = s.robots.count
        self.start = start_positions(s)
        self.sensors = sensor_positions(s)
        # Each sensor stands for an equal share of the arena (eq. 4 times Delta A), so masses
        # and H1 approximate the integrals of eq. 1 whatever the sensor count.
        self.cell_area = s.arena_size**2 / len(self.sensors)
        self.amplitudes = np.array(s.source_amplitudes())
        self.decays = np.array(s.source_decays())
        self.field_model = make_field_model(s, self.sensors)
        self.policy = self._given_policy if self._given_policy is not None else make_policy(s)
        self.world = World.build(
            self.start,
            np.array(s.sources.positions, dtype=float),
            timestep=s.control.timestep,
            force_limit=s.control.force_limit,
            arena_size=s.arena_size,
        )
        self.safety = make_reference_filter(s, self.world)
        # Per-run constants of the tick: no faults, the PD law's masses, a field that evolves.
        self._all_working = np.ones(self.n, dtype=bool)
        self._all_working.flags.writeable = False
        self._mass_column = self.world.masses[:, None]
        self._field_advances = type(self.field_model).advance is not FieldModel.advance
        self.info = RunInfo(s, self.sensors, self.policy.eternal_links, self.world.hull_radius)

    def reset(
        self,
        seed: int | None = None,
        *,
        observers: Sequence[Observer] = (),
        spill: Path | None = None,
    ) -> TickState:
        """Start a run: the world at its start state, fresh random streams, tick 0 measured.

        Args:
            seed: A new master seed: the scenario with it replaces this one (start positions,
                sensors, graph and streams follow it), for this run and the ones after. None
                keeps the scenario's.
            observers: Called with every tick's state from this one on, in order.
            spill: Keep the per-tick series in this file rather than in memory (a long run
                then holds a bounded amount of memory); it stays until the caller removes it.

        Returns:
            Tick 0: the sensors read, the partition, the policy's decision and the reference,
            not yet acted on.
        """
        if self._episode is not None and self._episode.result is None:
            self._episode.series.close()  # an unfinished run's spill file, closed
        self._episode = None
        if seed is not None and seed != self.scenario.seed:
            self._build(dataclasses.replace(self.scenario, seed=seed))
        started = time.perf_counter()
        messages: list[str] = []
        with mujoco_messages.captured(messages), _quiet():
            episode = self._start(tuple(observers), spill)
            episode.messages = messages
            self._episode = episode
            state = self._decide(episode, 0, final=self.scenario.n_ticks == 0)
            self._record(episode, state)
        episode.wall += time.perf_counter() - started
        return state

    def step(self, targets: Targets | None = None) -> TickState:
        """Act on the last tick's decision (PD force, the physics steps of one control
        period, the sources and the gas), then measure and decide the next tick.

        Args:
            targets: A decision for the last tick instead of the policy's (a learning
                environment's action; shapes (n, 2) [m] and (n,)): the safety layer shapes it
                into the reference acted on, and it replaces the policy's in the last row of
                the series (modes, safety figures). Observers have seen the policy's decision
                of that tick. None acts on the policy's.

        Raises:
            SimulationError: Before :meth:`reset`, or once the run is :attr:`done`.
        """
        episode = self._running("step()")
        started = time.perf_counter()
        with mujoco_messages.captured(episode.messages), _quiet():
            if targets is not None:
                self._redecide(episode, targets)
            state = self._advance(episode)
        episode.wall += time.perf_counter() - started
        return state

    def _redecide(self, episode: _Episode, targets: Targets) -> None:
        """The last tick decided by ``targets``: its reference, its row."""
        state = episode.state
        assert state is not None
        reference = self.safety.filter(
            state.positions, state.velocities, targets.positions, targets.gains
        )
        # The positions are the same: the closest pair, and every measurement, stand.
        episode.state = state = state.with_decision(targets, reference)
        episode.series.replace_last(state)

    def _advance(self, episode: _Episode) -> TickState:
        """:meth:`step`'s work, within the caller's message capture and numpy error state."""
        assert episode.state is not None  # reset() measured tick 0
        self._act(episode, episode.state)
        tick = episode.state.tick + 1
        state = self._decide(episode, tick, final=tick == self.scenario.n_ticks)
        self._record(episode, state)
        return state

    @property
    def done(self) -> bool:
        """Whether the run has ended: the final tick, a divergence, or a stop signal (in
        :meth:`run`). True before the first :meth:`reset`."""
        return self._episode is None or self._episode.done

    def result(self) -> RunResult:
        """The run so far, as a result; it ends the run (a :meth:`step` after it raises).

        Raises:
            SimulationError: Before :meth:`reset`.
        """
        episode = self._episode
        if episode is None:
            raise SimulationError("result(): no run yet; call reset() first")
        if episode.result is None:
            episode.result = self._result(episode, episode.wall)
        return episode.result

    def run(
        self,
        observers: Sequence[Observer] = (),
        progress: bool = False,
        spill: Path | None = None,
    ) -> RunResult:
        """Run the scenario from its start state to its end, a stop signal, or divergence:
        :meth:`reset`, :meth:`step` until :attr:`done`, :meth:`result`.

        Args:
            observers: Called with every tick's state, in order.
            progress: Show a progress bar on stderr (only when it is a terminal).
            spill: Keep the per-tick series in this file rather than in memory.

        Returns:
            The result, with ``status`` "complete", "interrupted" (SIGINT, SIGTERM or SIGHUP:
            the first ends the run after the current tick, a second SIGINT at once) or
            "diverged" (a non-finite state or a robot outside the arena; ``stop_reason`` says
            why). Every status carries the rows up to where the run stopped.
        """
        bar = _progress(self.scenario.n_ticks, self.scenario.name) if progress else None
        self._stop = stop = StopRequest()
        started = time.perf_counter()
        try:
            self.reset(observers=observers, spill=spill)
            episode = self._episode
            assert episode is not None
            # step() until done, its capture and error state entered once for the whole loop.
            with mujoco_messages.captured(episode.messages), _quiet():
                while not episode.done:
                    self._advance(episode)
                    if bar is not None:
                        bar.update(1)
        except KeyboardInterrupt:  # a second Ctrl-C, or no handler outside the main thread
            if self._episode is None:
                raise  # while the start state was made: nothing ran
            end = self._episode.end
            end.status, end.signum = "interrupted", end.signum or signal.SIGINT
        finally:
            self._stop = None
            stop.release()
            if bar is not None:
                bar.close()
        assert self._episode is not None
        self._episode.result = self._result(self._episode, time.perf_counter() - started)
        return self._episode.result

    def _running(self, call: str) -> _Episode:
        episode = self._episode
        if episode is None:
            raise SimulationError(f"{call}: no run yet; call reset() first")
        if episode.result is not None:
            raise SimulationError(f"{call}: the run has ended (result() was called); call reset()")
        if episode.done:
            raise SimulationError(f"{call}: the run is done (see done); call reset()")
        return episode

    def _record(self, episode: _Episode, state: TickState) -> None:
        """A tick measured: its row, the meters and observers, and whether the run stops."""
        episode.series.add(state)
        for meter in episode.meters:
            meter(state)
        if episode.observers:
            # Observers get read-only views: none can change what the run or another sees.
            seen = state.read_only()
            for observe in episode.observers:
                observe(seen)
        episode.state = state
        episode.done = state.final or episode.end.check(state, episode.stop, self.info)

    def _meters(self, faults: FaultSchedule | None) -> list[Meter]:
        """This run's meters: the job of cleaning when the gas evolves, recovery from faults,
        and H1/H2 on both partitions."""
        meters: list[Meter] = []
        if self.field_model.evolves:
            meters.append(JobMeter(self.n, 1.0 / self.scenario.control.rate))
        if faults is not None:
            meters.append(RecoveryMeter(faults, self.scenario.control.rate))
        meters.append(PartitionsMeter())
        return meters

    def _start(self, observers: tuple[Observer, ...] = (), spill: Path | None = None) -> _Episode:
        """Reset the world to the start state and make the run's fresh random streams."""
        s = self.scenario
        source_start = np.array(s.sources.positions, dtype=float)
        self.world.reset(self.start, source_start)
        self.policy.reset()
        self.safety.reset()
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
        self.field_model.reset(source_start)
        static_readings = None
        if self.field_model.static and not s.faults:
            static_readings = self.field_model.read(sources.positions, None)
            static_readings.flags.writeable = False  # handed to every tick's observers
        faults = FaultSchedule.of(s, len(self.sensors))
        # The run's one diagram of the robots per tick, for the tracker, the policy and the
        # observers' cells alike.
        memo = RidgeMemo()
        return _Episode(
            ridges=memo,
            sources=sources,
            noise_rng=streams.stream(s.resolved_seed(s.sensors.noise_seed), streams.NOISE),
            policy_rng=streams.stream(s.seed, streams.POLICY),
            tracker=PartitionTracker(
                self.sensors,
                self.cell_area,
                static_readings=static_readings,
                origin=(s.arena_size / 2, s.arena_size / 2),
                ridge_memo=memo,
            ),
            static_readings=static_readings,
            faults=faults,
            trackers={},
            series=SeriesAccumulator(self.n, spill=spill),
            meters=self._meters(faults),
            observers=observers,
            stop=self._stop,
            network=self._network(),
        )

    def _network(self) -> NetworkModel | None:
        """This run's network, fresh; None for a perfect one, which leaves the loop as it is
        without a ``[network]`` section (bit for bit)."""
        if self.scenario.network.perfect:
            return None
        return NetworkModel(
            self.scenario,
            self.sensors,
            self.cell_area,
            self.policy.eternal_links,
            messages=self.policy.uses_graph,
        )

    def _sources_static(self) -> bool:
        return self.scenario.sources.motion == "static" or self.scenario.sources.speed == 0.0

    def _decide(self, episode: _Episode, tick: int, final: bool) -> TickState:
        """Sense, partition, choose targets and shape the reference."""
        world = self.world
        positions, velocities = world.positions(), world.velocities()
        sources = episode.sources.positions.copy()
        readings, part, h1, h2 = self._sense(episode, tick, positions, sources)
        faults = episode.faults
        links_up = faults.links_up(self.n) if faults is not None and faults.link_failure else None
        observation = Observation(
            positions, velocities, part, sources, readings, links_up, ridges=episode.ridges
        )
        network, believed = episode.network, None
        if network is not None:
            # The policy decides from what reached each robot; the metrics stay on the truth.
            believed, knowledge = network.observe(
                tick, positions, part, readings, links_up, episode.ridges
            )
            observation = observation._replace(partition=believed, knowledge=knowledge)
        decision = self.policy.decide(observation, episode.policy_rng)
        extra = self.field_model.extra()
        if network is not None:
            extra.update(network.extra(part.masses))
        if decision.served is not None:
            # The paper's H1, H2 (eq. 2, 5) are on the Voronoi cells: kept beside the served
            # cells' (docs/metrics.md), as columns of the run's rows.
            extra.update(h1_voronoi=h1, h2_voronoi=h2)
            part, h1, h2 = self._served(decision.served, positions, readings, episode)
        targets = decision.targets
        if self.policy.placeholder:
            # The decision comes with step(targets), which shapes it: no solve for this one.
            reference = Reference(positions, np.zeros_like(positions), False, 0.0)
        else:
            # The safety layer keeps the robots apart by their measured positions (on-board
            # ranging), never by what a [network] carried: docs/network.md.
            reference = self.safety.filter(positions, velocities, targets.positions, targets.gains)
        min_pair_distance = self._closest(positions, faults, reference.closest)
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
            h1=h1,
            h2=h2,
            mean_centroid_distance=metrics.mean_centroid_distance(positions, part.centroids),
            min_pair_distance=min_pair_distance,
            robot_contacts=world.contact_count,
            field=self.field_model.snapshot(sources, tick),
            arena_size=self.scenario.arena_size,
            policy_cells=(
                DeferredCells(positions, self.scenario.arena_size, episode.ridges)
                if decision.cells is None
                else decision.cells
            ),
            extra=extra,
            working=None if episode.faults is None else episode.faults.working.copy(),
            ridges=episode.ridges,
            believed=believed,
        )

    def _sense(
        self, episode: _Episode, tick: int, positions: np.ndarray, sources: np.ndarray
    ) -> tuple[np.ndarray, Partition, float, float]:
        """Faults due, readings, the partition, H1 and H2 (over the working robots)."""
        tracker, faults = episode.tracker, episode.faults
        if faults is None:
            readings = episode.static_readings
            if readings is None:
                readings = self.field_model.read(sources, episode.noise_rng)
                part = tracker.update(positions, readings)
            else:
                part = tracker.update(positions)
            h1 = tracker.information_uncertainty(positions)
            return readings, part, h1, metrics.workload_imbalance(part.masses)
        readings = self.field_model.read(sources, episode.noise_rng)
        if faults.apply(tick):
            for robot in faults.removed:
                remove_from_collisions(self.world, robot)
                self.safety.remove(robot)  # and no reference keeps clear of it
            episode.trackers["tracker"] = self._tracker(episode.ridges)
        # Robots whose motors are off (failed, or not yet joined) coast: obstacles, not steered.
        self.safety.drive(faults.working)
        tracker = episode.trackers.get("tracker", tracker)
        # A dropped sensor reads 0: it adds no workload and no weight to any centroid.
        readings = np.where(faults.reporting, readings, 0.0)
        part = partition_working(tracker, positions, faults.working, readings)
        # With nobody working the tracker partitioned all robots (faults.partition_working).
        updated = positions[faults.working] if faults.working.any() else positions
        h1 = tracker.information_uncertainty(updated)
        return readings, part, h1, metrics.workload_imbalance(part.masses[faults.working])

    def _served(
        self, served: Partition, positions: np.ndarray, readings: np.ndarray, episode: _Episode
    ) -> tuple[Partition, float, float]:
        """The partition a policy serves, with its H1 and H2 (over the working robots)."""
        faults = episode.faults
        masses = served.masses if faults is None else served.masses[faults.working]
        h1 = metrics.information_uncertainty(
            self.sensors, readings, positions, served.assignment, self.cell_area
        )
        return served, h1, metrics.workload_imbalance(masses)

    def _tracker(self, memo: RidgeMemo) -> PartitionTracker:
        origin = (self.scenario.arena_size / 2,) * 2
        return PartitionTracker(self.sensors, self.cell_area, origin=origin, ridge_memo=memo)

    def _closest(
        self, positions: np.ndarray, faults: FaultSchedule | None, closest: float | None
    ) -> float:
        """The smallest centre distance of two robots in the scene [m]: a robot removed by a
        fault collides with nothing, and no pair with it counts."""
        if faults is not None and faults.removed:
            return metrics.min_pair_distance(np.delete(positions, faults.removed, axis=0))
        # The safety layer's closed form may have measured every pair of these positions with
        # min_pair_distance's arithmetic (Reference.closest): the same float, reused.
        if closest is not None and metrics.pairwise(self.n):
            return closest
        return metrics.min_pair_distance(positions)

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
            self._mass_column,
            world.force_limit,
        )
        if episode.faults is None:
            working = self._all_working
        else:
            working = episode.faults.working
            # A failed robot's motors stop.
            force = np.where(working[:, None], force, 0.0)
        world.step(force, s.control.substeps)
        if self._field_advances:
            self.field_model.advance(
                1.0 / s.control.rate, episode.sources.positions, world.positions(), working
            )
        if not self._sources_static():
            episode.sources.step(1.0 / s.control.rate, world.positions())
            world.set_sources(episode.sources.positions)

    def _result(self, episode: _Episode, wall: float) -> RunResult:
        """The run's result: the series closed, the meters' and the field's figures."""
        series, end = episode.series, episode.end
        if not len(series):  # interrupted before the first measurement
            with mujoco_messages.captured(episode.messages), _quiet():
                series.add(self._decide(episode, 0, final=True))
        series.close()
        end.messages = list(episode.messages)
        # The final measurement's decision is never acted on: its solve is not counted.
        acted = slice(0, max(0, len(series) - 1))
        solve_ms = series.column("safety_solve_ms")[acted]
        pair = series.column("min_pair_distance")
        extra = self.field_model.summary()
        for meter in episode.meters:
            extra.update(meter.summary())
        if episode.network is not None:
            extra["network"] = episode.network.summary()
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
                **extra,
            },
            series={
                "min_pair_distance": pair,
                "robot_contacts": series.column("robot_contacts").astype(np.int64),
                "encroaching": series.column("encroaching").astype(np.int64),
            },
        )


def _quiet() -> np.errstate:
    """A diverging run overflows on its way out; the divergence check reports it in one line,
    so numpy's warnings would only repeat it on stderr."""
    return np.errstate(over="ignore", invalid="ignore", divide="ignore")


def _progress(total: int, name: str) -> Any:
    from tqdm import tqdm

    # disable=None: a bar on a terminal, silence in logs and CI.
    return tqdm(total=total, desc=name, unit="tick", disable=None, leave=False)
