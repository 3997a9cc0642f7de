"""TickState's own __init__ is the dataclass's: every field, its defaults, still frozen."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

from masnet_mj.tick import TickState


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


def test_init_takes_every_field_in_order_with_its_default() -> None:
    parameters = list(inspect.signature(TickState.__init__).parameters.values())[1:]
    fields = dataclasses.fields(TickState)
    assert [p.name for p in parameters] == [f.name for f in fields]
    for p, f in zip(parameters, fields, strict=True):
        if f.default is not dataclasses.MISSING:
            assert p.default is f.default
        elif f.default_factory is not dataclasses.MISSING:
            assert p.default is None  # extra: None stands for the factory's {}
        else:
            assert p.default is inspect.Parameter.empty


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
    assert len(state.cells or []) == 2  # cached_property still has the instance dict
