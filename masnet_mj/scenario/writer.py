"""A scenario written back as TOML: every key, resolved, so the file reproduces the run."""

from __future__ import annotations

import json
from typing import Any

from masnet_mj.scenario.config import SECTIONS, Scenario
from masnet_mj.scenario.values import public_fields


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)  # floats are finite (validated); repr round-trips exactly
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a TOML basic string
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")  # pragma: no cover - schema bug


def scenario_toml(scenario: Scenario, header: str = "") -> str:
    """Every key of ``scenario`` as TOML; keys whose value is None (meaning "fall back", such
    as ``sensors.noise_seed``) are written as comments.

    Args:
        scenario: A validated scenario.
        header: Comment lines to put first (without the ``#``).
    """
    lines = [f"# {line}" for line in header.splitlines()]
    tables: list[str] = []
    for fld in public_fields(Scenario):
        value = getattr(scenario, fld.name)
        if fld.name == "faults":
            for fault in value:
                tables.append("\n[[faults]]")
                tables.extend(
                    _line(f.name, getattr(fault, f.name)) for f in public_fields(type(fault))
                )
        elif fld.name in SECTIONS:
            tables.append(f"\n[{fld.name}]")
            for sub in public_fields(type(value)):
                tables.append(_line(sub.name, getattr(value, sub.name)))
        else:
            lines.append(_line(fld.name, value))
    return "\n".join(lines + tables) + "\n"


def _line(key: str, value: Any) -> str:
    if value is None:
        return f"# {key} = (not set: falls back to its default)"
    return f"{key} = {_value(value)}"


__all__ = ["scenario_toml"]
