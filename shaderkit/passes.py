"""What every pass over an effect's trees (parse, check, emit) runs under."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager

# A chain the front end accepts (MAX_CHAIN operands) is that many frames deep in every recursive
# walk: the checker, the writers, Python's own `compile` of a generated NumPy module.
RECURSION_LIMIT = 20000


@contextmanager
def tree_pass() -> Iterator[None]:
    """Python's recursion limit raised to RECURSION_LIMIT while the pass runs, then restored."""
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, RECURSION_LIMIT))
    try:
        yield
    finally:
        sys.setrecursionlimit(limit)
