"""Every Python example of the README and docs/ runs as the file a reader would save.

Each ```python block is written to a file and run with ``python FILE.py`` in a subprocess,
from the repository (the examples name ``scenarios/`` relative to it), as a reader would:
``exec`` in pytest would hide what only a script meets (multiprocessing's workers import the
script). A block whose first line is ``# not run`` says why it is not (it needs a file made
first).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _blocks() -> list[tuple[str, int, str]]:
    found = []
    for document in DOCUMENTS:
        blocks = re.findall(r"```python\n(.*?)```", document.read_text(encoding="utf-8"), re.S)
        found += [(document.name, k, block) for k, block in enumerate(blocks)]
    return found


BLOCKS = _blocks()


def test_the_documents_have_examples():
    assert {name for name, _, _ in BLOCKS} >= {"README.md", "sweeps.md"}


@pytest.mark.parametrize(
    ("document", "index", "code"), BLOCKS, ids=[f"{d}-{k}" for d, k, _ in BLOCKS]
)
def test_example_runs_as_a_saved_script(tmp_path, document, index, code):
    if code.startswith("# not run"):
        reason = code.splitlines()[0].removeprefix("# not run").strip(" :")
        assert reason, "a block that is not run says why"
        pytest.skip(reason)
    script = tmp_path / f"{Path(document).stem}_{index}.py"
    script.write_text(code, encoding="utf-8")
    done = subprocess.run(
        [sys.executable, str(script)], cwd=ROOT, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip(), "every example prints what it shows"
    assert "Traceback" not in done.stderr
