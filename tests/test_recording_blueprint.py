"""The default layout: which views it holds, what they show and what they hide."""

from __future__ import annotations

from pathlib import Path

from rerun.chunk import RrdReader

from masnet_mj import recording
from masnet_mj.recording.blueprint import HIDDEN_LAYERS


def saved_blueprint(tmp_path: Path, **kwargs) -> dict[str, dict[str, list]]:
    """The blueprint as the viewer reads it: entity path -> component -> values."""
    path = tmp_path / "layout.rbl"
    recording.blueprint(**kwargs).save(recording.APPLICATION_ID, str(path))
    reader = RrdReader(path)
    rows: dict[str, dict[str, list]] = {}
    for chunk in reader.stream(store=reader.blueprints()[0]):
        batch = chunk.to_record_batch()
        entity = rows.setdefault(chunk.entity_path, {})
        for name in batch.schema.names:
            if name.startswith(("ViewBlueprint:", "EntityBehavior:")):
                entity.setdefault(name, []).extend(batch.column(name).to_pylist())
    return rows


def views(rows: dict[str, dict[str, list]]) -> dict[str, tuple[str, str]]:
    """Display name -> (view entity, origin) of every view."""
    return {
        c["ViewBlueprint:display_name"][-1][0]: (entity, c["ViewBlueprint:space_origin"][-1][0])
        for entity, c in rows.items()
        if "ViewBlueprint:display_name" in c
    }


def hidden_in(rows: dict[str, dict[str, list]], view: str) -> set[str]:
    """Entities hidden in the view at entity path view."""
    prefix = f"{view}/ViewContents/overrides"
    return {
        entity[len(prefix) : -len("/visualizers")]
        for entity, c in rows.items()
        if entity.startswith(prefix) and c.get("EntityBehavior:visible") == [[False]]
    }


def test_default_layout_shows_arena_log_metrics_and_workload_summary(tmp_path: Path) -> None:
    origins = {name: origin for name, (_, origin) in views(saved_blueprint(tmp_path)).items()}
    assert origins == {
        "arena": "/",
        "log10 H1, log10 H2, log10 workload CV": "/metrics/log10",
        "workloads: min / mean / max": "/metrics/workload_summary",
        "workloads per robot": "/metrics/workloads",
        "arena, all layers": "/",
        "H1 (linear)": "/metrics/h1",
        "H2 (linear)": "/metrics/h2",
        "workload CV (linear)": "/metrics/workload_cv",
        "mean distance to centroid": "/metrics/mean_centroid_distance",
        "robots encroaching": "/metrics/encroaching",
        "eternal links": "/network",
        "scenario": "/scenario",
        "events": "/events",
    }


def test_camera_view_is_added_with_frames(tmp_path: Path) -> None:
    _, origin = views(saved_blueprint(tmp_path, camera=True))["MuJoCo top-down"]
    assert origin == "/camera"


def test_arena_view_hides_sensors_trails_links_and_targets_only(tmp_path: Path) -> None:
    rows = saved_blueprint(tmp_path)
    arena, _ = views(rows)["arena"]
    assert hidden_in(rows, arena) == set(HIDDEN_LAYERS)
    assert not {"/arena/robots", "/arena/sources", "/arena/cells", "/arena/field"} & set(
        HIDDEN_LAYERS
    )


def test_all_layers_view_hides_nothing(tmp_path: Path) -> None:
    rows = saved_blueprint(tmp_path)
    every_layer, _ = views(rows)["arena, all layers"]
    assert hidden_in(rows, every_layer) == set()
