"""What a sweep runs: its seeds, its grid, and the (scenario × grid point × seed) tasks.

A task is one run: a scenario file, the sweep's ``--set`` overrides, one value for each grid
key (applied as further ``--set`` overrides, after the sweep's), a seed and a duration. Its
``run_id`` names its folder, ``<scenario>__<grid slug>__seed<NNNN>``, and no two tasks of a
sweep share one.

A ``--baseline`` runs once per combination of the grid keys that affect it: a grid key its
policy does not read (``policy.encroach_gain`` under ``cvt``; :attr:`SweepSpec.baseline_ignores`)
is not applied to it, so its runs are not repeated for each of that key's values, and every
compared run at a grid point is paired with the baseline's run at the same values of the
other keys.
"""

from __future__ import annotations

import collections
import hashlib
import itertools
import re
from dataclasses import dataclass, field
from pathlib import Path

from masnet_mj.exceptions import MasnetError

#: Characters kept in a folder name; every other one becomes ``_``.
UNSAFE = re.compile(r"[^A-Za-z0-9._=+-]")
#: Longest grid slug kept as written; a longer one is replaced by a hash.
MAX_SLUG = 80
#: The most seeds a ``--seeds`` list may hold (a sweep of one scenario over 10 000 seeds is
#: already hours of runs; a typo such as ``0-100000000`` must not take gigabytes first).
MAX_SEEDS = 10_000
#: The slug of the one grid point of a sweep without ``--grid``.
BASE_SLUG = "base"

#: One grid point: ``(dotted key, TOML value text)`` for each grid key, in the order given.
GridPoint = tuple[tuple[str, str], ...]


def parse_seeds(text: str) -> list[int]:
    """``"0-19"``, ``"0,3,5"`` or a mix (``"0-4,10"``) as a list of seeds, in the order given.

    At most :data:`MAX_SEEDS` seeds, counted before any list is built (``0-100000000`` is
    refused at once, not after taking the memory of its list).

    Raises:
        MasnetError: ``--seeds: ...`` for a malformed item, a reversed range, a repeated seed
            or too many seeds.
    """
    ranges: list[tuple[int, int]] = []
    for item in text.split(","):
        item = item.strip()
        match = re.fullmatch(r"(\d{1,18})(?:-(\d{1,18}))?", item)
        if match is None:
            raise MasnetError(
                f"--seeds: {item!r} is not a seed or a range (expected e.g. 0-19 or 0,3,5)"
            )
        first = int(match.group(1))
        last = int(match.group(2)) if match.group(2) is not None else first
        if last < first:
            raise MasnetError(f"--seeds: {item!r} is a reversed range")
        ranges.append((first, last))
    count = sum(last - first + 1 for first, last in ranges)
    if count > MAX_SEEDS:
        raise MasnetError(f"--seeds: {count} seeds; a sweep takes at most {MAX_SEEDS}")
    seeds = [seed for first, last in ranges for seed in range(first, last + 1)]
    repeated = sorted(seed for seed, n in collections.Counter(seeds).items() if n > 1)
    if repeated:
        raise MasnetError(f"--seeds: seed {repeated[0]} is given twice")
    return seeds


def split_values(text: str) -> list[str]:
    """Split ``V1,V2,...`` at the commas outside brackets, braces and quotes.

    ``[0.1, 0.2],[0.3, 0.4]`` is two values: TOML arrays and inline tables keep their commas.
    """
    values: list[str] = []
    depth, quote, start = 0, "", 0
    for i, char in enumerate(text):
        if quote:
            quote = "" if char == quote else quote
        elif char in "\"'":
            quote = char
        elif char in "[{":
            depth += 1
        elif char in "]}":
            depth -= 1
        elif char == "," and depth == 0:
            values.append(text[start:i].strip())
            start = i + 1
    values.append(text[start:].strip())
    return values


def parse_grid(items: list[str]) -> list[tuple[str, list[str]]]:
    """``KEY=V1,V2,...`` items as ``(key, values)``, in the order given.

    Raises:
        MasnetError: ``--grid ITEM: ...`` for a missing ``=``, an empty value, a repeated
            key or value, or the key ``seed`` (that is ``--seeds``).
    """
    grid: list[tuple[str, list[str]]] = []
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise MasnetError(f"--grid {item}: expected KEY=V1,V2,...")
        if key == "seed":
            raise MasnetError(f"--grid {item}: seeds are swept with --seeds")
        if any(key == known for known, _ in grid):
            raise MasnetError(f"--grid {item}: the key {key} is given twice")
        values = split_values(text)
        if any(not v for v in values):
            raise MasnetError(f"--grid {item}: empty value")
        if len(set(values)) != len(values):
            raise MasnetError(f"--grid {item}: a value is given twice")
        grid.append((key, values))
    return grid


def grid_points(grid: list[tuple[str, list[str]]]) -> list[GridPoint]:
    """Every combination of the grid's values, the last key varying fastest."""
    keys = [key for key, _ in grid]
    return [
        tuple(zip(keys, combo, strict=True)) for combo in itertools.product(*(v for _, v in grid))
    ]


def safe_name(text: str) -> str:
    """``text`` with the characters a folder name should not hold replaced by ``_``."""
    return UNSAFE.sub("_", text)


def _hash(text: str) -> str:
    return "h" + hashlib.sha256(text.encode("utf-8")).hexdigest()[:12]


def grid_slugs(points: list[GridPoint]) -> list[str]:
    """Each grid point's slug: ``base``, ``key=value`` pairs joined by ``+``, or a hash.

    A hash (stable: of the point's text) replaces a slug over :data:`MAX_SLUG` characters and
    slugs that the replaced characters made equal, so no two points share a slug.
    """
    raw = ["+".join(f"{k}={v}" for k, v in point) for point in points]
    slugs = [safe_name(text) if text else BASE_SLUG for text in raw]
    slugs = [
        _hash(text) if len(slug) > MAX_SLUG else slug for slug, text in zip(slugs, raw, strict=True)
    ]
    return [
        _hash(text) if slugs.count(slug) > 1 else slug
        for slug, text in zip(slugs, raw, strict=True)
    ]


@dataclass(frozen=True)
class Task:
    """One run of a sweep.

    Attributes:
        run_id: Its folder's name under ``DIR/runs``.
        scenario: The scenario's label: its name, with ``-2``, ``-3`` for a later file of the
            same name.
        scenario_file: The scenario's TOML file.
        point: The grid point.
        seed: The seed.
        overrides: Every ``--set`` item: the sweep's, then the grid point's.
        duration: Replaces the scenario's duration [s], if given.
    """

    run_id: str
    scenario: str
    scenario_file: str
    point: GridPoint
    seed: int
    overrides: tuple[str, ...]
    duration: float | None = None

    def typed(self) -> list[str]:
        """The overrides as a command line would give them, for ``provenance``."""
        given = [f"--set {item}" for item in self.overrides]
        given.append(f"--seed {self.seed}")
        if self.duration is not None:
            given.append(f"--duration {self.duration}")
        return given


@dataclass(frozen=True)
class SweepSpec:
    """A whole sweep.

    Attributes:
        scenarios: ``(label, file)`` of each scenario, in the order given, the baseline last.
        seeds: The seeds.
        grid: ``(key, values)`` of each grid key.
        overrides: The ``--set`` items applied to every run.
        duration: Replaces every scenario's duration [s], if given.
        baseline: The label of the baseline scenario, if any.
        baseline_ignores: The grid keys that do not affect the baseline's runs (see
            :func:`ignored_keys`): not applied to them.
    """

    scenarios: tuple[tuple[str, str], ...]
    seeds: tuple[int, ...]
    grid: tuple[tuple[str, tuple[str, ...]], ...] = ()
    overrides: tuple[str, ...] = ()
    duration: float | None = None
    baseline: str | None = None
    baseline_ignores: tuple[str, ...] = ()
    grid_keys: tuple[str, ...] = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "grid_keys", tuple(key for key, _ in self.grid))

    def points(self, label: str) -> list[GridPoint]:
        """The grid points of the scenario ``label``, in order: every point, or for the
        baseline each combination of the keys that affect it once (its first appearance)."""
        points = grid_points([(k, list(v)) for k, v in self.grid])
        if label != self.baseline or not self.baseline_ignores:
            return points
        kept = [tuple((k, v) for k, v in p if k not in self.baseline_ignores) for p in points]
        return list(dict.fromkeys(kept))

    def tasks(self) -> list[Task]:
        """Every run, sorted by (scenario order, grid point order, seed order)."""
        tasks = []
        for label, path in self.scenarios:
            points = self.points(label)
            for point, slug in zip(points, grid_slugs(points), strict=True):
                grid_set = tuple(f"{k}={v}" for k, v in point)
                for seed in self.seeds:
                    tasks.append(
                        Task(
                            run_id=f"{label}__{slug}__seed{seed:04d}",
                            scenario=label,
                            scenario_file=path,
                            point=point,
                            seed=seed,
                            overrides=self.overrides + grid_set,
                            duration=self.duration,
                        )
                    )
        return tasks

    def document(self) -> dict[str, object]:
        """The spec as ``sweep.json`` holds it."""
        return {
            "scenarios": [{"label": label, "file": path} for label, path in self.scenarios],
            "seeds": list(self.seeds),
            "grid": {key: list(values) for key, values in self.grid},
            "overrides": list(self.overrides),
            "duration": self.duration,
            "baseline": self.baseline,
            "baseline_ignores": list(self.baseline_ignores),
        }


def ignored_keys(grid_keys: list[str], reads: frozenset[str] | None) -> tuple[str, ...]:
    """The grid keys a policy that reads the ``policy`` keys ``reads`` does not read.

    Only ``policy.KEY`` keys can be ignored, and none if ``policy.algorithm`` is itself a grid
    key (the baseline's policy would then change with the grid) or ``reads`` is None (a policy
    that does not say which keys it reads reads them all).
    """
    if reads is None or "policy.algorithm" in grid_keys:
        return ()
    return tuple(
        key
        for key in grid_keys
        if key.startswith("policy.") and key.removeprefix("policy.") not in reads
    )


def label_scenarios(named: list[tuple[str, Path]]) -> list[tuple[str, str]]:
    """``(label, file)`` for ``(name, file)`` pairs: a later file of a taken name gets ``-2``...

    Raises:
        MasnetError: If one file is given twice.
    """
    labels: list[tuple[str, str]] = []
    files: set[Path] = set()
    for name, path in named:
        resolved = path.resolve()
        if resolved in files:
            raise MasnetError(f"{path}: the scenario is given twice")
        files.add(resolved)
        taken = {label for label, _ in labels}
        label, n = safe_name(name), 1
        while label in taken:
            n += 1
            label = f"{safe_name(name)}-{n}"
        labels.append((label, str(path)))
    return labels
