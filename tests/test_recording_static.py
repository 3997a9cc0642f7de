"""What a recording logs once: the styling table and the run's geometry."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rrd_helpers import Recording, record_small, small_scenario

from masnet_mj.recording.static import STYLES, static_entities


def component(archetype: rr.AsComponents, name: str) -> list:
    """The values of one component (``Archetype:field``) of an archetype, as Python lists."""
    (batch,) = [
        b for b in archetype.as_component_batches() if b.component_descriptor().component == name
    ]
    return batch.as_arrow_array().to_pylist()


@pytest.fixture(scope="module")
def info():
    from masnet_mj.simulation import Simulation

    return Simulation(small_scenario()).info


def test_no_component_is_both_static_and_temporal(tmp_path: Path) -> None:
    # A static component hides the temporal ones of the same name: a mode colour logged
    # static would freeze the robots' colours.
    record_small(tmp_path / "run.rrd", 20.0)
    rec = Recording(tmp_path / "run.rrd")
    for entity in rec.temporal:
        both = rec.columns(entity, static=True) & rec.columns(entity, static=False)
        assert both <= {"rerun.controls.RowId"}, (entity, both)


def test_every_field_of_the_styles_table_is_logged_with_run_values_filled_in(info) -> None:
    # Rerun drops a field it cannot convert with a warning only: check each one arrived.
    entities = static_entities(info, "text")
    for path, (_, fields) in STYLES.items():
        (archetype,) = entities[path]
        logged = {b.component_descriptor().component for b in archetype.as_component_batches()}
        assert {name.split(":")[1] for name in logged} == set(fields), path
    (robots,) = entities["arena/robots"]
    assert component(robots, "Points2D:radii") == [np.float32(info.hull_radius)]
    assert component(robots, "Points2D:labels")[-1] == f"robot_{info.n_robots - 1:02d}"


def test_arena_geometry_scales_with_arena_size(info) -> None:
    entities = static_entities(info, "text")
    (boundary,) = entities["arena/boundary"]
    (square,) = component(boundary, "LineStrips2D:strips")
    size = info.arena_size
    assert square == [[0.0, 0.0], [size, 0.0], [size, size], [0.0, size], [0.0, 0.0]]
    (transform,) = entities["arena"]
    assert component(transform, "Transform3D:translation") == [[0.0, size, 0.0]]
