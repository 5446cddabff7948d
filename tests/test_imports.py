"""Imports: the search path (own folder, bundled library, -I), cycles and escapes."""

import os
from pathlib import Path

import pytest

from shaderkit.compiler import compile_file
from shaderkit.diagnostics import ShaderkitError

MAIN = '''from {module} import {name}

class A(Attributes):
    pos: vec2

class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@vertex
def vs(a: A) -> V:
    return V(position=vec4(a.pos, 0.0, 1.0), uv=a.pos)

@fragment
def fs(v: V) -> vec4:
    return vec4({name}(v.uv.x))
'''

HELPER = '''K = 2.0

def twice(x: float) -> float:
    return x * K
'''


def write(folder: Path, name: str, text: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / name
    p.write_text(text)
    return p


def errors(path: Path, include=None) -> list[tuple[str, int, str]]:
    with pytest.raises(ShaderkitError) as info:
        compile_file(path, include=include)
    return [(d.code, d.span.line, d.message) for d in info.value.diagnostics]


def test_import_from_own_folder_is_mangled_and_callable(tmp_path):
    write(tmp_path, "helpers.py", HELPER)
    p = compile_file(write(tmp_path, "main.py", MAIN.format(module="helpers", name="twice")))
    assert [f.name for f in p.functions] == ["helpers_twice"]
    assert p.functions[0].source_name == "twice"


def test_relative_import(tmp_path):
    write(tmp_path / "fx", "helpers.py", HELPER)
    compile_file(write(tmp_path / "fx", "main.py", MAIN.format(module=".helpers", name="twice")))


def test_include_folder_is_searched(tmp_path):
    write(tmp_path / "shared", "extra.py", HELPER)
    main = write(tmp_path / "fx", "main.py", MAIN.format(module="extra", name="twice"))
    assert errors(main)[0][0] == "E010"
    compile_file(main, include=[str(tmp_path / "shared")])


def test_missing_module_and_missing_name(tmp_path):
    main = write(tmp_path, "main.py", MAIN.format(module="nowhere", name="twice"))
    assert errors(main) == [("E010", 1, "cannot find effect module `nowhere`")]
    write(tmp_path, "helpers.py", HELPER)
    main = write(tmp_path, "main2.py", MAIN.format(module="helpers", name="thrice"))
    assert errors(main) == [("E016", 1, "module `helpers` has no `thrice`")]


def test_import_cycle_is_refused(tmp_path):
    write(tmp_path, "a.py", "from b import g\n\ndef f(x: float) -> float:\n    return x\n")
    write(tmp_path, "b.py", "from a import f\n\ndef g(x: float) -> float:\n    return f(x)\n")
    main = write(tmp_path, "main.py", MAIN.format(module="a", name="f"))
    assert errors(main) == [("E013", 1, "import cycle: a.py -> b.py -> a.py")]


def test_self_import_is_a_cycle(tmp_path):
    main = write(tmp_path, "main.py", MAIN.format(module="main", name="vs"))
    assert errors(main)[0][:2] == ("E013", 1)


def test_relative_import_may_not_leave_the_search_path(tmp_path):
    write(tmp_path, "secret.py", HELPER)
    main = write(tmp_path / "deep" / "fx", "main.py", MAIN.format(module="...secret", name="twice"))
    assert errors(main) == [("E011", 1, "import `...secret` leaves the search path")]


def test_many_dots_are_refused_not_resolved(tmp_path):
    main = write(tmp_path, "main.py", MAIN.format(module="......etc.passwd", name="x"))
    assert errors(main)[0][:2] == ("E011", 1)


def test_symlink_out_of_the_search_path_is_refused(tmp_path):
    outside = write(tmp_path / "outside", "evil.py", HELPER)
    fx = tmp_path / "fx"
    fx.mkdir()
    os.symlink(outside, fx / "evil.py")
    main = write(fx, "main.py", MAIN.format(module="evil", name="twice"))
    code, line, message = errors(main)[0]
    assert (code, line) == ("E011", 1)
    assert "outside the search path" in message


def test_only_shaderkit_lang_is_importable_from_shaderkit(tmp_path):
    src = "from shaderkit.lang import *\nfrom shaderkit.cli import main\n" + MAIN.split("\n", 1)[1].replace(
        "{name}(v.uv.x)", "v.uv.x")
    main = write(tmp_path, "main.py", src)
    assert errors(main) == [("E015", 2, "`from shaderkit.cli import ...`: only `shaderkit.lang` may be imported")]


def test_hostile_module_is_never_executed(tmp_path):
    marker = tmp_path / "pwned"
    evil = f'import os\nos.system("touch {marker}")\nopen("{marker}", "w").write("x")\n'
    write(tmp_path, "evil.py", evil)
    main = write(tmp_path, "main.py", MAIN.format(module="evil", name="twice"))
    errs = errors(main)
    assert errs and not marker.exists()
