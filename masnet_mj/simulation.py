"""The control loop: one straight pass per tick.

    sensors read -> partition -> policy -> safety (reference) -> PD force -> mj_step x substeps
    -> sources move

The loop imports the parts; the parts never import the loop. Observers (the recorder) receive
a :class:`TickState` per tick and never change the run.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from masnet_mj import control, graph, metrics, placement, policy
from masnet_mj.exact import exact_partition
from masnet_mj.field import sensor_readings
from masnet_mj.partition import Partition, PartitionTracker
from masnet_mj.safety import MinkSafety, PassThrough, Reference, ReferenceFilter
from masnet_mj.scenario import ARENA_SIZE, ROBOT_RADIUS, Scenario
from masnet_mj.sources import SourceMotion, make_source_motion
from masnet_mj.voronoi import bounded_voronoi
from masnet_mj.world import World, robot_prefix

# Independent random streams, one per concern, all derived from the scenario seed: changing
# one concern's use of randomness never shifts another's draws.
_STREAM_ROBOTS, _STREAM_SENSORS, _STREAM_NOISE, _STREAM_SOURCES, _STREAM_POLICY = range(5)


def stream(seed: int, stream_id: int) -> np.random.Generator:
    """The generator of one concern for a seed."""
    return np.random.default_rng([seed, stream_id])


class TickState(NamedTuple):
    """Everything one tick decided, as observers see it. Arrays must not be modified.

    Attributes:
        tick: Control tick index.
        time: Simulated time at the start of the tick [s].
        positions: Robot positions p_i. Shape (n, 2) [m].
        velocities: Robot velocities. Shape (n, 2) [m/s].
        sources: Source positions. Shape (s, 2) [m].
        readings: Sensor readings. Shape (m,) [density].
        partition: Assignment, workloads and centroids.
        targets: The policy's targets, modes and leaders (None on the final measurement).
        reference: What the PD law tracks: positions and velocities, each shape (n, 2).
        temporary_links: Voronoi-neighbour pairs used this tick (consensus). Shape (p, 2) int.
        cells: The robots' exact Voronoi cells clipped to the arena, when the tick computed
            them (consensus, cvt-exact), else None. Each shape (k, 2) [m].
        h1: Information uncertainty H1.
        h2: Workload imbalance H2.
        mean_centroid_distance: Mean |p_i* - p_i| [m].
        min_pair_distance: Smallest centre distance between two robots [m] (inf for one).
        robot_contacts: Robot-robot contacts summed over all physics steps so far.
    """

    tick: int
    time: float
    positions: np.ndarray
    velocities: np.ndarray
    sources: np.ndarray
    readings: np.ndarray
    partition: Partition
    targets: policy.Targets | None
    reference: Reference
    temporary_links: np.ndarray
    cells: list[np.ndarray] | None
    h1: float
    h2: float
    mean_centroid_distance: float
    min_pair_distance: float
    robot_contacts: int


Observer = Callable[[TickState], None]


@dataclass
class RunResult:
    """What a run produced: the per-tick series and the final state.

    Attributes:
        scenario: The scenario that ran.
        times: Time of each row [s]. Shape (T,).
        h1: Shape (T,).
        h2: Shape (T,).
        mean_centroid_distance: Shape (T,) [m].
        workloads: Shape (T, n).
        positions_final: Shape (n, 2) [m].
        sources_final: Shape (s, 2) [m].
        wall_time_s: Wall-clock time of the loop [s].
        interrupted: True if the run was stopped early (Ctrl-C).
        n_sensors: Sensor count.
        warnings: MuJoCo warnings raised during the run.
        extra: Further summary figures, merged into ``summary.json``.
        series: Further per-row series, written as extra ``metrics.csv`` columns.
    """

    scenario: Scenario
    times: np.ndarray
    h1: np.ndarray
    h2: np.ndarray
    mean_centroid_distance: np.ndarray
    workloads: np.ndarray
    positions_final: np.ndarray
    sources_final: np.ndarray
    wall_time_s: float
    interrupted: bool
    n_sensors: int
    warnings: list[str] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)
    series: dict[str, np.ndarray] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """The ``summary.json`` document."""
        s = self.scenario
        tail = max(1, int(np.ceil(0.1 * len(self.times))))
        out: dict[str, Any] = {
            "scenario": s.name,
            "scenario_file": s.path,
            "seed": s.seed,
            "algorithm": s.policy.algorithm,
            "safety": s.safety.mode,
            "n_robots": s.robots.count,
            "n_sensors": self.n_sensors,
            "sim_time_s": float(self.times[-1]),
            "wall_time_s": self.wall_time_s,
            "interrupted": self.interrupted,
            "h1_final": float(self.h1[-1]),
            "h2_final": float(self.h2[-1]),
            "h1_tail_mean": float(np.mean(self.h1[-tail:])),
            "h2_tail_mean": float(np.mean(self.h2[-tail:])),
            "mean_centroid_distance_final": float(self.mean_centroid_distance[-1]),
            "workloads_final": self.workloads[-1].tolist(),
            "positions_final": self.positions_final.tolist(),
            "sources_final": self.sources_final.tolist(),
            "mujoco_warnings": self.warnings,
        }
        out.update(self.extra)
        return out


class Simulation:
    """A scenario made ready to run: world built, sensors placed, graph grown.

    Args:
        scenario: A validated scenario.
    """

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = s = scenario
        self.n = s.robots.count
        if s.robots.positions is not None:
            start = np.array(s.robots.positions, dtype=float)
        else:
            (x0, y0), (x1, y1) = s.robots.start_box
            lo, hi = ROBOT_RADIUS, ARENA_SIZE - ROBOT_RADIUS
            start = placement.random_start(
                s.robots.count,
                (max(x0, lo), max(y0, lo)),
                (min(x1, hi), min(y1, hi)),
                s.robots.min_separation,
                stream(s.seed, _STREAM_ROBOTS),
            )
        self.start = start
        if s.sensors.layout == "grid":
            self.sensors = placement.grid_sensors(*s.sensors.grid, size=ARENA_SIZE)
        else:
            layout_seed = s.sensors.layout_seed if s.sensors.layout_seed is not None else s.seed
            self.sensors = placement.random_sensors(
                s.sensors.count, stream(layout_seed, _STREAM_SENSORS), size=ARENA_SIZE
            )
        # Each sensor stands for an equal share of the arena (eq. 4 times Delta A), so masses
        # and H1 approximate the integrals of eq. 1 whatever the sensor count.
        self.cell_area = ARENA_SIZE**2 / len(self.sensors)
        self.amplitudes = np.array(s.source_amplitudes())
        self.decays = np.array(s.source_decays())
        graph_seed = s.policy.graph_seed if s.policy.graph_seed is not None else s.seed
        self.eternal_links = (
            graph.eternal_links(self.n, s.policy.graph, s.policy.ba_edges, graph_seed)
            if s.policy.algorithm == "consensus"
            else np.zeros((0, 2), dtype=np.intp)
        )
        self.world = World.build(
            start,
            np.array(s.sources.positions, dtype=float),
            timestep=s.control.timestep,
            force_limit=s.control.force_limit,
        )
        self.safety = make_reference_filter(s, self.world)

    def run(self, observers: Sequence[Observer] = (), progress: bool = False) -> RunResult:
        """Run the scenario to its end, or until Ctrl-C.

        Args:
            observers: Called with every tick's state, in order.
            progress: Show a progress bar on stderr (only when it is a terminal).

        Returns:
            The result; ``interrupted`` is True if Ctrl-C stopped the loop. The first Ctrl-C
            ends the run after the current tick; a second one at once.
        """
        s, world, n = self.scenario, self.world, self.n
        sources = make_source_motion(
            s.sources.motion,
            np.array(s.sources.positions, dtype=float),
            speed=s.sources.speed,
            drift_time=s.sources.drift_time,
            evade_radius=s.sources.evade_radius,
            margin=s.sources.margin,
            rng=stream(s.seed, _STREAM_SOURCES),
            size=ARENA_SIZE,
        )
        noise_seed = s.sensors.noise_seed if s.sensors.noise_seed is not None else s.seed
        noise_rng = stream(noise_seed, _STREAM_NOISE)
        policy_rng = stream(s.seed, _STREAM_POLICY)
        # Static sources and noiseless sensors read the same every tick: read once, and let the
        # tracker move only the sensors that change cell.
        static_sources = s.sources.motion == "static" or s.sources.speed == 0.0
        self._static_readings = (
            sensor_readings(
                self.sensors, sources.positions, self.amplitudes, self.decays, s.field.threshold
            )
            if static_sources and s.sensors.noise_std == 0.0
            else None
        )
        if self._static_readings is not None:
            self._static_readings.flags.writeable = False  # handed to every tick's observers
        self._tracker = PartitionTracker(
            self.sensors,
            self.cell_area,
            static_readings=self._static_readings,
            origin=(ARENA_SIZE / 2, ARENA_SIZE / 2),
        )
        dt = 1.0 / s.control.rate
        substeps = s.control.substeps
        n_ticks = s.n_ticks

        rows_t, rows_h1, rows_h2, rows_d, rows_w = [], [], [], [], []
        rows_pair, rows_contacts, rows_encroaching = [], [], []
        solve_ms, failures = [], 0
        bar = _progress(n_ticks, s.name) if progress else None
        interrupted = False
        started = time.perf_counter()
        tick = 0
        stop = _StopRequest()
        try:
            for tick in range(n_ticks + 1):
                final = tick == n_ticks
                state = self._tick(tick, sources, noise_rng, policy_rng, final)
                rows_t.append(state.time)
                rows_h1.append(state.h1)
                rows_h2.append(state.h2)
                rows_d.append(state.mean_centroid_distance)
                rows_w.append(state.partition.masses)
                rows_pair.append(state.min_pair_distance)
                rows_contacts.append(state.robot_contacts)
                rows_encroaching.append(
                    0 if state.targets is None else int(np.sum(state.targets.modes))
                )
                for observe in observers:
                    observe(state)
                if final:
                    break
                if stop.requested:
                    # Stop between ticks: the last row, the observers' last frame and the
                    # final positions all describe the same state.
                    interrupted = True
                    break
                assert state.targets is not None
                solve_ms.append(state.reference.solve_ms)
                failures += int(state.reference.failed)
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
                world.step(force, substeps)
                if not static_sources:
                    sources.step(dt, world.positions())
                    world.set_sources(sources.positions)
                if bar is not None:
                    bar.update(1)
        except KeyboardInterrupt:  # a second Ctrl-C, or no handler outside the main thread
            interrupted = True
        finally:
            stop.release()
            if bar is not None:
                bar.close()
        wall = time.perf_counter() - started
        if not rows_t:  # interrupted before the first measurement
            state = self._tick(0, sources, noise_rng, policy_rng, True)
            rows_t, rows_h1, rows_h2 = [state.time], [state.h1], [state.h2]
            rows_d, rows_w = [state.mean_centroid_distance], [state.partition.masses]
            rows_pair, rows_contacts = [state.min_pair_distance], [state.robot_contacts]
            rows_encroaching = [0]
        pair = np.array(rows_pair)
        return RunResult(
            scenario=s,
            times=np.array(rows_t),
            h1=np.array(rows_h1),
            h2=np.array(rows_h2),
            mean_centroid_distance=np.array(rows_d),
            workloads=np.array(rows_w).reshape(len(rows_t), n),
            positions_final=world.positions(),
            sources_final=sources.positions.copy(),
            wall_time_s=wall,
            interrupted=interrupted,
            n_sensors=len(self.sensors),
            warnings=world.warnings(),
            extra={
                "min_pair_distance": float(pair.min()),
                "robot_contacts": int(world.contact_count),
                "safety_solve_ms_mean": float(np.mean(solve_ms)) if solve_ms else 0.0,
                "safety_failures": failures,
            },
            series={
                "min_pair_distance": pair,
                "robot_contacts": np.array(rows_contacts),
                "encroaching": np.array(rows_encroaching),
            },
        )

    def _tick(
        self,
        tick: int,
        sources: SourceMotion,
        noise_rng: np.random.Generator,
        policy_rng: np.random.Generator,
        final: bool,
    ) -> TickState:
        s, world = self.scenario, self.world
        positions, velocities = world.positions(), world.velocities()
        if self._static_readings is not None:
            readings = self._static_readings
            part = self._tracker.update(positions)
        else:
            readings = sensor_readings(
                self.sensors,
                sources.positions,
                self.amplitudes,
                self.decays,
                s.field.threshold,
                s.sensors.noise_std,
                noise_rng,
            )
            part = self._tracker.update(positions, readings)
        temporary = np.zeros((0, 2), dtype=np.intp)
        cells: list[np.ndarray] | None = None
        targets: policy.Targets | None = None
        if final:
            reference = Reference(part.centroids, np.zeros_like(positions), False, 0.0)
        else:
            if s.policy.algorithm == "consensus":
                # Temporary links: robots whose Voronoi cells share a boundary this tick.
                diagram = bounded_voronoi(positions, ARENA_SIZE)
                temporary, cells = diagram.neighbours, diagram.cells
                adjacency = graph.adjacency(self.n, self.eternal_links, temporary)
                targets = policy.consensus_targets(
                    positions,
                    part.centroids,
                    part.masses,
                    adjacency,
                    policy_rng,
                    s.policy.encroach_gain,
                )
            elif s.policy.algorithm == "cvt-exact":
                # The baseline of the paper's [18]: exact cells and integrated centroids from the
                # known density; the sensors' partition above only measures H1 and H2.
                exact = exact_partition(
                    positions,
                    sources.positions,
                    self.amplitudes,
                    self.decays,
                    s.field.threshold,
                    ARENA_SIZE,
                )
                cells = exact.cells
                targets = policy.cvt_targets(exact.centroids)
            else:
                targets = policy.cvt_targets(part.centroids)
            reference = self.safety.filter(positions, velocities, targets.positions, targets.gains)
        return TickState(
            tick=tick,
            # tick / rate rather than the summed physics steps: exact, and the same on replay.
            time=tick / s.control.rate,
            positions=positions,
            velocities=velocities,
            sources=sources.positions.copy(),
            readings=readings,
            partition=part,
            targets=targets,
            reference=reference,
            temporary_links=temporary,
            cells=cells,
            h1=self._tracker.information_uncertainty(positions),
            h2=metrics.workload_imbalance(part.masses),
            mean_centroid_distance=metrics.mean_centroid_distance(positions, part.centroids),
            min_pair_distance=metrics.min_pair_distance(positions),
            robot_contacts=world.contact_count,
        )


class _StopRequest:
    """Turns the first Ctrl-C (SIGINT) into a request to stop at the end of the current tick.

    A second Ctrl-C raises KeyboardInterrupt at once, as usual. Signal handlers can only be
    installed from the main thread; elsewhere this does nothing and Ctrl-C raises as usual.
    """

    def __init__(self) -> None:
        self.requested = False
        self._previous: Any = None
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)

    def _handle(self, signum: int, frame: Any) -> None:
        self.requested = True
        signal.signal(signal.SIGINT, self._previous)

    def release(self) -> None:
        """Put the previous handler back."""
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None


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
        )
    raise ValueError(f"unknown safety mode {scenario.safety.mode!r}")  # pragma: no cover


def _progress(total: int, name: str) -> Any:
    from tqdm import tqdm

    # disable=None: a bar on a terminal, silence in logs and CI.
    return tqdm(total=total, desc=name, unit="tick", disable=None, leave=False)
