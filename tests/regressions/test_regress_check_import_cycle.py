"""Regression: `check/checker.py` and `check/functions.py` imported each other.

Found by: issue 17 item 4.
Bug: the checker imported the function checker at module level and the function checker
imported `suggest` back from the checker inside three error paths (a lazy import, to dodge the
cycle); the split modules then had `statements` import `functions` (for `specialise`) and
`functions` import `statements`.
What must hold: the imports among `shaderkit/check/*.py` (module-level and inside functions)
form no cycle, and no module of check/ but `checker` imports `checker`: the function-level
checkers reach it through the typed `CheckContext`. (The stdlib's `ast` reads the imports, so
the test needs no import-graph package.)
"""

from __future__ import annotations

import ast
from pathlib import Path

CHECK = Path(__file__).resolve().parents[2] / "shaderkit" / "check"


def _imports() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for f in sorted(CHECK.glob("*.py")):
        deps: set[str] = set()
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module:
                if node.module == "shaderkit.check":
                    deps |= {a.name for a in node.names}
                elif node.module.startswith("shaderkit.check."):
                    deps.add(node.module.split(".")[2])
            elif isinstance(node, ast.Import):
                deps |= {a.name.split(".")[2] for a in node.names if a.name.startswith("shaderkit.check.")}
        graph[f.stem] = deps - {f.stem}
    return graph


def test_check_modules_import_one_way() -> None:
    graph = _imports()
    assert {"checker", "functions", "statements", "exprs", "context"} <= set(graph)
    state: dict[str, int] = {}  # 1: on the path, 2: done

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for d in sorted(graph.get(m, ())):
            assert state.get(d) != 1, f"import cycle: {' -> '.join([*path, m, d])}"
            if d not in state:
                visit(d, [*path, m])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [])


def test_nothing_in_check_imports_the_checker() -> None:
    assert [m for m, deps in _imports().items() if "checker" in deps] == []


def test_suggest_is_a_diagnostics_helper() -> None:
    from shaderkit.diagnostics import suggest

    assert suggest("colour", ["color", "normal"]) == "did you mean `color`?"
    assert suggest("zzz", ["color"]) is None


def test_the_checker_provides_its_context() -> None:
    """`Checker` is what the body checkers get as a `CheckContext`: every member the protocol
    declares is there, each method with the protocol's parameters."""
    import inspect

    from shaderkit.check.checker import Checker
    from shaderkit.check.context import CheckContext
    from shaderkit.compiler import load_modules
    from shaderkit.diagnostics import DiagnosticSink

    checker = Checker(load_modules("x = 1.0\n", "ctx.py"), None, DiagnosticSink())
    for name in CheckContext.__annotations__:
        assert hasattr(checker, name), name
    methods = [n for n, v in vars(CheckContext).items() if inspect.isfunction(v) and not n.startswith("_")]
    assert {"error", "lookup", "unknown_name", "const_expr", "type_of", "specialise"} <= set(methods)
    for name in methods:
        want = list(inspect.signature(getattr(CheckContext, name)).parameters)
        assert list(inspect.signature(getattr(Checker, name)).parameters) == want, name
