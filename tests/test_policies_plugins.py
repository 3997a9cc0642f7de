"""Policies from outside the package: ``"package.module:ClassName"`` and entry-point plug-ins.

The policy modules are files written to the test's directory, which is the current one, as a
user's ``my_policies.py`` sits beside their scenario.
"""

from __future__ import annotations

import csv
import importlib
import importlib.metadata
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from masnet_mj.cli import main
from masnet_mj.exceptions import PolicyError, ScenarioError
from masnet_mj.policies import ENTRY_POINT_GROUP, make_policy, policy_class
from masnet_mj.scenario import PolicyConfig, load_scenario

#: Where ``ToCorner`` sends every robot [m].
CORNER = (0.9, 0.9)
#: The robots' start: all below and left of the corner [m].
START = [[0.2, 0.2], [0.5, 0.3], [0.3, 0.6]]

MY_POLICIES = f'''
import numpy as np

from masnet_mj.policies import Decision, Observation, Policy, Targets

CORNER = {CORNER}


class ToCorner(Policy):
    """Every robot drives to one corner."""

    def decide(self, observation: Observation, rng: np.random.Generator) -> Decision:
        n = len(observation.positions)
        return Decision(
            Targets(
                positions=np.tile(CORNER, (n, 1)),
                gains=np.ones(n),
                modes=np.zeros(n, int),
                leaders=np.arange(n),
            )
        )


class Graphed(ToCorner):
    uses_graph = True


class Draft(Policy):
    """Not written yet: no decide."""


def helper():
    pass
'''

FAKE_PLUGIN = """
from my_policies import ToCorner as Halfway
"""

#: The modules the tests write; each test imports its own copy.
MODULES = ("my_policies", "broken_policies", "fake_plugin")
TINY = f'name = "tiny"\nduration = 0.2\n[sensors]\ngrid = [20, 20]\n[robots]\ncount = 3\npositions = {START}\n'


@pytest.fixture
def here(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """The test's directory, current, holding the policy modules and a tiny scenario."""
    (tmp_path / "my_policies.py").write_text(MY_POLICIES)
    (tmp_path / "broken_policies.py").write_text("1 / 0\n")
    (tmp_path / "my.toml").write_text(TINY)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", list(sys.path))  # the command line adds the directory
    importlib.invalidate_caches()
    yield tmp_path
    for name in MODULES:
        sys.modules.pop(name, None)


@pytest.fixture
def plugin(here: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An installed distribution, ``fake-plugin 0.1``, with a good and a broken entry point."""
    site = here / "site"
    info = site / "fake_plugin-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fake-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        f"[{ENTRY_POINT_GROUP}]\nhalfway = fake_plugin:Halfway\nbroken = fake_plugin:Halfwya\n"
    )
    (site / "fake_plugin.py").write_text(FAKE_PLUGIN)
    monkeypatch.syspath_prepend(str(here))  # fake_plugin imports my_policies
    monkeypatch.syspath_prepend(str(site))
    return site


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def _distance_to_corner(point: list[float]) -> float:
    return math.dist(point, CORNER)


def _went_to_the_corner(summary: dict) -> bool:
    """Every robot moved right, up and closer to the corner."""
    return all(
        end[0] > start[0]
        and end[1] > start[1]
        and _distance_to_corner(end) < _distance_to_corner(start) - 0.01
        for start, end in zip(START, summary["positions_final"], strict=True)
    )


def test_a_class_named_in_a_toml_file_runs_and_its_scenario_runs_again(here, capsys):
    (here / "corner.toml").write_text(TINY + '[policy]\nalgorithm = "my_policies:ToCorner"\n')
    code, _, err = _run(["run", "corner.toml", "--out", "out/first"], capsys)
    assert (code, err) == (0, "")
    first = json.loads((here / "out/first/summary.json").read_text())
    assert first["algorithm"] == "my_policies:ToCorner" and _went_to_the_corner(first)
    written = (here / "out/first/scenario.toml").read_text()
    assert 'algorithm = "my_policies:ToCorner"' in written
    code, _, _ = _run(["run", "out/first/scenario.toml", "--out", "out/again"], capsys)
    again = json.loads((here / "out/again/summary.json").read_text())
    assert code == 0 and again["positions_final"] == first["positions_final"]


def test_a_class_named_by_set_runs(here, capsys):
    code, stdout, _ = _run(
        ["run", "my.toml", "--set", "policy.algorithm=my_policies:ToCorner", "--out", "out/a"],
        capsys,
    )
    assert code == 0 and "(my_policies:ToCorner, 3 robots" in stdout
    summary = json.loads((here / "out/a/summary.json").read_text())
    assert summary["algorithm"] == "my_policies:ToCorner" and _went_to_the_corner(summary)


BAD = [
    ("my_policies:", "'my_policies:' is not of the form 'package.module:ClassName'"),
    (":ToCorner", "':ToCorner' is not of the form 'package.module:ClassName'"),
    (
        "my policies:ToCorner",
        "'my policies:ToCorner' is not of the form 'package.module:ClassName'",
    ),
    (
        "my_policiez:ToCorner",
        "cannot import module 'my_policiez' (ModuleNotFoundError: No module named 'my_policiez')",
    ),
    (
        "broken_policies:ToCorner",
        "cannot import module 'broken_policies' (ZeroDivisionError: division by zero)",
    ),
    (
        "my_policies:ToCornr",
        "module 'my_policies' has no attribute 'ToCornr'. Available: ToCorner, Graphed",
    ),
    (
        "broken_policies.x:A",
        "cannot import module 'broken_policies.x' (ZeroDivisionError: division by zero)",
    ),
    ("my_policies:helper", "'my_policies:helper' is a function, not a Policy subclass"),
    ("my_policies:CORNER", "'my_policies:CORNER' is a tuple, not a Policy subclass"),
    ("my_policies:np", "'my_policies:np' is a module, not a Policy subclass"),
    ("my_policies:Draft", "'my_policies:Draft' is abstract (it does not implement decide)"),
]


@pytest.mark.parametrize(("value", "reason"), BAD, ids=[v for v, _ in BAD])
def test_a_class_that_does_not_load_is_one_line_exit_2_nothing_written(here, capsys, value, reason):
    code, stdout, err = _run(
        ["run", "my.toml", "--set", f"policy.algorithm={value}", "--out", "out/bad"], capsys
    )
    assert (code, stdout) == (2, "")
    assert err == f"masnet-mj: --set: policy.algorithm: {reason}\n"
    assert not (here / "out").exists()


def test_the_file_that_names_a_missing_module_is_named(here):
    (here / "bad.toml").write_text('[policy]\nalgorithm = "my_policiez:ToCorner"\n')
    with pytest.raises(ScenarioError) as err:
        load_scenario("bad.toml")
    assert str(err.value) == (
        "bad.toml: policy.algorithm: cannot import module 'my_policiez' "
        "(ModuleNotFoundError: No module named 'my_policiez')"
    )


def test_a_long_value_is_cut_short_in_the_message(here):
    with pytest.raises(ScenarioError) as err:
        PolicyConfig(algorithm="x" * 300 + ":")
    assert str(err.value) == (
        f"PolicyConfig: policy.algorithm: {'x' * 40!r}... (301 characters) "
        "is not of the form 'package.module:ClassName'"
    )


@pytest.fixture
def importable(here: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The test's directory on sys.path, as a Python user's script directory is."""
    monkeypatch.syspath_prepend(str(here))
    return here


def test_python_finds_the_class_by_the_same_name(importable):
    scenario = load_scenario("my.toml", ["policy.algorithm=my_policies:ToCorner"])
    cls = policy_class("my_policies:ToCorner")
    assert cls.__module__ == "my_policies" and isinstance(make_policy(scenario), cls)
    with pytest.raises(PolicyError) as err:
        policy_class("my_policies:Nope")
    assert str(err.value).startswith("module 'my_policies' has no attribute 'Nope'")


def test_a_loaded_class_brings_its_traits_to_the_scenario_checks(importable):
    with pytest.raises(ScenarioError) as err:
        PolicyConfig(algorithm="my_policies:Graphed", ba_edges=4)
    assert str(err.value) == (
        "PolicyConfig: policy.ba_edges: must be at most 3 (the seed graph has 3 nodes)"
    )
    assert PolicyConfig(algorithm="my_policies:ToCorner", ba_edges=4).ba_edges == 4


def test_a_sweep_loads_the_class_in_its_workers(here, capsys):
    code, _, err = _run(
        [
            "sweep",
            "my.toml",
            "--seeds",
            "0-1",
            "--jobs",
            "2",
            "--set",
            "policy.algorithm=my_policies:ToCorner",
            "--out",
            "sweep",
        ],
        capsys,
    )
    assert (code, err) == (0, "")
    with open(here / "sweep/runs.csv", encoding="utf-8", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [(r["status"], r["algorithm"]) for r in rows] == [
        ("complete", "my_policies:ToCorner")
    ] * 2
    for row in rows:
        summary = json.loads((here / "sweep/runs" / row["run_id"] / "summary.json").read_text())
        assert _went_to_the_corner(summary)


def test_the_console_script_imports_from_the_current_directory(here):
    # A console script's sys.path holds its bin/ directory, not the current one: the command
    # adds it (python -m masnet_mj has it already).
    script = Path(sys.executable).with_name("masnet-mj")
    if not script.exists():
        pytest.skip("no masnet-mj console script beside this interpreter")
    result = subprocess.run(
        [script, "run", "my.toml", "--set", "policy.algorithm=my_policies:ToCorner", "--out", "o"],
        cwd=here,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert json.loads((here / "o/summary.json").read_text())["algorithm"] == (
        "my_policies:ToCorner"
    )


def test_an_entry_point_name_runs(plugin, here, capsys):
    code, _, err = _run(
        ["run", "my.toml", "--set", "policy.algorithm=halfway", "--out", "out/plugin"], capsys
    )
    assert (code, err) == (0, "")
    summary = json.loads((here / "out/plugin/summary.json").read_text())
    assert summary["algorithm"] == "halfway" and _went_to_the_corner(summary)
    assert policy_class("halfway").__name__ == "ToCorner"


def test_entry_point_names_are_listed_for_an_unknown_name(plugin):
    with pytest.raises(PolicyError) as err:
        policy_class("lloyd")
    assert str(err.value) == (
        "unknown value 'lloyd'. Available: cvt, consensus, cvt-exact, power-equitable, "
        "halfway, broken"
    )


def test_a_broken_entry_point_is_one_line_naming_it(plugin, here, capsys):
    code, _, err = _run(
        ["run", "my.toml", "--set", "policy.algorithm=broken", "--out", "out/broken"], capsys
    )
    assert code == 2 and not (here / "out").exists()
    assert err == (
        "masnet-mj: --set: policy.algorithm: entry point 'broken = fake_plugin:Halfwya' "
        "(fake-plugin 0.1): module 'fake_plugin' has no attribute 'Halfwya'. Available: Halfway\n"
    )


def test_a_built_in_name_reads_no_entry_points(monkeypatch, scenario_dir):
    def unread(**_: object) -> None:
        raise AssertionError("entry points read for a built-in policy")

    monkeypatch.setattr(importlib.metadata, "entry_points", unread)
    scenario = load_scenario(scenario_dir / "paper-static-cvt.toml", ["policy.algorithm=consensus"])
    assert make_policy(scenario).__class__.__name__ == "ConsensusPolicy"
