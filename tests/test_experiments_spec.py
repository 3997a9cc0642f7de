"""Seeds, grids and folder names of a sweep: every task gets its own, stable, safe name."""

from __future__ import annotations

from pathlib import Path

import pytest

from masnet_mj.exceptions import MasnetError
from masnet_mj.experiments.spec import (
    SweepSpec,
    grid_points,
    grid_slugs,
    label_scenarios,
    parse_grid,
    parse_seeds,
    split_values,
)


def test_seed_ranges_and_lists_expand_in_order():
    assert parse_seeds("0-3") == [0, 1, 2, 3]
    assert parse_seeds("0,3,5") == [0, 3, 5]
    assert parse_seeds("7, 0-1") == [7, 0, 1]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a", "--seeds: 'a' is not a seed or a range (expected e.g. 0-19 or 0,3,5)"),
        ("5-2", "--seeds: '5-2' is a reversed range"),
        ("0-3,2", "--seeds: seed 2 is given twice"),
        ("", "--seeds: '' is not a seed or a range (expected e.g. 0-19 or 0,3,5)"),
    ],
)
def test_bad_seeds_are_one_line(text, message):
    with pytest.raises(MasnetError) as err:
        parse_seeds(text)
    assert str(err.value) == message


def test_values_split_outside_brackets_only():
    assert split_values("[0.1, 0.2],[0.3, 0.4]") == ["[0.1, 0.2]", "[0.3, 0.4]"]
    assert split_values('"a,b",c') == ['"a,b"', "c"]


@pytest.mark.parametrize(
    ("item", "message"),
    [
        ("robots.count", "--grid robots.count: expected KEY=V1,V2,..."),
        ("seed=1,2", "--grid seed=1,2: seeds are swept with --seeds"),
        ("robots.count=1,,2", "--grid robots.count=1,,2: empty value"),
        ("robots.count=1,1", "--grid robots.count=1,1: a value is given twice"),
    ],
)
def test_bad_grid_items_are_one_line(item, message):
    with pytest.raises(MasnetError) as err:
        parse_grid([item])
    assert str(err.value) == message


def test_grid_points_are_the_product_last_key_fastest():
    grid = parse_grid(["a.x=1,2", "b.y=p,q"])
    assert grid_points(grid) == [
        (("a.x", "1"), ("b.y", "p")),
        (("a.x", "1"), ("b.y", "q")),
        (("a.x", "2"), ("b.y", "p")),
        (("a.x", "2"), ("b.y", "q")),
    ]


def test_slugs_are_base_pairs_sanitised_or_hashed():
    assert grid_slugs([()]) == ["base"]
    assert grid_slugs([(("a.x", "1"), ("b.y", "[1, 2]"))]) == ["a.x=1+b.y=_1__2_"]
    long = grid_slugs([(("sources.positions", "[" + ", ".join(["0.123"] * 30) + "]"),)])[0]
    assert long.startswith("h") and len(long) == 13
    assert long == grid_slugs([(("sources.positions", "[" + ", ".join(["0.123"] * 30) + "]"),)])[0]


def test_slugs_made_equal_by_sanitising_are_hashed_apart():
    slugs = grid_slugs([(("k", '"a b"'),), (("k", '"a_b"'),)])
    assert len(set(slugs)) == 2


def test_a_later_scenario_of_a_taken_name_gets_a_suffix(tmp_path: Path):
    files = [tmp_path / "a.toml", tmp_path / "b.toml", tmp_path / "c.toml"]
    assert label_scenarios([("s", files[0]), ("s", files[1]), ("s", files[2])]) == [
        ("s", str(files[0])),
        ("s-2", str(files[1])),
        ("s-3", str(files[2])),
    ]
    with pytest.raises(MasnetError) as err:
        label_scenarios([("s", files[0]), ("s", files[0])])
    assert str(err.value) == f"{files[0]}: the scenario is given twice"


def test_every_task_has_its_own_run_id():
    spec = SweepSpec(
        scenarios=(("one", "one.toml"), ("two", "two.toml")),
        seeds=(0, 12),
        grid=(("robots.count", ("4", "6")),),
        overrides=("policy.rate=5.0",),
    )
    tasks = spec.tasks()
    assert [t.run_id for t in tasks][:3] == [
        "one__robots.count=4__seed0000",
        "one__robots.count=4__seed0012",
        "one__robots.count=6__seed0000",
    ]
    assert len({t.run_id for t in tasks}) == 8
    assert tasks[2].overrides == ("policy.rate=5.0", "robots.count=6")


def test_seeds_are_bounded_before_any_list_is_built():
    from masnet_mj.experiments.spec import MAX_SEEDS

    assert len(parse_seeds(f"0-{MAX_SEEDS - 1}")) == MAX_SEEDS
    # 10**11 seeds would take terabytes as a list: this test would not finish if they were listed
    for text, count in ((f"0-{MAX_SEEDS}", MAX_SEEDS + 1), ("0-100000000000", 100000000001)):
        with pytest.raises(MasnetError) as caught:
            parse_seeds(text)
        assert str(caught.value) == f"--seeds: {count} seeds; a sweep takes at most {MAX_SEEDS}"
    with pytest.raises(MasnetError, match="seed 3 is given twice"):
        parse_seeds("0-5,3")


def _baseline_spec(grid: list[str], baseline: str = "paper-static-cvt") -> SweepSpec:
    from masnet_mj.experiments import build_spec

    return build_spec(["paper-static-consensus"], "0-2", grid=grid, baseline=baseline)


def test_a_grid_key_the_baseline_does_not_read_does_not_multiply_its_runs():
    spec = _baseline_spec(["policy.encroach_gain=0.5,0.8,1.0", "robots.count=4,6"])
    assert spec.baseline_ignores == ("policy.encroach_gain",)
    tasks = spec.tasks()
    compared = [t for t in tasks if t.scenario == "paper-static-consensus"]
    base = [t for t in tasks if t.scenario == "paper-static-cvt"]
    assert len(compared) == 3 * 2 * 3
    assert len(base) == 2 * 3  # once per robots.count and seed, not per encroach_gain
    assert [t.point for t in base[::3]] == [(("robots.count", "4"),), (("robots.count", "6"),)]
    assert all(not any("encroach_gain" in item for item in t.overrides) for t in base)
    assert base[0].run_id == "paper-static-cvt__robots.count=4__seed0000"


def test_a_baseline_of_keys_it_ignores_only_runs_once_per_seed():
    spec = _baseline_spec(["policy.encroach_gain=0.5,0.8", "policy.graph=ba,complete"])
    base = [t for t in spec.tasks() if t.scenario == "paper-static-cvt"]
    assert [t.run_id for t in base] == [f"paper-static-cvt__base__seed000{s}" for s in range(3)]


@pytest.mark.parametrize(
    "grid",
    [
        ["robots.count=4,6", "control.kp=6.0,8.0"],
        # the baseline's policy changes with the grid: every key may matter to it
        ["policy.algorithm=cvt,consensus", "policy.encroach_gain=0.5,0.8"],
    ],
)
def test_a_grid_whose_every_key_matters_to_the_baseline_runs_it_at_every_point(grid):
    spec = _baseline_spec(grid)
    assert spec.baseline_ignores == ()
    full = SweepSpec(spec.scenarios, spec.seeds, spec.grid, baseline=spec.baseline)
    assert spec.tasks() == full.tasks()
    assert len([t for t in spec.tasks() if t.scenario == "paper-static-cvt"]) == 4 * 3


def test_a_baseline_that_reads_every_key_ignores_none():
    # consensus reads every policy key: it is run at every grid point
    from masnet_mj.experiments import build_spec

    spec = build_spec(
        ["paper-static-cvt"], "0", grid=["policy.encroach_gain=0.5,0.8"],
        baseline="paper-static-consensus",
    )  # fmt: skip
    assert spec.baseline_ignores == ()
    assert len([t for t in spec.tasks() if t.scenario == "paper-static-consensus"]) == 2
