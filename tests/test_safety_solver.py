"""One interface in front of the safety solvers: the one choice among them, each solver's answer
for the same tick, and what a new run forgets."""

from __future__ import annotations

import numpy as np
import pytest
from safety_cases import SCENARIOS, mink_scenario, mink_world, tuned_layer

from masnet_mj.accelerators import GROUPED_SAFETY_ABOVE
from masnet_mj.safety import MinkSafety
from masnet_mj.safety.solver import SafetyProblem, SafetySolver, Solution, choose
from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation

SMALL, LARGE = GROUPED_SAFETY_ABOVE, GROUPED_SAFETY_ABOVE + 1


@pytest.mark.parametrize(
    ("requested", "n", "coupling", "coasting", "closed_form", "expected"),
    [
        # auto: by scene size, at the threshold of accelerators.py
        ("auto", SMALL, "joint", False, True, "closed-form"),
        ("auto", LARGE, "joint", False, True, "grouped"),
        ("auto", 2, "joint", False, False, "qp"),  # no closed form: only the whole-scene QP
        ("auto", LARGE, "joint", False, False, "qp"),
        # coasting robots: their step is given, which only the grouped QPs take
        ("auto", 3, "joint", True, True, "grouped"),
        ("qp", 3, "joint", True, True, "grouped"),
        ("qp", 3, "joint", True, False, "qp"),
        # asked for
        ("qp", LARGE, "joint", False, True, "qp"),
        ("closed-form", LARGE, "joint", False, True, "closed-form"),
        ("grouped", 2, "joint", False, True, "grouped"),
        ("grouped", 2, "joint", False, False, "qp"),
        # the split coupling is another answer: it wins over any request
        ("auto", 3, "split", False, True, "split"),
        ("qp", LARGE, "split", True, True, "split"),
    ],
)
def test_the_one_choice(requested, n, coupling, coasting, closed_form, expected) -> None:
    got = choose(
        requested, n_robots=n, coupling=coupling, coasting=coasting, closed_form=closed_form
    )
    assert got == expected


def test_an_unknown_solver_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown safety solver 'fast'"):
        choose("fast", n_robots=3, coupling="joint", coasting=False, closed_form=True)
    world = mink_world(mink_scenario([[0.3, 0.3], [0.6, 0.6]]))
    with pytest.raises(ValueError, match="unknown safety solver"):
        tuned_layer(world, solver="fast")
    layer = tuned_layer(world)
    with pytest.raises(ValueError, match="unknown safety solver"):
        layer.solver = "split"  # a coupling, not a request
    assert layer.solver == "auto"


def test_the_three_joint_solvers_give_one_answer_where_rows_bind() -> None:
    # Two robots head for each other (a row binds: the closed form refuses), a third is free.
    p = np.array([[0.40, 0.5], [0.46, 0.5], [0.85, 0.85]])
    targets = np.array([[0.46, 0.5], [0.40, 0.5], [0.86, 0.84]])
    layer = tuned_layer(mink_world(mink_scenario(p.tolist())), solver="qp")
    assert sorted(layer.solvers) == ["closed-form", "grouped", "qp", "split"]
    problem = SafetyProblem(p, targets, np.ones(3), np.zeros(3, dtype=bool))
    answers: dict[str, Solution] = {}
    for name in ("qp", "closed-form", "grouped", "split"):
        solver = layer.solvers[name]
        assert isinstance(solver, SafetySolver) and solver.name == name
        answers[name] = solver.solve(problem)
    for name in ("closed-form", "grouped"):
        np.testing.assert_allclose(answers[name].velocities, answers["qp"].velocities, atol=1e-9)
        assert answers[name].solved_qp  # the binding row took a QP
        assert not answers[name].held.any()
    # split: another answer, as safe and never faster towards the other robot
    closing = lambda v: v[0, 0] - v[1, 0]  # noqa: E731
    assert 0 < closing(answers["split"].velocities) <= closing(answers["qp"].velocities) + 1e-12
    np.testing.assert_allclose(answers["split"].velocities[2], answers["qp"].velocities[2])


def test_the_free_scene_takes_the_closed_form_without_a_qp() -> None:
    p = np.array([[0.2, 0.2], [0.8, 0.8]])
    layer = tuned_layer(mink_world(mink_scenario(p.tolist())))
    assert layer.solver_for_tick() == "closed-form"
    ref = layer.filter(p, np.zeros_like(p), p + 0.01, np.ones(2))
    assert (layer.fast_solves, layer.qp_solves) == (1, 0)
    layer.solver = "qp"
    assert np.allclose(
        layer.filter(p, np.zeros_like(p), p + 0.01, np.ones(2)).velocities, ref.velocities
    )
    assert (layer.fast_solves, layer.qp_solves) == (1, 1)


def test_a_second_run_of_a_grouped_layer_is_the_first() -> None:
    """reset() clears what the grouped solver remembers of earlier ticks (its groups and last
    steps): a second run on the same Simulation takes the same group QPs as the first."""
    scenario = load_scenario(
        SCENARIOS / "paper-static-consensus.toml",
        [f"robots.count={LARGE + 9}", "robots.start_box=[[0, 0], [0.45, 0.45]]"],
        duration=0.4,
    )
    sim = Simulation(scenario)
    layer = sim.safety
    assert isinstance(layer, MinkSafety) and layer.solver_for_tick() == "grouped"
    counts, summaries = [], []
    for _ in range(2):
        before = layer.group_solves
        summaries.append(sim.run().summary())
        counts.append(layer.group_solves - before)
    assert counts[0] == counts[1] > 0
    for summary in summaries:  # wall-clock figures differ from run to run
        del summary["wall_time_s"], summary["safety_solve_ms_mean"]
    assert summaries[0] == summaries[1]
