"""Behaviour is unchanged: the shipped scenarios give the reference summaries, key for key.

The references in ``tests/data/reference`` are regenerated only on purpose
(``python tests/data/regenerate_reference.py``), when a change is meant to alter results.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "data"))
from regenerate_reference import REFERENCE, SCENARIOS, SEEDS, reference_summary


def _close(a: object, b: object) -> bool:
    """Equal, floats to 1e-12 relative: the runs are deterministic, this absorbs only libm."""
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-15)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b, strict=True))
    return a == b


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", SCENARIOS)
def test_summary_matches_reference(name: str, seed: int) -> None:
    expected = json.loads((REFERENCE / f"{name}-seed{seed}.json").read_text())
    actual = reference_summary(name, seed)
    # Keys added since the references were made are new figures, not changed ones.
    assert set(expected) <= set(actual)
    different = [k for k in expected if not _close(actual[k], expected[k])]
    assert not different, {k: (actual[k], expected[k]) for k in different}
