"""The backends: writers from the checked IR to target text, over one shared layer.

The layer (after naga's `back/` + `proc/` and tinygrad's C-style renderer):

- `targets/<target>.toml` is the target as data: type names, operator and built-in spellings,
  reserved words, headers, capabilities. Every file follows one schema (`shaderkit.targets`,
  checked at load): `[binary]` keyed by `ir.BinaryOp` names (`ADD = { op = "+", prec = 14 }`,
  or `class = ...` where the grammar has operand rules rather than levels, as WGSL's),
  `[unary]` by `ir.UnaryOp` names, `[builtins]` by the language's built-in names (all of them),
  `[reserved]` lists of words; the rest are the target's own tables, named in the schema.
- `namer.Namer` is the one name allocator: a scope's names layered over the target's reserved
  words, with a per-target `NamePolicy` (how a user name is made legal, how a taken one is
  suffixed). Every writer's globals, members, locals and invented temporaries come from it.
- `common.parenthesise` is the one precedence convention (int levels, higher binds tighter;
  the levels are the target's, from its table or writer), `common.ExprWriters` the one
  expression dispatch (a table from IR node class to the writer method, `TABLE[e.__class__]`),
  `common.Writer` the line writer with a per-line source map, `common.Analyses` one compile's
  shared analyses (passed to every `emit_target` of the compile; nothing is kept on the IR).
- `glsl.py` (three profiles from one dialect table), `wgsl.py` and `numpy.py` are the writers:
  each is its target's real differences (GLSL's entry wrapper and floor helpers, WGSL's operand
  rules and helper functions, NumPy's lane masks) over the layer. A new C-like target (HLSL,
  MSL) is a table, a `NamePolicy`, and a writer that reuses GLSL's shape where it fits.
- The NumPy writer runs the IR passes of `shaderkit.ir.passes` first (inlining, loop-invariant
  hoisting with a `LoopTables` side table) and asks `ir.passes.uniformity` which values are the
  same in every lane; no backend defines or subclasses IR nodes.
- `glsl_harness.py` / `wgsl_harness.py` are the test-run wrappers the runtimes compile.

`shaderkit.emit` maps target names to writers and output file names.
"""
