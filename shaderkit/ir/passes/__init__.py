"""IR passes: rewrites from `ir.Program` to `ir.Program` (plus side tables), and analyses of it.

- `inline.py`: small helpers called in loops inlined into their callers.
- `hoist.py`: loop-invariant code motion; its result is plain IR and a `LoopTables` side table
  (which `for` fills a per-iteration table, which walks one).
- `uniformity.py`: which values are the same in every lane (the NumPy backend's masking).
- `rewrite.py`: the rebuilding helpers they share.
- `probes.py`: decision probes (a fragment entry stopped before a deciding `if`, returning the
  comparison's operands), which crossval runs on NumPy to find lanes at a discard's threshold.

Each pass builds new statement lists and shares the (immutable) expression nodes; none changes
a node in place, and no backend subclasses an IR node to carry a pass's result.
"""

from __future__ import annotations

from shaderkit.ir import nodes as ir
from shaderkit.ir.passes.hoist import Hoisted, LoopTables, Table, hoist_loops
from shaderkit.ir.passes.inline import inline_loops

__all__ = ["Hoisted", "LoopTables", "Table", "hoist_loops", "inline_loops", "optimise"]


def optimise(program: ir.Program) -> Hoisted:
    """What the NumPy backend runs before writing: helpers inlined into loops, then loop
    invariants moved out (the values are bit for bit the same either way)."""
    return hoist_loops(inline_loops(program))
