"""Reading a scenario: a TOML file, ``--set`` overrides, and a raw dict, into a :class:`Scenario`.

The loader checks only what is TOML's business: the file can be read and parsed, every key is
known, every section is a table. The values are checked, and converted to the form the frozen
dataclasses hold (arrays to tuples, integers to floats where a number is meant), by the
dataclasses' constructors, the same code a Python caller goes through. The loader catches their
:class:`~masnet_mj.exceptions.ScenarioError` and re-raises it with where the value came from,
the file path or ``--set``, in place of the class name.
"""

from __future__ import annotations

import os
import tomllib
import typing
from pathlib import Path
from typing import Any

from masnet_mj.exceptions import ScenarioError
from masnet_mj.scenario.config import SECTIONS, Scenario
from masnet_mj.scenario.values import public_fields

#: Largest scenario file read [bytes].
MAX_FILE_BYTES = 2**20
#: Where each dotted key's value came from: ``"--set"`` or the file.
Origin = typing.Callable[[str], str]


def load_scenario(
    path: str | Path,
    overrides: typing.Sequence[str] = (),
    *,
    seed: int | None = None,
    duration: float | None = None,
) -> Scenario:
    """Read, override and validate a scenario file.

    Args:
        path: TOML file.
        overrides: ``"section.key=value"`` strings (the CLI's ``--set``); ``value`` is a TOML
            value (``0.5``, ``[0.1, 0.2]``, ``"cvt"``) or a bare word taken as a string.
        seed: Replaces the scenario's ``seed`` if given.
        duration: Replaces the scenario's ``duration`` [s] if given.

    Raises:
        ScenarioError: One line naming the file or ``--set``, the key and the reason.
    """
    if not isinstance(path, str | os.PathLike):
        # An int would be taken by open() as a file descriptor: 0 reads stdin, 1 closes stdout.
        raise TypeError(f"load_scenario: path must be a str or a path, got {type(path).__name__}")
    source = str(path)
    text = read_scenario_text(path)
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, "", f"malformed TOML: {exc}") from None
    except RecursionError:  # arrays or tables nested hundreds deep
        raise ScenarioError(source, "", "malformed TOML: nested too deeply") from None
    overridden: set[str] = set()
    for item in overrides:
        key, value = parse_override(item)
        _set_dotted(raw, key, value)
        overridden.add(key)
        if key in SECTIONS and isinstance(value, dict):
            overridden.update(f"{key}.{name}" for name in value)
    flags = {}  # the keys the --seed and --duration options set, by option
    for key, value in (("seed", seed), ("duration", duration)):
        if value is not None:
            raw[key] = value
            overridden.add(key)
            flags[key] = f"--{key}"
    try:
        return scenario_from_dict(raw, source=source, overridden=overridden)
    except ScenarioError as exc:
        if exc.source == "--set" and exc.key in flags and not exc.related:
            # The option's own value: named as the user typed it, not as a --set item.
            raise ScenarioError(flags[exc.key], "", exc.reason) from None
        raise


def read_scenario_text(path: str | Path) -> str:
    """The scenario file's text, at most :data:`MAX_FILE_BYTES` of UTF-8.

    Raises:
        ScenarioError: Missing, unreadable, too large (``/dev/zero`` is read no further than
            the bound) or not UTF-8.
    """
    source = str(path)
    try:
        with open(path, "rb") as handle:
            data = handle.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise ScenarioError(source, "", "file not found") from None
    except (OSError, ValueError) as exc:  # ValueError: a NUL byte in the path
        raise ScenarioError(source, "", f"cannot be read ({exc.__class__.__name__})") from None
    if len(data) > MAX_FILE_BYTES:
        raise ScenarioError(source, "", f"is larger than {MAX_FILE_BYTES // 2**20} MiB")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise ScenarioError(source, "", "cannot be read (UnicodeDecodeError)") from None


def parse_override(item: str) -> tuple[str, Any]:
    """Split ``"section.key=value"`` and parse the value as TOML (bare words are strings)."""
    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError("--set", item, "expected section.key=value")
    text = text.strip()
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except RecursionError:
        raise ScenarioError("--set", key, "nested too deeply") from None
    except tomllib.TOMLDecodeError:
        value = text
    return key, value


def _set_dotted(raw: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    if len(parts) == 1 and parts[0] in SECTIONS and isinstance(value, dict):
        # A whole table merges into the file's: --set 'policy={encroach_gain=0.5}' changes
        # one key and keeps the file's algorithm.
        for name, item in value.items():
            _set_dotted(raw, f"{parts[0]}.{name}", item)
        return
    if len(parts) == 1:
        _check_known("--set", "", parts[0], Scenario)
        raw[parts[0]] = value
        return
    if len(parts) != 2 or parts[0] not in SECTIONS:
        raise ScenarioError("--set", key, f"unknown key. Available sections: {', '.join(SECTIONS)}")
    section, name = parts
    _check_known("--set", section, name, SECTIONS[section])
    table = raw.setdefault(section, {})
    if not isinstance(table, dict):
        raise ScenarioError("--set", section, "is not a table in the scenario file")
    table[name] = value


def _check_known(source: str, section: str, name: str, cls: type) -> None:
    names = [f.name for f in public_fields(cls)]
    if name not in names:
        key = f"{section}.{name}" if section else name
        raise ScenarioError(source, key, f"unknown key. Available keys: {', '.join(names)}")


def scenario_from_dict(
    raw: dict[str, Any], *, source: str = "<dict>", overridden: set[str] | None = None
) -> Scenario:
    """Validate a raw TOML dict into a :class:`Scenario`.

    Args:
        raw: The parsed TOML document.
        source: Name used in error messages for keys not in ``overridden``; also the
            scenario's ``path``.
        overridden: Dotted keys whose values came from ``--set``.

    Raises:
        ScenarioError: ``source: key: reason``, or ``--set: key: reason`` for an overridden key.
    """
    overridden = overridden or set()

    def origin(key: str) -> str:
        # "sensors.grid[1]" came from wherever "sensors.grid" came from.
        return "--set" if key.partition("[")[0] in overridden else source

    top: dict[str, Any] = {"path": source}
    for name, value in raw.items():
        _check_known(source, "", name, Scenario)
        top[name] = _section(name, value, origin) if name in SECTIONS else value
    return _construct(Scenario, top, origin)


def _section(name: str, table: Any, origin: Origin) -> Any:
    if not isinstance(table, dict):
        raise ScenarioError(origin(name), name, "must be a table")
    cls = SECTIONS[name]
    for key in table:
        _check_known(origin(f"{name}.{key}"), name, key, cls)
    return _construct(cls, table, origin)


def _construct(cls: type, kwargs: dict[str, Any], origin: Origin) -> Any:
    """``cls(**kwargs)``, its errors naming where the offending value came from."""
    try:
        return cls(**kwargs)
    except ScenarioError as exc:
        # A cross-key check names the key to change; when only another key it read came from
        # --set, that one caused the error and is the one named.
        key = exc.key
        if origin(key) != "--set":
            key = next((k for k in exc.related if origin(k) == "--set"), key)
        raise ScenarioError(origin(key), key, exc.reason) from None
