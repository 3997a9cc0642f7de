"""The step API (reset, step, done, result) is run() taken apart, and runs share no state:
threads give the sequential results, every run keeps its own MuJoCo messages."""

from __future__ import annotations

import dataclasses
import threading
from pathlib import Path

import numpy as np
import pytest

from masnet_mj.exceptions import SimulationError
from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
WALL_CLOCK = ("wall_time_s", "safety_solve_ms_mean")
#: A run that blows up in a few ticks: the robots leave the arena.
UNSTABLE = ["control.kp=1e6", "control.force_limit=1e6", "safety.mode=none"]
#: Forces MuJoCo refuses (it warns and zeroes them) at every physics step of the run.
BAD_CONTROL = ["control.kp=1e12", "control.force_limit=1e12", "safety.mode=none"]


def _scenario(name: str, overrides: list[str] | None = None, duration: float = 2.0):
    return load_scenario(SCENARIOS / f"{name}.toml", overrides or [], duration=duration)


def _same(a, b) -> None:
    """Two results equal in everything but the wall clock."""
    sa, sb = a.summary(), b.summary()
    for key in WALL_CLOCK:
        sa.pop(key, None), sb.pop(key, None)
    assert sa == sb
    np.testing.assert_array_equal(a.h1, b.h1)
    np.testing.assert_array_equal(a.h2, b.h2)
    np.testing.assert_array_equal(a.workloads, b.workloads)
    np.testing.assert_array_equal(a.positions_final, b.positions_final)


def _stepped(sim: Simulation, seed: int | None = None) -> tuple[list, object]:
    states = [sim.reset(seed)]
    while not sim.done:
        states.append(sim.step())
    return states, sim.result()


@pytest.mark.parametrize(
    "name", ["paper-static-consensus", "paper-dynamic-consensus", "neutralize-corner"]
)
def test_reset_then_step_until_done_is_run(name):
    sim = Simulation(_scenario(name))
    seen: list = []
    ran = sim.run(observers=[seen.append])
    states, stepped = _stepped(sim)
    _same(ran, stepped)
    assert [s.tick for s in states] == [s.tick for s in seen] == list(range(len(seen)))
    for a, b in zip(states, seen, strict=True):
        np.testing.assert_array_equal(a.positions, b.positions)
        np.testing.assert_array_equal(a.targets.positions, b.targets.positions)


def test_tick_zero_is_measured_not_acted_on():
    sim = Simulation(_scenario("paper-static-cvt"))
    first = sim.reset()
    assert first.tick == 0 and not sim.done
    np.testing.assert_array_equal(first.positions, sim.start)
    second = sim.step()
    assert second.tick == 1 and second.time == pytest.approx(1 / sim.scenario.control.rate)
    assert not np.array_equal(second.positions, first.positions)  # the robots moved


def test_a_run_that_diverges_is_done_early():
    sim = Simulation(_scenario("paper-static-cvt", UNSTABLE, duration=3.0))
    states, result = _stepped(sim)
    assert result.status == "diverged" and states[-1].tick < sim.scenario.n_ticks
    _same(result, Simulation(sim.scenario).run())


def test_reset_with_a_seed_runs_the_scenario_of_that_seed():
    scenario = _scenario("paper-static-consensus")
    sim = Simulation(scenario)
    _, reseeded = _stepped(sim, seed=5)
    assert sim.scenario.seed == 5
    _same(reseeded, Simulation(dataclasses.replace(scenario, seed=5)).run())
    # ... and the seed stays for the runs after
    _same(Simulation(sim.scenario).run(), sim.run())


def test_result_midway_is_the_run_so_far_and_ends_it():
    sim = Simulation(_scenario("paper-static-cvt"))
    sim.reset()
    for _ in range(9):
        sim.step()
    result = sim.result()
    assert len(result.h1) == 10 and result.status == "complete"
    with pytest.raises(SimulationError, match=r"^step\(\): the run has ended"):
        sim.step()


def test_the_step_api_used_out_of_order_says_what_to_do():
    sim = Simulation(_scenario("paper-static-cvt", duration=0.04))
    with pytest.raises(SimulationError) as error:
        sim.step()
    assert str(error.value) == "step(): no run yet; call reset() first"
    with pytest.raises(SimulationError, match=r"^result\(\): no run yet"):
        sim.result()
    sim.reset()
    sim.step(), sim.step()
    assert sim.done
    with pytest.raises(SimulationError) as error:
        sim.step()
    assert str(error.value) == "step(): the run is done (see done); call reset()"


def test_simulations_in_two_threads_give_the_sequential_results():
    scenarios = [_scenario("paper-static-consensus"), _scenario("paper-dynamic-consensus")]
    sequential = [Simulation(s).run() for s in scenarios]
    sims = [Simulation(s) for s in scenarios]
    results: list = [None, None]
    start = threading.Barrier(2)

    def run(i: int) -> None:
        start.wait()
        results[i] = sims[i].run()

    threads = [threading.Thread(target=run, args=(i,)) for i in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    for threaded, alone in zip(results, sequential, strict=True):
        _same(threaded, alone)


def test_every_run_keeps_its_own_mujoco_messages():
    # More runs in one process than one run may keep messages: none may lose its own.
    scenario = _scenario("paper-static-cvt", BAD_CONTROL, duration=0.2)
    messages = [Simulation(scenario).run().extra["mujoco_messages"] for _ in range(25)]
    assert messages[0] and all("Nan, Inf or huge value in CTRL" in m for m in messages[0])
    assert all(m == messages[0] for m in messages)


def test_a_sound_run_has_no_mujoco_messages_after_an_unstable_one():
    Simulation(_scenario("paper-static-cvt", BAD_CONTROL, duration=0.2)).run()
    assert Simulation(_scenario("paper-static-cvt")).run().extra["mujoco_messages"] == []


def test_messages_of_a_run_in_another_thread_stay_there():
    noisy = _scenario("paper-static-cvt", BAD_CONTROL, duration=0.5)
    quiet = _scenario("paper-static-cvt", duration=0.5)
    results: dict[str, object] = {}
    start = threading.Barrier(2)

    def run(name: str, scenario) -> None:
        start.wait()
        results[name] = Simulation(scenario).run()

    threads = [
        threading.Thread(target=run, args=item) for item in (("noisy", noisy), ("quiet", quiet))
    ]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert results["noisy"].extra["mujoco_messages"]
    assert results["quiet"].extra["mujoco_messages"] == []
