"""The package keeps its layers: import-linter's contracts (pyproject.toml) all hold."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: ``lint-imports``, run by this interpreter (its console script may live elsewhere on PATH).
LINT_IMPORTS = "from importlinter.cli import lint_imports_command; lint_imports_command()"


def test_every_import_linter_contract_is_kept():
    # From the checkout's root, where lint-imports reads pyproject.toml and finds masnet_mj.
    # --no-cache: a test leaves no .import_linter_cache behind, and never reads a stale one.
    result = subprocess.run(
        [sys.executable, "-c", LINT_IMPORTS, "--no-cache", "--no-logo"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, (
        "an import breaks the layers declared in pyproject.toml ([tool.importlinter]); "
        "lint-imports (pip install '.[test]') says:\n" + result.stdout + result.stderr
    )
