"""The shipped scenarios, by name: a scenario argument is a file or one of these names."""

from __future__ import annotations

import tomllib
from pathlib import Path

from masnet_mj.exceptions import ScenarioError


def shipped_dir() -> Path | None:
    """The folder of the shipped scenarios: inside the wheel, or the checkout's ``scenarios/``."""
    package = Path(__file__).resolve().parent.parent
    for folder in (package / "_scenarios", package.parent / "scenarios"):
        if folder.is_dir():
            return folder
    return None


def shipped() -> dict[str, Path]:
    """Name (the file's stem) to file, sorted by name."""
    folder = shipped_dir()
    if folder is None:
        return {}
    return {path.stem: path for path in sorted(folder.glob("*.toml"))}


def description(path: Path) -> str:
    """A shipped scenario's ``description`` (empty if it has none or cannot be read)."""
    try:
        return str(tomllib.loads(path.read_text(encoding="utf-8")).get("description", ""))
    except (OSError, tomllib.TOMLDecodeError):
        return ""


def resolve_scenario(given: str | Path) -> Path:
    """The scenario file ``given`` names: a path, else a shipped scenario's name.

    Raises:
        ScenarioError: ``NAME: neither a file nor a shipped scenario. Available: ...``.
    """
    path = Path(given)
    try:
        if path.exists():
            return path
    except (OSError, ValueError):
        return path  # the loader reports it (a NUL byte, a name too long)
    names = shipped()
    if str(given) in names:
        return names[str(given)]
    if path.suffix or len(path.parts) > 1:  # meant as a file: the loader says it is missing
        return path
    raise ScenarioError(
        str(given), "", f"neither a file nor a shipped scenario. Available: {', '.join(names)}"
    )
