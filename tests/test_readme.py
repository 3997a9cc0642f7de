"""The README stays a guide (its Python examples run as scripts: test_doc_examples.py)."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"


def test_readme_is_a_guide_of_at_most_15_kb():
    assert README.stat().st_size <= 15 * 1024


def test_readme_set_up_commands_are_the_ci_commands():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    text = README.read_text(encoding="utf-8")
    for command in (
        "pip install . && masnet-mj run scenarios/paper-static-cvt.toml --out out/cvt",
        "pip install '.[test]' && pytest",
    ):
        assert f"```bash\n{command}\n```" in text
        assert f"\n{command}\n" in ci
