"""Regression: a 5000-digit literal (or another construct the parser marks unsupported) in a
constraint exits 3 ("internal error: 'ShaderkitError' object has no attribute 'kind'").

Found by: checking issue 19.13's huge constants in `--where` and `requires(...)`.
Bug: the constraint compiler dispatches on the node's class name, `ast.Unsupported` mapped to
its `_unsupported` method, which *returns* the diagnostic (for `raise`): the error object was
then used as a compiled operand.
What must hold: E702 at the construct, exit status 1, from `variants --where`,
`variants` with `requires(...)`, and `compile`.
"""

from __future__ import annotations

from pathlib import Path

from shaderkit.commands import main

EFFECT = '''from shaderkit.lang import *

MODE = option(0, choices=[0, 1])
{requires}

@fragment
def fs() -> vec4:
    return vec4(1.0)
'''
LONG = "9" * 5000


def test_long_literal_in_where_is_E702(tmp_path: Path, capsys) -> None:
    f = tmp_path / "u.py"
    f.write_text(EFFECT.format(requires=""))
    rc = main(["variants", str(f), "-t", "glsl330", "-o", str(tmp_path / "out"), "--no-cache",
               "--where", f"MODE < {LONG}"])
    err = capsys.readouterr().err
    assert rc == 1 and "<command line>:1:8: error[E702]: numeric literal this long is not supported in --where" in err


def test_unsupported_constructs_in_requires_are_E702(tmp_path: Path, capsys) -> None:
    for expr, col, what in [(f"MODE < {LONG}", 17, "numeric literal this long"),
                            ("MODE < (1, 2)[0, 1]", 18, "multi-dimensional index")]:
        f = tmp_path / "u.py"
        f.write_text(EFFECT.format(requires=f"requires({expr})"))
        assert main(["variants", str(f), "-t", "glsl330", "-o", str(tmp_path / "out"), "--no-cache"]) == 1
        err = capsys.readouterr().err
        assert f"u.py:4:{col}: error[E702]: {what}" in err, err
        assert main(["compile", str(f), "-t", "glsl330", "-o", str(tmp_path / "o2")]) == 1
        assert f"u.py:4:{col}: error[E702]" in capsys.readouterr().err
