"""Find where a key sits in a TOML file, for error messages.

`tomllib` returns plain dicts without positions, so the line of `objects[2].uniforms.melt_form`
is found by scanning the text: table headers (`[camera]`, the n-th `[[objects]]`, dotted
sub-tables), then the key inside its section, then nested keys or array elements inside that
key's value. Brackets are counted outside strings and comments, so a multi-line array such as
`keys = [\n  [0.0, 1.0],\n]` is never mistaken for a table header. Good enough for messages:
when a part of the path can't be found, the line of the closest enclosing part is returned.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["Locator", "Where"]

Path = Sequence[str | int]
_BARE = re.compile(r"[A-Za-z0-9_-]+")


@dataclass(frozen=True)
class Where:
    line: int  # 1-based; 0 when unknown
    col: int  # 1-based column of the key (or element)
    width: int  # characters to underline


@dataclass
class _Section:
    path: tuple[str | int, ...]
    header: int  # 0-based line of the header (-1 for the root table)
    start: int  # first body line
    end: int  # one past the last body line


def _split_key(text: str) -> list[str]:
    """`a.b."c d"` -> ['a', 'b', 'c d']."""
    parts: list[str] = []
    for raw in re.findall(r'"[^"]*"|\'[^\']*\'|[^.]+', text):
        raw = raw.strip()
        parts.append(raw[1:-1] if raw[:1] in "\"'" else raw)
    return parts


def _depth_changes(line: str) -> tuple[int, bool]:
    """Net bracket depth change of a line (outside strings/comments), and whether it ends
    inside a string (a multi-line string we don't track further)."""
    depth, i, quote = 0, 0, ""
    while i < len(line):
        c = line[i]
        if quote:
            if c == "\\" and quote == '"':
                i += 2
                continue
            if c == quote:
                quote = ""
        elif c in "\"'":
            quote = c
        elif c == "#":
            break
        elif c in "[{":
            depth += 1
        elif c in "]}":
            depth -= 1
        i += 1
    return depth, bool(quote)


class Locator:
    def __init__(self, text: str):
        self.lines = text.splitlines()
        self.sections: list[_Section] = []
        self.depth_at: list[int] = []  # bracket depth at the start of each line
        counts: dict[tuple, int] = {}
        current = _Section((), -1, 0, len(self.lines))
        self.sections.append(current)
        depth = 0
        for i, line in enumerate(self.lines):
            self.depth_at.append(depth)
            if depth == 0:
                m = re.match(r"^\s*(\[\[?)\s*([^\]#]+?)\s*(\]\]?)\s*(#.*)?$", line)
                if m and len(m.group(1)) == len(m.group(3)):
                    current.end = i
                    keys = _split_key(m.group(2))
                    path = self._resolve(keys, counts, is_array=len(m.group(1)) == 2)
                    current = _Section(path, i, i + 1, len(self.lines))
                    self.sections.append(current)
                    continue
            change, _ = _depth_changes(line)
            depth = max(0, depth + change)

    def _resolve(self, keys: list[str], counts: dict[tuple, int], is_array: bool) -> tuple[str | int, ...]:
        """Header keys -> a path with array indices (`[[objects]]` #3 -> ('objects', 2)); a
        dotted header under an array of tables refers to its latest element."""
        path: list[str | int] = []
        for k, key in enumerate(keys):
            path.append(key)
            prefix = tuple(path)
            last = k == len(keys) - 1
            if last and is_array:
                counts[prefix] = counts.get(prefix, -1) + 1
                path.append(counts[prefix])
            elif prefix in counts:
                path.append(counts[prefix])
        return tuple(path)

    # -- queries

    def find(self, path: Path) -> Where:
        """The position of `path` (keys and array indices from the document root)."""
        path = tuple(path)
        best: _Section | None = None
        for s in self.sections:
            if len(s.path) <= len(path) and tuple(path[: len(s.path)]) == s.path:
                if best is None or len(s.path) >= len(best.path):
                    best = s
        assert best is not None  # the root section matches everything
        if not best.path and path:
            # `passes` itself, written as [[passes]] tables: point at the first of them
            first = next((s for s in self.sections if s.path[: len(path)] == path), None)
            if first is not None:
                return Where(first.header + 1, 1, max(1, len(self.lines[first.header].strip())))
        rest = path[len(best.path):]
        here = Where(best.header + 1, 1, max(1, len(self.lines[best.header].strip()))) if best.header >= 0 \
            else Where(0, 0, 0)
        if not rest:
            return here
        return self._in_body(best.start, best.end, rest, here)

    def _in_body(self, start: int, end: int, rest: Sequence[str | int], here: Where) -> Where:
        """Search lines [start, end) for `rest` (keys, then keys/indices inside values)."""
        key = rest[0]
        if isinstance(key, int):
            return self._element(start, end, rest, here)
        # `key =` or `key.sub =` at the section's own depth
        pat = re.compile(r'^(\s*)("%s"|\'%s\'|%s)\s*[.=]' % ((re.escape(key),) * 3))
        dotted = rest[1] if len(rest) > 1 and isinstance(rest[1], str) else None
        for i in range(start, end):
            if self.depth_at[i] != 0:  # a line inside some multi-line value
                continue
            m = pat.match(self.lines[i])
            if not m:
                continue
            where = Where(i + 1, len(m.group(1)) + 1, len(m.group(2)))
            if dotted is not None and re.match(r'^\s*\S+\s*\.\s*("?' + re.escape(dotted) + r'"?)\s*=', self.lines[i]):
                col = self.lines[i].index(dotted) + 1
                return Where(i + 1, col, len(dotted)) if len(rest) == 2 else where
            if len(rest) == 1:
                return where
            return self._inside_value(i, m.end(), rest[1:], where)
        return here

    def _value_end(self, line: int) -> int:
        """One past the last line of the value that starts on `line`."""
        depth, i = 0, line
        while i < len(self.lines):
            change, _ = _depth_changes(self.lines[i] if i > line else self.lines[i].split("=", 1)[-1])
            depth += change
            i += 1
            if depth <= 0:
                break
        return i

    def _inside_value(self, line: int, col: int, rest: Sequence[str | int], here: Where) -> Where:
        end = self._value_end(line)
        key = rest[0]
        if isinstance(key, int):
            return self._element_from(line, col, end, rest, here)
        pat = re.compile(r'(?<![A-Za-z0-9_"\'-])("%s"|\'%s\'|%s)\s*=' % ((re.escape(key),) * 3))
        for i in range(line, end):
            text = self.lines[i] if i > line else " " * col + self.lines[i][col:]
            m = pat.search(text)
            if m:
                where = Where(i + 1, m.start(1) + 1, len(m.group(1)))
                if len(rest) == 1:
                    return where
                return self._inside_value(i, m.end(), rest[1:], where)
        return here

    def _element(self, start: int, end: int, rest: Sequence[str | int], here: Where) -> Where:
        return here  # an index straight under a table: only arrays of tables, handled by sections

    def _element_from(self, line: int, col: int, end: int, rest: Sequence[str | int], here: Where) -> Where:
        """The `rest[0]`-th element of the array value starting at (line, col)."""
        want = rest[0]
        assert isinstance(want, int)
        depth, index, quote = 0, 0, ""
        for i in range(line, end):
            text = self.lines[i]
            j = col if i == line else 0
            while j < len(text):
                c = text[j]
                if quote:
                    if c == quote:
                        quote = ""
                elif c in "\"'":
                    quote = c
                    if depth == 1 and index == want:
                        return self._element_where(i, j, rest, here)
                elif c == "#":
                    break
                elif c in "[{":
                    depth += 1
                    if depth == 2 and index == want:
                        return self._element_where(i, j, rest, here)
                elif c in "]}":
                    depth -= 1
                    if depth == 0:
                        return here
                elif c == "," and depth == 1:
                    index += 1
                elif depth == 1 and index == want and not c.isspace():
                    return self._element_where(i, j, rest, here)
                j += 1
        return here

    def _element_where(self, line: int, col: int, rest: Sequence[str | int], here: Where) -> Where:
        m = _BARE.match(self.lines[line], col)
        width = (m.end() - col) if m else 1
        where = Where(line + 1, col + 1, width)
        if len(rest) == 1:
            return where
        nxt = rest[1]
        if isinstance(nxt, int):
            return self._element_from(line, col, self._value_end(line), rest[1:], where)
        return self._inside_value(line, col, rest[1:], where)
