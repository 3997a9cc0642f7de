"""The runnable examples run end to end, as the files a reader would save, on a small budget."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("gymnasium")

ROOT = Path(__file__).resolve().parent.parent


def test_imitating_cvt_trains_a_policy_and_evaluates_it_against_algorithms_1_and_2(tmp_path):
    environ = {**os.environ, "LEARNED_CVT_WEIGHTS": str(tmp_path / "weights.npz")}
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "imitate_cvt.py"), "--quick", "--out", "o"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=environ,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    lines = out.stdout.splitlines()
    # the fit explains part of CVT's steps: its error is below the steps' own size
    error, size = (float(w) for w in lines[0].replace("(", " ").split() if _number(w))
    assert error < size
    evaluated = {(line.split()[0], line.split()[1]) for line in lines[1:-1]}
    assert evaluated == {
        (scenario, policy)
        for scenario in ("paper-static-cvt", "swarm-100")
        for policy in ("cvt", "consensus", "learned_cvt")
    }
    assert (tmp_path / "o" / "learned_cvt.png").stat().st_size > 10_000
    assert (tmp_path / "weights.npz").exists()


def _number(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return "." in word
