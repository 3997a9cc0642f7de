"""The Python API for notebooks: :func:`run` one scenario, :func:`sweep` many.

Example:
    >>> import masnet_mj
    >>> result = masnet_mj.run("paper-static-cvt", seed=3, duration=1.0)
    >>> result.summary()["h2_tail_mean"]  # doctest: +SKIP
    >>> rows = masnet_mj.sweep(["paper-static-cvt"], seeds="0-3", out="out/sweep")  # doctest: +SKIP
"""

from __future__ import annotations

import json
import os
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from masnet_mj.result import RunResult
from masnet_mj.scenario import (
    Scenario,
    load_scenario,
    parse_override,
    resolve_scenario,
    scenario_from_dict,
    scenario_toml,
)

#: What :func:`run` takes as overrides: ``"section.key=value"`` strings or ``{key: value}``.
Overrides = Sequence[str] | Mapping[str, Any] | None


def toml_value(value: Any) -> str:
    """A Python value as the TOML text of a ``--set`` value (``"cvt"``, ``0.5``, ``[1, 2]``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a TOML basic string
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):  # a whole table, merged as --set section={...} is
        return (
            "{"
            + ", ".join(f"{json.dumps(str(k))} = {toml_value(v)}" for k, v in value.items())
            + "}"
        )
    raise TypeError(f"cannot give {value!r} as a scenario value")


def _grid_value(value: Any) -> str:
    """A grid value's text: a bare word stays bare (``cvt``, not ``"cvt"``) for its folder name."""
    if isinstance(value, str) and value and value.replace("_", "a").replace("-", "a").isalnum():
        try:
            tomllib.loads(f"v = {value}")
        except tomllib.TOMLDecodeError:
            return value  # not TOML on its own, so --set reads it as this string
    return toml_value(value)


def _items(overrides: Overrides) -> list[str]:
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [f"{key}={toml_value(value)}" for key, value in overrides.items()]
    return list(overrides)


def _from_raw(
    raw: dict[str, Any], items: list[str], seed: int | None, duration: float | None, source: str
) -> Scenario:
    """``raw`` (a parsed scenario) with the overrides applied, validated."""
    raw = json.loads(json.dumps(raw))  # a deep copy: the caller's dict stays as it was
    overridden = set()
    for item in items:
        key, value = parse_override(item)
        section, _, name = key.rpartition(".")
        target = raw.setdefault(section, {}) if section else raw
        target[name] = value
        overridden.add(key)
    for key, value in (("seed", seed), ("duration", duration)):
        if value is not None:
            raw[key] = value
            overridden.add(key)
    return scenario_from_dict(raw, source=source, overridden=overridden)


def resolve(
    scenario: str | Path | Mapping[str, Any] | Scenario,
    *,
    seed: int | None = None,
    duration: float | None = None,
    overrides: Overrides = None,
) -> Scenario:
    """A validated scenario from a path, a shipped name, a dict or a :class:`Scenario`.

    Raises:
        ScenarioError: The scenario, or an override, is not valid.
    """
    items = _items(overrides)
    if isinstance(scenario, Scenario):
        if not items and seed is None and duration is None:
            return scenario
        # Its resolved TOML holds every key: overriding it is overriding the scenario.
        raw = tomllib.loads(scenario_toml(scenario))
        return _from_raw(raw, items, seed, duration, scenario.path)
    if isinstance(scenario, Mapping):
        return _from_raw(dict(scenario), items, seed, duration, "<dict>")
    if not isinstance(scenario, str | os.PathLike):
        raise TypeError(
            "scenario: expected a TOML file, a shipped scenario's name, a dict or a Scenario, "
            f"got {type(scenario).__name__}"
        )
    return load_scenario(resolve_scenario(scenario), items, seed=seed, duration=duration)


def run(
    scenario: str | Path | Mapping[str, Any] | Scenario,
    *,
    seed: int | None = None,
    duration: float | None = None,
    overrides: Overrides = None,
    observers: Iterable[Any] = (),
) -> RunResult:
    """Run one scenario headless and return its result (no files are written).

    Args:
        scenario: A TOML file, a shipped scenario's name, a dict (as the TOML would parse)
            or a :class:`Scenario`.
        seed: Replaces the scenario's seed.
        duration: Replaces its duration [s].
        overrides: ``["policy.algorithm=consensus"]``, ``{"policy.algorithm": "consensus"}``
            or a whole table, ``{"policy": {"algorithm": "consensus"}}`` (merged into the
            scenario's, as ``--set 'policy={algorithm="consensus"}'`` is).
        observers: Called with every tick's :class:`~masnet_mj.tick.TickState`.

    Raises:
        ScenarioError: The scenario, or an override, is not valid.
    """
    from masnet_mj.simulation import Simulation

    resolved = resolve(scenario, seed=seed, duration=duration, overrides=overrides)
    return Simulation(resolved).run(observers=list(observers))


def sweep(
    scenarios: str | Path | Sequence[str | Path],
    *,
    seeds: str | Sequence[int],
    out: str | Path,
    grid: Mapping[str, Sequence[Any]] | Sequence[str] = (),
    overrides: Overrides = None,
    duration: float | None = None,
    baseline: str | Path | None = None,
    jobs: int | None = None,
    backend: str = "local",
    ray_address: str | None = None,
    progress: bool = False,
    replace: bool = False,
) -> list[dict[str, Any]]:
    """Run a sweep, as ``masnet-mj sweep`` does, and return its ``runs.csv`` rows.

    Args:
        scenarios: One or more TOML files or shipped names.
        seeds: ``"0-19"``, ``"0,3,5"`` or a list of seeds.
        out: The sweep's folder (resumes what it holds).
        grid: ``{"robots.count": [6, 12]}`` or ``["robots.count=6,12"]``.
        overrides: Applied to every run, as in :func:`run`.
        duration: Replaces every scenario's duration [s].
        baseline: Also run this scenario; the paired ratios go to ``out/paired.csv``.
        jobs: Parallel runs (default: one per core).
        backend: ``"local"`` or ``"ray"``.
        ray_address: A Ray cluster's address (default: a local Ray instance).
        progress: Show a progress bar.
        replace: Replace earlier runs of other settings that ``out`` holds under the
            sweep's run ids (else :class:`MasnetError`, before anything is written).

    Returns:
        One dict per run, keyed by the columns of ``runs.csv`` (None for empty cells).
    """
    from masnet_mj.experiments import build_spec, run_sweep

    if isinstance(scenarios, str | Path):
        scenarios = [scenarios]
    if isinstance(grid, Mapping):
        grid = [f"{k}={','.join(_grid_value(v) for v in values)}" for k, values in grid.items()]
    spec = build_spec(scenarios, seeds, grid, _items(overrides), duration, baseline)
    outcome = run_sweep(
        spec,
        Path(out),
        jobs=jobs,
        backend=backend,
        ray_address=ray_address,
        progress=progress,
        replace=replace,
    )
    return outcome.rows
