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


def time_panel(tmp_path: Path) -> dict[str, list]:
    """The time panel's components as the viewer reads them: component -> values."""
    path = tmp_path / "layout.rbl"
    recording.blueprint().save(recording.APPLICATION_ID, str(path))
    reader = RrdReader(path)
    components: dict[str, list] = {}
    for chunk in reader.stream(store=reader.blueprints()[0]):
        if chunk.entity_path == "/time_panel":
            batch = chunk.to_record_batch()
            for name in batch.schema.names:
                if name.startswith("TimePanelBlueprint:"):
                    components[name.split(":")[1]] = batch.column(name).to_pylist()
    return components


def test_time_panel_is_collapsed_on_sim_time(tmp_path: Path) -> None:
    components = time_panel(tmp_path)
    assert components["timeline"] == [["sim_time"]]
    assert components["state"][-1] in (["Collapsed"], [2], ["collapsed"])


def test_follow_sets_the_play_state_only_where_the_time_panel_takes_one(monkeypatch) -> None:
    import importlib

    # The package exports the function blueprint under the module's name.
    module = importlib.import_module("masnet_mj.recording.blueprint")

    class TimePanelWithPlayState:
        def __init__(self, *, state=None, timeline=None, play_state=None) -> None:
            self.options = {"state": state, "timeline": timeline, "play_state": play_state}

    class TimePanelWithout:
        def __init__(self, *, state=None, timeline=None) -> None:
            self.options = {"state": state, "timeline": timeline}

    monkeypatch.setattr(module.rrb, "TimePanel", TimePanelWithPlayState)
    assert module._time_panel(True).options["play_state"] == "following"
    assert module._time_panel(False).options["play_state"] is None
    monkeypatch.setattr(module.rrb, "TimePanel", TimePanelWithout)
    assert module._time_panel(True).options == {"state": "collapsed", "timeline": "sim_time"}
