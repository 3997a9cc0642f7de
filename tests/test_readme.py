"""The README's Python examples run as written, and the README stays a guide."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)


def test_readme_is_a_guide_of_at_most_15_kb():
    assert README.stat().st_size <= 15 * 1024


@pytest.mark.parametrize("index", range(len(_python_blocks())))
def test_readme_example_runs(index, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)  # the examples name scenarios/ relative to the checkout
    exec(compile(_python_blocks()[index], f"README.md example {index}", "exec"), {})
    assert capsys.readouterr().out.strip()  # every example prints what it shows


def test_readme_set_up_commands_are_the_ci_commands():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    text = README.read_text(encoding="utf-8")
    for command in (
        "pip install . && masnet-mj run scenarios/paper-static-cvt.toml --out out/cvt",
        "pip install '.[test]' && pytest",
    ):
        assert f"```bash\n{command}\n```" in text
        assert f"\n{command}\n" in ci
