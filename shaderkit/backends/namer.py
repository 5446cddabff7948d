"""The one name allocator every text backend uses (naga's `proc::Namer`).

A `Namer` is the set of names in use in one scope, layered over a target's reserved words
(data: `[reserved]` in `targets/<target>.toml`). A `NamePolicy` is what differs by target:

- `reserved`: the words no user name may be (keywords, built-in functions, ...), one shared
  frozenset the scopes look through, never copy. This layering is kept for its measure: ~450
  words for GLSL, and copying them into each scope's set was ~9,000 set inserts a compile
  (commit 1bcca47: emitters 17.29M -> 16.32M instructions, ~1.4% of a whole warm compile and
  ~6% of the emitters'); it costs one extra set test per lookup;
- `legalise`: a user name made legal before uniquing (GLSL: `gl_` and `__` escaped, `_`
  appended to a reserved word; WGSL: a leading `__` or a lone `_` escaped);
- `suffix`: the `i`-th candidate for a base that is taken (GLSL `x_1`, WGSL and Python `x_`).

`claim` gives a user name its legal spelling, suffixed until free; `fresh` does the same for
a name the writer invents (already legal); `claim_keyed` / `claim_all` name several at once,
placing the names already legal and free first, so a renamed name never steals a user's
spelling. Adding a target is a policy: its reserved words in its table, and its two rules.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

__all__ = ["NamePolicy", "Namer", "suffix_number", "suffix_underscores"]


def suffix_number(base: str, i: int) -> str:
    """`x_1`, `x_2` ... (`x_1` for a base ending in `_` too: `x_` -> `x_1`)."""
    return f"{base}{i}" if base.endswith("_") else f"{base}_{i}"


def suffix_underscores(base: str, i: int) -> str:
    """`x_`, `x__` ..."""
    return base + "_" * i


@dataclass(frozen=True, eq=False)
class NamePolicy:
    reserved: frozenset[str]
    legalise: Callable[[str], str]
    suffix: Callable[[str, int], str]


class Namer:
    """The names in use in one scope, on top of the policy's reserved words."""

    __slots__ = ("policy", "reserved", "names")

    def __init__(self, policy: NamePolicy, names: Iterable[str] = ()) -> None:
        self.policy = policy
        self.reserved = policy.reserved
        self.names = set(names)

    def __contains__(self, name: str) -> bool:
        return name in self.names or name in self.reserved

    def add(self, name: str) -> None:
        self.names.add(name)

    def child(self) -> Namer:
        """A nested scope: what is taken here, and what it takes on its own."""
        return Namer(self.policy, self.names)

    def is_free(self, name: str) -> bool:
        """`name` is legal as it is and not taken."""
        return name not in self and self.policy.legalise(name) == name

    def fresh(self, base: str) -> str:
        """`base` (already legal), suffixed until free, and taken."""
        cand, i = base, 0
        while cand in self:
            i += 1
            cand = self.policy.suffix(base, i)
        self.names.add(cand)
        return cand

    def claim(self, want: str) -> str:
        """A user name's legal spelling, suffixed until free, and taken."""
        return self.fresh(self.policy.legalise(want))

    def claim_keyed(self, wanted: Iterable[tuple[str, str]]) -> dict[str, str]:
        """Distinct names for `(key, user name)` pairs, in `wanted`'s order: the names legal and
        free are placed first, so a renamed one never takes a user's spelling; a second key
        wanting a taken name is suffixed."""
        order = dict(wanted)
        out: dict[str, str] = {}
        for key, n in order.items():
            if self.is_free(n):
                out[key] = n
                self.names.add(n)
        if len(out) == len(order):  # (the usual case) every name kept: `out` is in `wanted`'s order
            return out
        for key, n in order.items():
            if key not in out:
                out[key] = self.claim(n)
        return {key: out[key] for key in order}

    def claim_all(self, names: Iterable[str]) -> dict[str, str]:
        """`claim_keyed` where each name is its own key (IR names unique in their scope)."""
        names = list(names)
        return self.claim_keyed(zip(names, names, strict=True))
