"""lark's internals are read in one module (shaderkit/frontend/lark_adapter.py), against the
versions pinned in pyproject.toml. On this lark they must be what the adapter reads (this test
fails loudly when they are not); where they differ, the parser takes lark's public pipeline and
gives the same syntax trees and errors."""

from __future__ import annotations

import ast
import re
import tomllib
from pathlib import Path

from shaderkit.diagnostics import ShaderkitError
from shaderkit.frontend import lark_adapter, parser

ROOT = Path(__file__).resolve().parent.parent
EFFECT = ROOT / "bench" / "effects" / "lit_parallax150.py"
# What modules other than the adapter may import from lark: its documented public API.
PUBLIC = {"lark": {"Lark", "Token", "Tree", "Transformer"},
          "lark.exceptions": {"UnexpectedCharacters", "UnexpectedEOF", "UnexpectedInput", "UnexpectedToken"},
          "lark.indenter": {"DedentError", "PythonIndenter"}}


def test_this_lark_is_one_whose_internals_the_adapter_reads() -> None:
    assert lark_adapter.internals_differ() == []
    assert parser._grammar() is not None and parser._fast() is not None


def test_the_pin_in_pyproject_is_the_adapters_range() -> None:
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    (lark,) = [d for d in deps if re.match(r"lark\b", d)]
    (low, high), = [tuple(tuple(int(x) for x in v.split(".")) for v in m)
                    for m in re.findall(r"lark>=([\d.]+),<([\d.]+)", lark)]
    assert (low[:2], high[:2]) == lark_adapter.SUPPORTED
    assert lark_adapter.version_supported()
    assert not lark_adapter.version_supported("1.4.0") and not lark_adapter.version_supported("0.12.0")


def test_the_analysis_reads_the_grammar_whole() -> None:
    table = lark_adapter.analyse(parser.GRAMMAR_PATH)
    cached = parser._grammar()
    assert table.terminals == cached.terminals and table.ignore == cached.ignore
    assert sorted(map(repr, table.rules)) == sorted(map(repr, cached.rules))
    assert len(table.states) == len(cached.states) > 400


def _lark_imports(path: Path) -> list[tuple[str, str]]:
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "lark":
            out += [(node.module, a.name) for a in node.names]
        elif isinstance(node, ast.Import):
            out += [(a.name, "") for a in node.names if a.name.split(".")[0] == "lark"]
    return out


def test_only_the_adapter_reads_larks_internals() -> None:
    seen = []
    for path in sorted((ROOT / "shaderkit").rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        if path.name == "lark_adapter.py":
            continue
        for module, name in _lark_imports(path):
            assert name in PUBLIC.get(module, set()), f"{path.relative_to(ROOT)}: from {module} import {name}"
            seen.append(name)
        for internal in ("lexer_conf", "parse_table", "ChildFilter", "ExpandSingleChild", "paren_level",
                         "indent_level", "str.__new__", ".parser.parser"):
            assert internal not in text, f"{path.relative_to(ROOT)} reads lark's {internal}"
    assert "Lark" in seen and "Token" in seen


def _refuse(grammar: Path):
    raise lark_adapter.LarkMismatch("a lark with other internals")


def _fresh() -> None:
    for c in (parser._grammar, parser._fast, parser._literals):
        c.cache_clear()
    parser._MODULE_CACHE.clear()


def _outcome(src: str, path: str = "effect.py") -> str:
    parser._MODULE_CACHE.clear()
    try:
        return repr(parser.parse_module(src, path))
    except ShaderkitError as e:
        return "error: " + "; ".join(f"{d.code} {d.span} {d.message}" for d in e.diagnostics)


CASES = {
    "the bench effect": EFFECT.read_text(encoding="utf-8"),
    "a syntax error": "def f(:\n    return 1\n",
    "a missing colon": "if x\n    y = 1\n",
    "too deep": "x = " + "(" * 105 + "1" + ")" * 105 + "\n",
    "bad dedent": "def f():\n        x = 1\n    y = 2\n",
    "stray character": "x = 1 $ 2\n",
    "soft keywords": "match = 1\ncase = match\n",
}


def test_the_public_pipeline_gives_the_same_trees_and_errors(monkeypatch) -> None:
    fast = {name: _outcome(src) for name, src in CASES.items()}
    assert fast["a syntax error"].startswith("error: E001") and "Module(" in fast["the bench effect"]
    with monkeypatch.context() as m:  # as on a lark whose internals differ (the cached table unread)
        m.setattr(lark_adapter, "analyse", _refuse)
        m.setattr(lark_adapter, "VERSION", "0.0.0-test")
        _fresh()
        try:
            assert parser._grammar() is None and parser._fast() is None
            fallback = {name: _outcome(src) for name, src in CASES.items()}
        finally:
            _fresh()
    assert fallback == fast
    assert parser._fast() is not None
