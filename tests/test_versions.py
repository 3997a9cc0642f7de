"""The versions in use, the tested ranges, and what happens outside them."""

from __future__ import annotations

import json
import tomllib
from importlib import metadata
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.version import Version

from masnet_mj import versions
from masnet_mj.cli import main

PYPROJECT = Path(__file__).resolve().parent.parent / "pyproject.toml"

#: Libraries whose minor releases have changed the API masnet-mj uses: an upper bound each.
BREAK_BETWEEN_MINORS = ("rerun-sdk", "mujoco", "mink", "daqp", "piqp")


def declared() -> dict[str, Requirement]:
    """The runtime requirements as pyproject.toml states them, by name."""
    project = tomllib.loads(PYPROJECT.read_text())["project"]
    return {r.name: r for r in map(Requirement, project["dependencies"])}


def test_every_runtime_dependency_has_a_lower_bound():
    for name, requirement in declared().items():
        assert any(s.operator in (">=", "==", "~=") for s in requirement.specifier), name


def test_libraries_that_break_between_minor_releases_have_an_upper_bound():
    for name in BREAK_BETWEEN_MINORS:
        assert any(s.operator == "<" for s in declared()[name].specifier), name


def test_the_dev_tools_are_pinned_exactly():
    test_extra = tomllib.loads(PYPROJECT.read_text())["project"]["optional-dependencies"]["test"]
    tools = {r.name: r for r in map(Requirement, test_extra)}
    for name in ("pytest", "hypothesis", "ruff", "mypy"):
        assert [s.operator for s in tools[name].specifier] == ["=="], name


def test_the_installed_package_declares_the_ranges_of_pyproject():
    # The check reads the installed metadata: a stale install would check stale ranges.
    for name, requirement in declared().items():
        assert versions.supported(name) == requirement.specifier, name


def test_the_installed_libraries_lie_in_their_ranges():
    for name, requirement in declared().items():
        assert requirement.specifier.contains(Version(metadata.version(name))), name


def test_version_lists_the_package_and_the_libraries_in_use(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"masnet-mj {metadata.version('masnet-mj')}"
    listed = dict(line.split() for line in lines[1:])
    for name in ("mujoco", "mink", "rerun-sdk", "numpy"):
        assert listed[name] == metadata.version(name)


def test_a_missing_library_is_named_not_installed(monkeypatch):
    monkeypatch.setattr(versions, "installed", lambda name: None)
    assert "  mink not installed" in versions.version_text().splitlines()


def test_the_summary_names_the_libraries_in_use(tmp_path: Path):
    assert main(["run", "paper-static-cvt", "--duration", "0.1", "--out", str(tmp_path)]) == 0
    libraries = json.loads((tmp_path / "summary.json").read_text())["provenance"]["libraries"]
    assert libraries == {name: metadata.version(name) for name in versions.REPORTED}


def _with_rerun(monkeypatch, version: str | None) -> None:
    real = versions.installed
    monkeypatch.setattr(
        versions, "installed", lambda name: version if name == "rerun-sdk" else real(name)
    )


@pytest.mark.parametrize("version", ["0.44.0", "0.48.0", "1.0.0", "not-a-version"])
def test_rrd_with_an_unsupported_rerun_is_one_line_and_writes_nothing(
    tmp_path: Path, capsys, monkeypatch, version
):
    _with_rerun(monkeypatch, version)
    rrd, out = tmp_path / "x.rrd", tmp_path / "out"
    argv = ["run", "paper-static-cvt", "--duration", "0.1", "--rrd", str(rrd), "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    spec = versions.supported("rerun-sdk")
    assert err == (
        f"masnet-mj: --rrd: rerun-sdk {version} is installed; masnet-mj supports rerun-sdk "
        f"{spec} (the versions it is tested with): pip install 'rerun-sdk{spec}'\n"
    )
    assert list(tmp_path.iterdir()) == []


def test_spawn_without_rerun_says_it_is_not_installed(tmp_path: Path, capsys, monkeypatch):
    _with_rerun(monkeypatch, None)
    assert main(["run", "paper-static-cvt", "--spawn", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("masnet-mj: --spawn: needs rerun-sdk") and "not installed" in err
    assert err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", [["view"], ["video", "--out", "v.mp4"]])
def test_view_and_video_check_the_rerun_version(tmp_path: Path, capsys, monkeypatch, command):
    rrd = tmp_path / "x.rrd"
    rrd.write_bytes(b"")
    _with_rerun(monkeypatch, "0.30.0")
    monkeypatch.chdir(tmp_path)
    argv = [command[0], str(rrd), *command[1:]]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"masnet-mj: masnet-mj {command[0]}: rerun-sdk 0.30.0 is installed;")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.rrd"]


def pinned(lock: str) -> dict[str, Version]:
    """The exact versions of a requirements file generated by uv: name -> version."""
    pins = {}
    for line in (PYPROJECT.parent / "requirements" / lock).read_text().splitlines():
        if line and not line.startswith((" ", "#")):
            requirement = Requirement(line)
            (spec,) = requirement.specifier
            assert spec.operator == "==", line
            pins[requirement.name] = Version(spec.version)
    return pins


@pytest.mark.parametrize("lock", ["lock.txt", "lowest.txt"])
def test_the_lock_files_lie_within_the_ranges(lock):
    pins = pinned(lock)
    for name, requirement in declared().items():
        assert requirement.specifier.contains(pins[name]), (lock, name)


def test_the_lowest_set_is_the_lower_bounds():
    pins = pinned("lowest.txt")
    for name, requirement in declared().items():
        (lower,) = [s for s in requirement.specifier if s.operator == ">="]
        # uv's lowest resolution takes the lowest release at or above the bound.
        assert pins[name] >= Version(lower.version), name
        # ... and no later minor release: else the bound claims a release that is not tested.
        bound = Version(lower.version).release[:2]
        assert pins[name].release[: len(bound)] == bound, name
