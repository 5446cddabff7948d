"""docs/library.md cited "LANGUAGE.md" and docs/runtime.md "ARCHITECTURE", neither of which is in
the project. Every document a doc names (`*.md`, or the bare ARCHITECTURE/LANGUAGE) must exist."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOCS = sorted((ROOT / "docs").glob("*.md"))


def _named(text: str) -> set[str]:
    names = set(re.findall(r"(?<![\w/.-])((?:[\w.-]+/)*[\w.-]+\.md)\b", text))
    names |= {m for m in re.findall(r"\b(ARCHITECTURE|LANGUAGE)\b", text)}
    return names


def test_every_cited_document_exists() -> None:
    missing = []
    for doc in DOCS:
        for name in _named(doc.read_text()):
            if name in ("ARCHITECTURE", "LANGUAGE"):
                missing.append(f"{doc.name}: {name}")
                continue
            if not any((base / name).exists() for base in (doc.parent, ROOT, ROOT / "docs")):
                missing.append(f"{doc.name}: {name}")
    assert not missing, missing
