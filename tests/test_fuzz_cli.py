"""Fuzz the command line with generated scenarios over every key (hypothesis).

Each example overrides a few keys with valid, edge, wrong-typed, non-finite, huge or hostile
values and runs ``masnet-mj run`` for a few ticks. It must end either with exit 0 (or 3, a
diverged run) and strictly valid files inside ``--out``, or with exit 2 and exactly one line on
stderr and nothing written; never a traceback, a hang, or a file outside ``--out``.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import signal
import types
import typing
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from masnet_mj.cli import main
from masnet_mj.output.run_folder import RESULT_FILES
from masnet_mj.scenario import SECTIONS, Scenario

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper-static-cvt.toml"
SECONDS_PER_EXAMPLE = 30


def _keys() -> list[tuple[str, typing.Any]]:
    """Every dotted key a scenario file may set, with its type hint."""
    keys = []
    for name, hint in typing.get_type_hints(Scenario).items():
        if name == "path" or name in SECTIONS:
            continue
        keys.append((name, hint))
    for section, cls in SECTIONS.items():
        hints = typing.get_type_hints(cls)
        for fld in dataclasses.fields(cls):
            keys.append((f"{section}.{fld.name}", hints[fld.name]))
    return keys


def _toml_float(x: float) -> str:
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(x)


EDGE_NUMBERS = st.sampled_from(
    ["0", "-1", "1", "0.5", "1e308", "-1e308", "1e-308", "inf", "-inf", "nan", "10", "100000"]
)
NUMBERS = st.one_of(
    EDGE_NUMBERS,
    st.floats(allow_nan=True, allow_infinity=True).map(_toml_float),
    st.integers(-(10**20), 10**20).map(str),
    st.floats(0.001, 2.0).map(repr),
)
HOSTILE = st.sampled_from(
    ['"../../escaped"', '"/abs/path"', '".."', '"."', '""', '"a\\u0000b"', '"' + "x" * 300 + '"']
)
WRONG = st.sampled_from(["true", '"text"', "[1, 2]", "{a = 1}", "[[0.1, 0.2]]", "[]", "1979-05-27"])
POINT = st.tuples(st.floats(-0.5, 1.5), st.floats(-0.5, 1.5)).map(lambda p: f"[{p[0]!r}, {p[1]!r}]")
POINTS = st.lists(POINT, min_size=0, max_size=6).map(lambda ps: "[" + ", ".join(ps) + "]")
NAMES = st.sampled_from(
    [
        "cvt",
        "consensus",
        "cvt-exact",
        "grid",
        "random",
        "static",
        "drift",
        "evasive",
        "ba",
        "complete",
        "none",
        "mink",
        "lloyd",
    ]
).map(json.dumps)
VALUE = st.one_of(NUMBERS, HOSTILE, WRONG, POINT, POINTS, NAMES)


def _plausible(hint: typing.Any) -> st.SearchStrategy[str]:
    """Values of the key's own type, mostly in a range that runs quickly."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        return _plausible(next(a for a in typing.get_args(hint) if a is not type(None)))
    if origin is typing.Literal:
        return st.sampled_from(typing.get_args(hint)).map(json.dumps)
    if origin is tuple:
        args = typing.get_args(hint)
        if args == (float, float):
            return POINT
        if args == (int, int):
            return st.tuples(st.integers(1, 60), st.integers(1, 60)).map(
                lambda g: f"[{g[0]}, {g[1]}]"
            )
        if len(args) == 2 and args[1] is Ellipsis:
            item = POINT if args[0] is not float else st.floats(0.01, 3.0).map(repr)
            return st.lists(item, min_size=1, max_size=5).map(lambda xs: "[" + ", ".join(xs) + "]")
        return POINTS
    if hint is float:
        return st.one_of(
            st.floats(0.001, 3.0).map(repr), st.sampled_from(["0", "0.1", "0.5", "1", "0.004", "2"])
        )
    if hint is int:
        return st.integers(0, 30).map(str)
    return st.sampled_from(["cvt", "consensus", "cvt-exact", "name-1", "x.y_z"]).map(json.dumps)


@st.composite
def overrides(draw: st.DrawFn) -> list[str]:
    keys = draw(st.lists(st.sampled_from(_keys()), min_size=1, max_size=3, unique=True))
    # Mostly values of the right type (so that many examples run), the rest anything at all.
    return [f"{key}={draw(st.one_of(*[_plausible(hint)] * 4, VALUE))}" for key, hint in keys]


#: Exit statuses seen, for a reader who wants to know how many examples ran a simulation.
OUTCOMES: dict[int, int] = {}


class _Hang(Exception):
    pass


def _alarm(signum: int, frame: object) -> None:
    raise _Hang


def _files(root: Path) -> set[Path]:
    return {p for p in root.rglob("*") if p.is_file()}


def _reject(constant: str) -> None:
    raise ValueError(f"non-strict JSON constant {constant}")


@settings(
    max_examples=800,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(sets=overrides())
def test_every_generated_scenario_ends_cleanly(tmp_path_factory, capsys, sets):
    work = tmp_path_factory.mktemp("fuzz")
    out = work / "out"
    args = ["run", str(SCENARIO), "--out", str(out), "--duration", "0.06"]
    for item in sets:
        args += ["--set", item]
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(SECONDS_PER_EXAMPLE)
    try:
        code = main(args)
    except _Hang:
        pytest.fail(f"hung: {sets}")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    _, stderr = capsys.readouterr()
    OUTCOMES[code] = OUTCOMES.get(code, 0) + 1
    assert code in (0, 2, 3), (sets, code, stderr)
    if code == 2:
        assert stderr.count("\n") == 1 and stderr.startswith("masnet-mj: "), (sets, stderr)
        assert _files(work) == set(), sets
        return
    assert stderr.count("\n") == (1 if code == 3 else 0), (sets, stderr)
    assert _files(work) == {out / name for name in RESULT_FILES}, sets
    summary = json.loads((out / "summary.json").read_text(), parse_constant=_reject)
    assert summary["status"] == ("complete" if code == 0 else "diverged")
    if code == 0:
        for key in ("h1_final", "h2_final", "h1_tail_mean", "h2_tail_mean", "sim_time_s"):
            assert isinstance(summary[key], float) and math.isfinite(summary[key]), (sets, key)
    rows = list(csv.reader((out / "metrics.csv").open()))
    assert len(rows) >= 2 and all(len(row) == len(rows[0]) for row in rows)


def test_the_fuzz_ran_simulations_as_well_as_rejections():
    # Runs after the fuzz (file order): a generator that only made bad input would test little.
    if not OUTCOMES:
        pytest.skip("the fuzz test did not run in this session")
    assert OUTCOMES.get(0, 0) >= 80 and OUTCOMES.get(2, 0) >= 300, OUTCOMES
