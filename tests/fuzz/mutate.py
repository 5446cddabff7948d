"""Mutations of the library effects at three levels, as hypothesis strategies.

    mutants(level) -> st.SearchStrategy[Mutant]      # level: "byte" | "token" | "tree" | "any"

- byte: characters inserted, deleted, replaced, duplicated or swapped anywhere (brackets,
  quotes, indentation, control characters, NUL, a BOM, line separators, non-ASCII letters,
  lone surrogates), lines deleted, duplicated or re-indented, the file truncated;
- token: Python tokens (the language's own lexemes) deleted, duplicated, swapped, or replaced
  by another token of the file or by a hostile one (`lambda`, `:=`, `1e999`, a 5000-digit int, `9 ** 9 ** 9`);
- tree: the Python syntax tree edited and unparsed (so the result still parses as Python and
  the compiler's later stages see it): operators, names, constants, annotations, decorators,
  class bases, swizzles, indices changed; statements deleted, duplicated, moved, wrapped in
  `if`/`for`/`while`; expressions swapped with other expressions of the file or wrapped in calls.

Every mutant must end in a `ShaderkitError` whose diagnostics lie inside the file, or in a
valid compile (tests/test_fuzz_frontend.py): never a crash, a hang or a RecursionError.
"""

from __future__ import annotations

import ast
import copy
import io
import tokenize
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from hypothesis import strategies as st

LIBRARY = Path(__file__).resolve().parents[2] / "library"


@dataclass(frozen=True)
class Mutant:
    path: str  # the library file it came from (diagnostics are reported against it)
    text: str
    how: tuple[str, ...]  # the mutations applied, for the report

    def __repr__(self) -> str:
        return f"Mutant({Path(self.path).name}, {list(self.how)})\n----\n{self.text}----"


@cache
def seeds() -> dict[str, str]:
    """The library effects (the mutation seeds), path -> text."""
    return {str(p): p.read_text(encoding="utf-8") for p in sorted(LIBRARY.glob("*.py"))}


# ---------------------------------------------------------------------------------------------
# byte level

ALPHABET = (
    "()[]{}:;,.=+-*/%<>!~^&|@#\\'\"` \t\n\n    "
    "abcxyzuvw019_eE"
    "\r\x0c\x0b\x00\x7f\ufeff\u2028\u2029\u00a0\u200b\u00e9\u03c0\u222b\U0001f600"
    "\ud800"
)


@st.composite
def byte_mutant(draw: Callable) -> Mutant:
    path = draw(st.sampled_from(sorted(seeds())))
    text = seeds()[path]
    how = []
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["replace", "insert", "delete", "line_delete", "line_dup", "indent", "truncate",
                                   "dup_span", "swap_spans", "bytes"]))
        n = len(text)
        i = draw(st.integers(0, max(n - 1, 0)))
        if op == "replace" and n:
            text = text[:i] + draw(st.sampled_from(ALPHABET)) + text[i + 1:]
        elif op == "insert":
            text = text[:i] + draw(st.text(st.sampled_from(ALPHABET), min_size=1, max_size=4)) + text[i:]
        elif op == "delete" and n:
            j = min(n, i + draw(st.integers(1, 40)))
            text = text[:i] + text[j:]
        elif op in ("line_delete", "line_dup", "indent"):
            lines = text.split("\n")
            k = draw(st.integers(0, len(lines) - 1))
            if op == "line_delete":
                del lines[k]
            elif op == "line_dup":
                lines.insert(k, lines[k])
            else:
                lines[k] = draw(st.sampled_from(["", " ", "  ", "    ", "\t", "        ", " \t"])) + lines[k].lstrip(
                    " " if draw(st.booleans()) else "")
            text = "\n".join(lines)
        elif op == "truncate":
            text = text[:i]
        elif op == "dup_span" and n:
            j = min(n, i + draw(st.integers(1, 200)))
            text = text[:j] + text[i:j] + text[j:]
        elif op == "swap_spans" and n > 2:
            j = draw(st.integers(i, n))
            k = draw(st.integers(j, n))
            text = text[:i] + text[j:k] + text[i:j] + text[k:]
        elif op == "bytes":
            # raw bytes that need not be UTF-8: decoded as a reader with surrogateescape would
            raw = bytearray(text.encode("utf-8", "surrogatepass"))
            if raw:
                raw[min(i, len(raw) - 1)] = draw(st.integers(0x80, 0xFF))
            text = raw.decode("utf-8", "surrogateescape")
        how.append(f"{op}@{i}")
    return Mutant(path, text, tuple(how))


# ---------------------------------------------------------------------------------------------
# token level

HOSTILE_TOKENS = (
    "lambda", "yield", "import", "def", "class", "return", "for", "in", "while", "if", "else", "elif", ":=", "...",
    "**", "@", "//", "%", "<<", "~", "not", "is", "None", "True", "1e999", "1e-999", "0x" + "f" * 40, "9" * 5000,
    "2147483648", "-2147483649", "4294967296", "3.5e38", "1.4e-46", "0.", ".5", "1_000", "0b101", "0o17", "1j",
    "'s'", 'f"{x}"', "b'x'", "global", "nonlocal", "async", "await", "try", "with", "del", "assert", "raise", "pass",
    "break", "continue", "print", "np", "math", "self", "__import__", "open", "vec3", "mat4", "float", "int", "uint",
    "bool", "Texture2D", "Uniforms", "Varyings", "builtin", "option", "discard", "sample", "dpdx", "(", ")", "[", "]",
    ",", ":", "=", "+=", ".", ";", "\\",
    # constant expressions whose exact value is enormous: folding must refuse them at once (E041)
    "9 ** 9 ** 9", "(99999 ** 99999)", "(-7) ** 2 ** 40", "9.0 ** 9.0 ** 9.0",
)

_SKIP = {tokenize.ENCODING, tokenize.ENDMARKER}


@cache
def _tokens(path: str) -> list[tuple[int, int, str]]:
    """(start offset, end offset, text) of every token of a seed."""
    text = seeds()[path]
    starts = [0]
    for line in text.splitlines(keepends=True):
        starts.append(starts[-1] + len(line))
    out = []
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type in _SKIP or not tok.string:
            continue
        a = starts[tok.start[0] - 1] + tok.start[1]
        b = starts[tok.end[0] - 1] + tok.end[1]
        out.append((a, b, tok.string))
    return out


@st.composite
def token_mutant(draw: Callable) -> Mutant:
    path = draw(st.sampled_from(sorted(seeds())))
    text = seeds()[path]
    toks = _tokens(path)
    # edits at distinct tokens, applied from the end so earlier offsets stay valid
    picks = sorted(set(draw(st.lists(st.integers(0, len(toks) - 1), min_size=1, max_size=4))), reverse=True)
    how = []
    for k in picks:
        a, b, s = toks[k]
        op = draw(st.sampled_from(["delete", "hostile", "other", "duplicate", "swap"]))
        if op == "delete":
            new = ""
        elif op == "hostile":
            new = draw(st.sampled_from(HOSTILE_TOKENS))
        elif op == "other":
            new = toks[draw(st.integers(0, len(toks) - 1))][2]
        elif op == "duplicate":
            new = s + " " + s
        else:
            nxt = toks[k + 1][2] if k + 1 < len(toks) else s
            new = nxt
        if "\n" in s and op != "delete":  # NEWLINE / INDENT tokens: keep the line structure
            new = s + new
        text = text[:a] + new + text[b:]
        how.append(f"{op}:{s[:12]!r}->{new[:12]!r}")
    return Mutant(path, text, tuple(how))


# ---------------------------------------------------------------------------------------------
# tree level

TYPE_NAMES = ("float", "int", "uint", "bool", "vec2", "vec3", "vec4", "ivec2", "ivec3", "uvec4", "bvec2", "mat2",
              "mat3", "mat4", "Texture2D", "Struct", "Uniforms", "Varyings", "Attributes", "vec", "flaot", "None")
NAMES = TYPE_NAMES + ("sin", "sqrt", "pow", "clamp", "mix", "dot", "normalize", "sample", "sample_lod", "dpdx",
                      "discard", "option", "requires", "builtin", "PI", "TAU", "E", "undefined_name", "print", "math",
                      "np", "self", "range", "len", "abs", "max", "any", "transpose", "texel_fetch", "texture_size")
CONSTANTS = (0, 1, -1, 2, 0.0, 0.5, -0.5, 1e39, 1e-45, 2**31, 2**31 - 1, 2**32, -(2**31), 10**30, True, False, None,
             "text", 3.0, 1e6, 1000000)
ATTRS = ("x", "y", "z", "w", "xy", "xyz", "xyzw", "rgb", "rgba", "xg", "q", "xxxxx", "position", "uv", "normal",
         "global_invocation_id", "zzz", "a", "b")
DECORATORS = ("vertex", "fragment", "compute", "compute(workgroup_size=(8, 8, 1))", "compute(workgroup_size=(0, 1, 1))",
              "staticmethod", "option(True)")
BINOPS = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.FloorDiv, ast.Mod, ast.Pow, ast.MatMult, ast.BitAnd, ast.BitOr,
          ast.BitXor, ast.LShift, ast.RShift)
CMPOPS = (ast.Lt, ast.LtE, ast.Gt, ast.GtE, ast.Eq, ast.NotEq, ast.Is, ast.In)


def _nodes(tree: ast.AST, kind: type | tuple[type, ...]) -> list[ast.AST]:
    return [n for n in ast.walk(tree) if isinstance(n, kind)]


def _bodies(tree: ast.AST) -> list[list[ast.stmt]]:
    out = []
    for n in ast.walk(tree):
        for name in ("body", "orelse"):
            b = getattr(n, name, None)
            if isinstance(b, list) and b and isinstance(b[0], ast.stmt):
                out.append(b)
    return out


def _parse(code: str) -> ast.expr:
    return ast.parse(code, mode="eval").body


class _Tree:
    """One tree mutation at a time; each returns a description or None (nothing to mutate)."""

    def __init__(self, draw: Callable, tree: ast.Module) -> None:
        self.draw = draw
        self.tree = tree

    def pick(self, items: list | tuple):
        return self.draw(st.sampled_from(list(items)))

    def binop(self) -> str | None:
        ops = _nodes(self.tree, ast.BinOp)
        if not ops:
            return None
        n = self.pick(ops)
        n.op = self.pick(BINOPS)()
        return f"binop->{type(n.op).__name__}"

    def compare(self) -> str | None:
        cmps = _nodes(self.tree, (ast.Compare, ast.BoolOp, ast.UnaryOp))
        if not cmps:
            return None
        n = self.pick(cmps)
        if isinstance(n, ast.Compare):
            n.ops[0] = self.pick(CMPOPS)()
        elif isinstance(n, ast.BoolOp):
            n.op = ast.Or() if isinstance(n.op, ast.And) else ast.And()
        else:
            n.op = self.pick((ast.Not, ast.USub, ast.UAdd, ast.Invert))()
        return f"op {type(n).__name__}"

    def name(self) -> str | None:
        names = _nodes(self.tree, ast.Name)
        if not names:
            return None
        n = self.pick(names)
        pool = [x.id for x in names] + list(NAMES)
        old, n.id = n.id, self.pick(pool)
        return f"name {old}->{n.id}"

    def constant(self) -> str | None:
        consts = [c for c in _nodes(self.tree, ast.Constant) if not isinstance(c.value, str)]
        if not consts:
            return None
        c = self.pick(consts)
        old, c.value = c.value, self.pick(CONSTANTS)
        return f"const {old!r}->{c.value!r}"

    def attribute(self) -> str | None:
        attrs = _nodes(self.tree, ast.Attribute)
        if not attrs:
            return None
        a = self.pick(attrs)
        old, a.attr = a.attr, self.pick(ATTRS)
        return f"attr {old}->{a.attr}"

    def subscript(self) -> str | None:
        subs = _nodes(self.tree, ast.Subscript)
        if not subs:
            return None
        s = self.pick(subs)
        # a subscript's text, parsed as one (`0:2` is a slice, not an expression)
        text = self.pick(["0", "3", "4", "-1", "100", "1.0", "i", "2147483648", "0:2", "x.x"])
        s.slice = ast.parse(f"_[{text}]", mode="eval").body.slice  # type: ignore[attr-defined]
        return "index"

    def annotation(self) -> str | None:
        spots: list[tuple[ast.AST, str]] = []
        for n in ast.walk(self.tree):
            if isinstance(n, ast.FunctionDef) and n.returns is not None:
                spots.append((n, "returns"))
            if isinstance(n, (ast.arg, ast.AnnAssign)) and n.annotation is not None:
                spots.append((n, "annotation"))
        if not spots:
            return None
        node, attr = self.pick(spots)
        setattr(node, attr, ast.Name(self.pick(TYPE_NAMES)))
        return f"annotation {attr}"

    def decorator(self) -> str | None:
        fns = [f for f in _nodes(self.tree, ast.FunctionDef)]
        if not fns:
            return None
        f = self.pick(fns)
        choice = self.pick(("none",) + DECORATORS)
        f.decorator_list = [] if choice == "none" else [_parse(choice)]
        return f"decorator {f.name}->{choice}"

    def base(self) -> str | None:
        classes = _nodes(self.tree, ast.ClassDef)
        if not classes:
            return None
        c = self.pick(classes)
        b = self.pick(("Uniforms", "Varyings", "Attributes", "Struct", "object", "none"))
        c.bases = [] if b == "none" else [ast.Name(b)]
        return f"base {c.name}->{b}"

    def statement(self) -> str | None:
        bodies = _bodies(self.tree)
        if not bodies:
            return None
        body = self.pick(bodies)
        i = self.draw(st.integers(0, len(body) - 1))
        op = self.pick(["delete", "duplicate", "swap", "move", "wrap_if", "wrap_for", "wrap_while", "return"])
        s = body[i]
        if op == "delete" and len(body) > 1:
            del body[i]
        elif op == "duplicate":
            body.insert(i, copy.deepcopy(s))
        elif op == "swap" and len(body) > 1:
            j = self.draw(st.integers(0, len(body) - 1))
            body[i], body[j] = body[j], body[i]
        elif op == "move":
            other = self.pick(bodies)
            other.insert(self.draw(st.integers(0, len(other))), copy.deepcopy(s))
        elif op.startswith("wrap"):
            header = {"wrap_if": "if True:\n    pass", "wrap_for": "for i in range(3):\n    pass",
                      "wrap_while": "while False:\n    pass"}[op]
            w = ast.parse(header).body[0]
            w.body = [s]  # type: ignore[attr-defined]
            body[i] = w
        elif op == "return":
            body.insert(i, ast.parse(self.pick(["return", "return 1.0", "return vec4(1.0)", "break", "continue",
                                                "discard()", "x = x", "pass"])).body[0])
        return f"stmt {op}"

    def expression(self) -> str | None:
        exprs = [e for e in _nodes(self.tree, ast.expr) if not isinstance(e, ast.Name | ast.Constant)]
        if len(exprs) < 2:
            return None
        target = self.pick(exprs)
        op = self.pick(["swap", "wrap", "drop_arg", "add_arg"])
        if op == "swap":
            donor = copy.deepcopy(self.pick(exprs))
            _replace(self.tree, target, donor)
        elif op == "wrap":
            fn = self.pick(("sqrt", "vec3", "float", "int", "normalize", "transpose", "length", "any", "h", "mat3",
                            "sample", "dpdx", "bool", "uint", "abs"))
            _replace(self.tree, target, ast.Call(ast.Name(fn), [copy.deepcopy(target)], []))
        elif op in ("drop_arg", "add_arg"):
            calls = _nodes(self.tree, ast.Call)
            if not calls:
                return None
            c = self.pick(calls)
            if op == "drop_arg" and c.args:
                del c.args[self.draw(st.integers(0, len(c.args) - 1))]
            else:
                c.args.append(copy.deepcopy(self.pick(exprs)))
        return f"expr {op}"


def _replace(tree: ast.AST, old: ast.AST, new: ast.AST) -> None:
    for parent in ast.walk(tree):
        for name, value in ast.iter_fields(parent):
            if value is old:
                setattr(parent, name, new)
                return
            if isinstance(value, list):
                for k, item in enumerate(value):
                    if item is old:
                        value[k] = new
                        return


TREE_MUTATIONS = ("binop", "compare", "name", "constant", "attribute", "subscript", "annotation", "decorator", "base",
                  "statement", "expression")


@cache
def _tree(path: str) -> ast.Module:
    return ast.parse(seeds()[path])


@st.composite
def tree_mutant(draw: Callable) -> Mutant:
    path = draw(st.sampled_from(sorted(seeds())))
    tree = copy.deepcopy(_tree(path))
    m = _Tree(draw, tree)
    how = []
    for _ in range(draw(st.integers(1, 3))):
        done = getattr(m, draw(st.sampled_from(TREE_MUTATIONS)))()
        if done:
            how.append(done)
    ast.fix_missing_locations(tree)
    try:
        text = ast.unparse(tree) + "\n"
    except Exception:  # an edit unparse can't print (a statement where an expression goes)
        text = seeds()[path]
        how.append("unparse failed: seed unchanged")
    return Mutant(path, text, tuple(how))


def mutants(level: str = "any") -> st.SearchStrategy[Mutant]:
    """Mutated library effects at `level` (byte, token, tree or any)."""
    makers = {"byte": byte_mutant, "token": token_mutant, "tree": tree_mutant}
    if level == "any":
        return st.one_of(*(m() for m in makers.values()))
    return makers[level]()
