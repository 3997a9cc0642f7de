"""TickState's __init__ is the dataclass's: every field, its defaults, frozen; cells deferred."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

from masnet_mj.tick import TickState
from masnet_mj.voronoi import DeferredCells


def polygon_area(points: np.ndarray) -> float:
    x, y = points[:, 0], points[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


class _QhullFails(list):
    """Cells whose building fails, as DeferredCells' do where qhull fails."""

    def __iter__(self):  # type: ignore[no-untyped-def]
        raise ValueError("QH6154 qhull precision error")


def _state(**changes: object) -> TickState:
    values: dict[str, object] = {
        f.name: f"value of {f.name}"
        for f in dataclasses.fields(TickState)
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
    }
    values["positions"] = np.array([[0.2, 0.2], [0.8, 0.8]])
    values["arena_size"] = 1.0
    values.update(changes)
    return TickState(**values)  # type: ignore[arg-type]


def test_init_is_the_dataclasses_own() -> None:
    # dataclass writes its __init__ with exec: no hand-written one to keep in step.
    assert TickState.__init__.__code__.co_filename == "<string>"
    parameters = list(inspect.signature(TickState.__init__).parameters)[1:]
    assert parameters == [f.name for f in dataclasses.fields(TickState)]


def test_every_field_is_set_and_the_state_stays_frozen() -> None:
    state = _state()
    for f in dataclasses.fields(TickState):
        assert f.name in vars(state)
    assert state.h1 == "value of h1"
    assert state.extra == {} and state.policy_cells is None and state.working is None
    assert _state().extra is not state.extra  # a fresh dict each, as default_factory gives
    with pytest.raises(dataclasses.FrozenInstanceError):
        state.h1 = 0.0  # type: ignore[misc]
    again = dataclasses.replace(state, h1=2.0, extra={"gas_remaining": 1.0})
    assert again.h1 == 2.0 and again.extra == {"gas_remaining": 1.0} and again.h2 == state.h2
    assert state.cells is None  # no cells handed on
    deferred = _state(policy_cells=DeferredCells(state.positions, 1.0))
    cells = deferred.cells  # built on first access (cached_property has the instance dict)
    assert cells is not None and len(cells) == 2
    # Two robots: each cell is its half of the square, split at x + y = 1.
    assert all(abs(polygon_area(c) - 0.5) < 1e-12 for c in cells)
    assert _state(policy_cells=_QhullFails()).cells is None  # no cells, no error


def test_deferred_cells_are_the_arenas_voronoi_cells_at_any_size() -> None:
    # The loop's cells where the policy has none (DeferredCells): up to 50 robots
    # bounded_voronoi's to the bit, above it cut from the arena by the plain diagram (equal
    # within rounding).
    from masnet_mj.voronoi import bounded_voronoi

    rng = np.random.default_rng(2)
    for n, size in ((12, 1.0), (80, 2.0)):
        positions = rng.uniform(0.01, 0.99 * size, (n, 2))
        deferred = DeferredCells(positions, size)
        cells = _state(positions=positions, arena_size=size, policy_cells=deferred).cells
        reference = bounded_voronoi(positions, size).cells
        assert cells is not None and len(cells) == n
        for got, expected in zip(cells, reference, strict=True):
            if n <= 50:
                np.testing.assert_array_equal(got, expected)
            else:
                assert len(got) == len(expected)
                distance = np.abs(got[:, None] - expected[None]).max(axis=2).min(axis=1)
                assert distance.max() < 1e-12 * size
    # Two robots at one point: qhull drops one from the plain diagram, so the mirror's cells.
    positions = rng.uniform(0.01, 0.99, (60, 2))
    positions[1] = positions[0]
    cells = _state(positions=positions, policy_cells=DeferredCells(positions, 1.0)).cells
    assert cells is not None
    for got, expected in zip(cells, bounded_voronoi(positions, 1.0).cells, strict=True):
        np.testing.assert_array_equal(got, expected)


def test_cells_read_the_runs_memo_and_equal_the_cells_without_it() -> None:
    from masnet_mj.voronoi_ridges import RidgeMemo

    positions = np.random.default_rng(3).uniform(0.02, 1.98, (80, 2))
    memo = RidgeMemo()
    kept = memo.ridges(positions, 6.0)  # the tracker's of this tick, for a larger disk
    handed: list[object] = []
    ask = memo.ridges

    def counted(points: np.ndarray, radius: float):
        handed.append(ask(points, radius))
        return handed[-1]

    memo.ridges = counted  # type: ignore[method-assign]
    through = _state(
        positions=positions, arena_size=2.0, policy_cells=DeferredCells(positions, 2.0, memo)
    ).cells
    plain = _state(positions=positions, policy_cells=DeferredCells(positions, 2.0)).cells
    assert through is not None and plain is not None and len(through) == 80
    for a, b in zip(through, plain, strict=True):
        np.testing.assert_array_equal(a, b)
    assert handed and all(r is kept for r in handed)  # no second qhull diagram


def test_observers_are_handed_read_only_views_and_the_run_is_unchanged(scenario_dir) -> None:
    from masnet_mj.scenario import load_scenario
    from masnet_mj.simulation import Simulation

    scenario = load_scenario(scenario_dir / "paper-static-consensus.toml", duration=0.4)
    seen: list[TickState] = []
    refused: list[str] = []

    def meddle(state: TickState) -> None:
        seen.append(state)
        for name, array in [
            ("positions", state.positions),
            ("readings", state.readings),
            ("masses", state.partition.masses),
            ("centroids", state.partition.centroids),
            ("targets", state.targets.positions),
            ("reference", state.reference.positions),
        ]:
            try:
                array[0] = 0.0
            except ValueError:
                refused.append(name)

    watched = Simulation(scenario).run(observers=[meddle]).summary()
    alone = Simulation(scenario).run().summary()
    assert len(refused) == 6 * len(seen) and len(seen) == 21
    for key in ("h1_final", "h2_final", "workloads_final", "positions_final"):
        assert watched[key] == alone[key], key
