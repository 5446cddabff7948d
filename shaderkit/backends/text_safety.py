"""Outside text (paths, file names, effect names) made safe to write into generated code.

Every writer that puts a path or a name it did not make itself into emitted text goes through
here, so that such text can only ever be an inert part of a comment or a string literal, never
code: a folder named `d` + three double quotes + ` + __import__("os").system(...)` must not end
a NumPy module's docstring, a newline in a file name must not end a WGSL or JS line comment.
(Names the DSL itself defines are identifiers, and option values are numbers or bools: those
need nothing. JSON text is escaped by `json.dumps`; `escape_lone_surrogates` makes it UTF-8.)

The rule for each function: printable text other than backslash (and the few characters named)
comes out unchanged, so ordinary paths give byte-identical output; anything else is written as
a Python-style escape (`\\n`, `\\x1b`, `\\u2028`, `\\udcff`), which reads as what it stands for.
"""

from __future__ import annotations

import re

__all__ = ["comment_text", "docstring_text", "escape_lone_surrogates"]

_SURROGATE = re.compile("[\ud800-\udfff]")


def _escape(ch: str) -> str:
    o = ord(ch)
    if ch == "\n":
        return "\\n"
    if ch == "\r":
        return "\\r"
    if ch == "\t":
        return "\\t"
    if o < 0x100:
        return f"\\x{o:02x}"
    if o < 0x10000:
        return f"\\u{o:04x}"
    return f"\\U{o:08x}"


def _escaped(text: str, special: str, ascii_only: bool) -> str:
    if text.isprintable() and "\\" not in text and not any(c in text for c in special) \
            and (not ascii_only or text.isascii()):
        return text  # the common case: nothing to do
    out = []
    for ch in text:
        if ch == "\\":
            out.append("\\\\")
        elif ch in special or not ch.isprintable() or (ascii_only and not ch.isascii()):
            # not printable: control characters, every line or paragraph separator (U+0085,
            # U+2028, U+2029 end a line in WGSL and JS), lone surrogates (undecodable file names)
            out.append(_escape(ch))
        else:
            out.append(ch)
    return "".join(out)


def comment_text(text: str, *, ascii_only: bool = False) -> str:
    """`text` for the inside of a `//` or `#` line comment (or a `/* */` block comment).

    One line whatever `text` holds, with `*/` broken up (`*\\/`) so it cannot end a block
    comment, and never ending in a backslash (GLSL, like C, continues a `//` comment onto the
    next line after one). `ascii_only` also escapes non-ASCII characters (GLSL's character set).
    """
    out = _escaped(text, "", ascii_only).replace("*/", "*\\/")
    if out.endswith("\\"):
        out = out[:-1] + "\\x5c"
    return out


def docstring_text(text: str) -> str:
    """`text` for the inside of a triple-double-quoted Python docstring (not a raw one): the string's
    value holds `text` exactly, on one line, and no quote in it can close the docstring."""
    return _escaped(text, '"', False)


def escape_lone_surrogates(json_text: str) -> str:
    """JSON (or JS) text from `json.dumps(..., ensure_ascii=False)` that UTF-8 can encode: a lone
    surrogate (what an undecodable byte of a file name becomes) can only be inside a string
    there, and is written as its `\\udcXX` escape, which JSON and JS read back as the same."""
    try:
        json_text.encode("utf-8")
        return json_text
    except UnicodeEncodeError:
        return _SURROGATE.sub(lambda m: f"\\u{ord(m.group()):04x}", json_text)
