"""Per-value checks: one field's type, sign, range and choice, and its canonical form.

Every config dataclass declares its fields with :func:`meta` and calls :func:`check_fields` from
``__post_init__``. The field's type hint says what a value must be; the metadata adds the sign,
range and registry constraints. A value that passes is stored in its canonical form, the one a
TOML file produces, so Python and TOML users get equal objects:

- a list becomes a tuple (the dataclasses are frozen and hashable);
- an integer given for a number becomes a float (``rate=50`` is ``rate=50.0``);
- anything else of the wrong type is rejected: ``count="3"``, ``count=True``, ``count=1.5``.

A rejected value raises :class:`~masnet_mj.exceptions.ScenarioError` whose source is the class
being built (``"RobotConfig"``) and whose key is dotted (``"robots.count"``, ``"sensors.grid[1]"``).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import re
import types
import typing
from typing import Any, Literal, NoReturn, Union

from masnet_mj.exceptions import PolicyError, ScenarioError
from masnet_mj.scenario.algorithms import resolve_algorithm

#: Longest scenario name: it names a folder, and file systems allow 255 bytes.
MAX_NAME_LENGTH = 100
#: A name that is safe as one path component: no separator, no leading dot ("..", ".hidden").
PLAIN_NAME = re.compile(rf"[A-Za-z0-9_-][A-Za-z0-9._-]{{0,{MAX_NAME_LENGTH - 1}}}")


def meta(
    *,
    positive: bool = False,
    nonneg: bool = False,
    unit: bool = False,
    in_arena: bool = False,
    policy: bool = False,
    plain_name: bool = False,
    empty_ok: bool = False,
    doc: str = "",
) -> dict[str, Any]:
    """Field metadata read by :func:`check_fields`.

    Args:
        positive: Numbers (and each number of a list) must be > 0.
        nonneg: Numbers must be >= 0.
        unit: Numbers must be <= 1.
        in_arena: Each point (x, y) must lie in the arena [0, arena.size]^2; checked across
            sections, by :func:`~masnet_mj.scenario.checks.check_in_arena`, once the arena is known.
        policy: The string must name a registered policy, or one the policies' loader can
            register (``"package.module:ClassName"``, an installed plug-in's name):
            :func:`~masnet_mj.scenario.algorithms.resolve_algorithm`.
        plain_name: The string must be a plain file name (it names the output folder).
        empty_ok: A list may be empty (``faults``).
        doc: Meaning and unit, for readers of the schema.
    """
    return {
        "positive": positive,
        "nonneg": nonneg,
        "unit": unit,
        "in_arena": in_arena,
        "policy": policy,
        "plain_name": plain_name,
        "empty_ok": empty_ok,
        "doc": doc,
    }


def public_fields(cls: type) -> list[dataclasses.Field[Any]]:
    """The fields a scenario file may set (all but the ``internal`` ones)."""
    return [f for f in dataclasses.fields(cls) if not f.metadata.get("internal")]


def check_fields(obj: Any, section: str = "") -> None:
    """Check every public field of the dataclass ``obj``; store each in canonical form.

    Args:
        obj: A config dataclass instance, mid-``__post_init__`` (frozen is bypassed).
        section: Prefix of the dotted keys in messages (``"robots"``); empty for top level.

    Raises:
        ScenarioError: For the first field, in declaration order, that is invalid.
    """
    source = type(obj).__name__
    hints = typing.get_type_hints(type(obj))
    for fld in public_fields(type(obj)):
        key = f"{section}.{fld.name}" if section else fld.name
        value = coerce(getattr(obj, fld.name), hints[fld.name], fld.metadata, source, key)
        object.__setattr__(obj, fld.name, value)


def coerce(value: Any, tp: Any, meta: Any, source: str, key: str) -> Any:
    """``value`` checked against type hint ``tp`` and metadata ``meta``, in canonical form.

    Raises:
        ScenarioError: ``source: key: reason``.
    """
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        members = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None and len(members) < len(typing.get_args(tp)):
            return None
        return coerce(value, members[0], meta, source, key)
    if origin is tuple:
        return _coerce_tuple(value, tp, meta, source, key)
    if origin is Literal:
        return _coerce_choice(value, typing.get_args(tp), source, key)
    if tp is bool:
        if not isinstance(value, bool):
            _fail(source, key, f"must be a boolean, got {describe(value)}")
        return value
    if tp is float:
        return _coerce_float(value, meta, source, key)
    if tp is int:
        return _coerce_int(value, meta, source, key)
    if tp is str:
        return _coerce_str(value, meta, source, key)
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        if not isinstance(value, tp):
            _fail(source, key, f"must be a {tp.__name__}, got {describe(value)}")
        return value
    raise TypeError(f"unsupported scenario type {tp!r}")  # pragma: no cover - schema bug


def _fail(source: str, key: str, reason: str) -> NoReturn:
    raise ScenarioError(source, key, reason)


def _coerce_tuple(value: Any, tp: Any, meta: Any, source: str, key: str) -> tuple[Any, ...]:
    args = typing.get_args(tp)
    if not isinstance(value, list | tuple):
        _fail(source, key, f"must be {type_name(tp)}, got {describe(value)}")
    if len(args) == 2 and args[1] is Ellipsis:
        if not value and not meta.get("empty_ok"):
            _fail(source, key, "must not be empty")
        item_types = (args[0],) * len(value)
    else:
        if len(value) != len(args):
            _fail(source, key, f"must be {type_name(tp)}, got {len(value)} items")
        item_types = args
    result = tuple(
        coerce(v, a, meta, source, f"{key}[{i}]")
        for i, (v, a) in enumerate(zip(value, item_types, strict=True))
    )
    return result


def _coerce_choice(value: Any, choices: tuple[str, ...], source: str, key: str) -> str:
    if not isinstance(value, str):
        _fail(source, key, f"must be a string, got {describe(value)}")
    if value not in choices:
        _fail(source, key, f"unknown value {value!r}. Available: {', '.join(choices)}")
    return value


def _coerce_float(value: Any, meta: Any, source: str, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        _fail(source, key, f"must be a number, got {describe(value)}")
    try:
        number = float(value)
    except OverflowError:  # an integer beyond the largest float
        _fail(source, key, f"must be finite, got an integer of {len(str(value))} digits")
    if not math.isfinite(number):
        _fail(source, key, f"must be finite, got {number}")
    _check_sign(number, meta, source, key)
    return number


def _coerce_int(value: Any, meta: Any, source: str, key: str) -> int:
    # bool is an Integral in Python; a scenario never means True as 1.
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        _fail(source, key, f"must be an integer, got {describe(value)}")
    number = int(value)
    _check_sign(number, meta, source, key)
    return number


def _coerce_str(value: Any, meta: Any, source: str, key: str) -> str:
    if not isinstance(value, str):
        _fail(source, key, f"must be a string, got {describe(value)}")
    if meta.get("plain_name") and not PLAIN_NAME.fullmatch(value):
        _fail(
            source,
            key,
            f"must be a plain name (letters, digits, '-', '_', '.', not starting with a dot, "
            f"at most {MAX_NAME_LENGTH} characters), got {_shown(value)}",
        )
    if meta.get("policy"):
        # An unknown name fails in the words of any other choice; a "module:Class" that does
        # not load, with the loader's one-line reason.
        try:
            resolve_algorithm(value)
        except PolicyError as exc:
            _fail(source, key, str(exc))
    return value


def _shown(text: str, limit: int = 40) -> str:
    """``repr(text)``, cut short: a hostile value must not make a long message."""
    return repr(text) if len(text) <= limit else f"{text[:limit]!r}... ({len(text)} characters)"


def _check_sign(value: float, meta: Any, source: str, key: str) -> None:
    if meta.get("positive") and value <= 0:
        _fail(source, key, f"must be positive, got {value}")
    if meta.get("nonneg") and value < 0:
        _fail(source, key, f"must be non-negative, got {value}")
    if meta.get("unit") and value > 1:
        _fail(source, key, f"must be at most 1, got {value}")


def type_name(tp: Any) -> str:
    """How messages name the type hint ``tp``, in TOML's words (``"a list of 2 integer"``)."""
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        members = [a for a in typing.get_args(tp) if a is not type(None)]
        return type_name(members[0])
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {type_name(args[0])}"
        return f"a list of {len(args)} {type_name(args[0])}"
    if origin is Literal:
        return "string"
    return {float: "number", int: "integer", str: "string", bool: "boolean"}.get(tp, str(tp))


def describe(value: Any) -> str:
    """How messages name the type of ``value``, in TOML's words (``"a table"``)."""
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, numbers.Integral):
        return "an integer"
    if isinstance(value, numbers.Real):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list | tuple):
        return "a list"
    if isinstance(value, dict):
        return "a table"
    if value is None:
        return "None"
    return type(value).__name__
