"""The checker: syntax tree in, the typed IR of one variant out (it never knows a target exists).

`checker` resolves module-level names, constants, options, types and resources and assembles
the `Program`; it hands each function body to `functions` (entry points, and each helper once
per specialisation), which runs `statements.FunctionChecker` over it: statements and locals on
top of `exprs.ExprContext` (expression typing, shared with module-level constants), with
`scope` (where Python's function-wide scoping declares each local) and `flow` (reachability).
`context` holds what they share, typed: the `CheckContext` the body checkers see the checker
through, `Spec` and `CheckedEntry`. `builtins`, `fold`, `symbols` and `options` are leaves.
Imports point one way: checker -> functions -> statements -> exprs -> context.
"""
