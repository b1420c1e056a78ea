"""The examples of docs/extending.md run as written, and every doc a docstring names exists."""

from __future__ import annotations

import re

import pytest

from qpcoord.agents import factory
from qpcoord.updates import registry
from tests.conftest import ROOT

DOCS = ROOT / "docs"


def python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_the_extending_examples_run(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(registry, "REGISTRY", dict(registry.REGISTRY))
    monkeypatch.setattr(factory, "KINDS", factory.KINDS)
    blocks = python_blocks((DOCS / "extending.md").read_text())
    assert len(blocks) == 2
    namespace: dict[str, object] = {}
    for block in blocks:
        exec(compile(block, str(DOCS / "extending.md"), "exec"), namespace)


def test_every_doc_a_docstring_names_exists() -> None:
    named = set()
    for path in (ROOT / "qpcoord").rglob("*.py"):
        named |= set(re.findall(r"docs/([a-z_]+\.md)", path.read_text()))
    assert named, "no docstring names a doc"
    assert named <= {p.name for p in DOCS.glob("*.md")}, named
    assert not [p for p in (ROOT / "qpcoord").rglob("*.py") if "DESIGN.md" in p.read_text()]
