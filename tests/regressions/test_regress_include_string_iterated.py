"""Regression: `include="dir"` given as a string was iterated per character.

Found by: issue 19 (security 3).
Bug: `Effect.__init__` did `list(include)`, so `include="/work/lib"` searched `/`, `w`, `o` ...:
`/` made the whole disk a search root, and the folder actually meant was never searched.
What must hold: one path (str or os.PathLike) is one folder, a list or tuple is several; anything
else (a number, a set, bytes, an empty name) is refused with E006 naming `include=`, through
`load`, `load_source`, `Effect`, `compile_file` and `EffectSource.from_file`; the CLI's `-I ""`
is refused with exit 1, not a traceback.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from shaderkit.api import Effect, load, load_source
from shaderkit.commands import main
from shaderkit.compiler import compile_file
from shaderkit.diagnostics import ShaderkitError
from shaderkit.variants.build import EffectSource

MAIN = '''from helpers import f


class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2


@fragment
def fs(v: V) -> vec4:
    return vec4(f(v.uv.x))
'''


@pytest.fixture
def tree(tmp_path: Path) -> tuple[Path, Path]:
    lib = tmp_path / "lib"
    lib.mkdir()
    (lib / "helpers.py").write_text("def f(x: float) -> float:\n    return x\n")
    src = tmp_path / "src"
    src.mkdir()
    (src / "main.py").write_text(MAIN)
    return src / "main.py", lib


@pytest.mark.parametrize("form", [str, Path, lambda p: [str(p)], lambda p: (Path(p),)])
def test_one_folder_as_a_string_or_path_is_one_search_root(tree, form) -> None:
    main_py, lib = tree
    effect = load(main_py, include=form(lib))
    assert effect.include == [str(lib)]
    assert [e.name for e in effect.entry_points] == ["fs"]
    assert Effect(MAIN, str(main_py), None, form(lib)).include == [str(lib)]
    assert load_source(MAIN, str(main_py), include=form(lib)).include == [str(lib)]
    compile_file(main_py, include=form(lib))
    assert EffectSource.from_file(main_py, form(lib)).include == [str(lib)]


def test_a_root_string_is_not_every_folder_on_the_disk(tree) -> None:
    main_py, lib = tree
    with pytest.raises(ShaderkitError) as e:  # "/" is one folder: helpers.py is not at its top
        load(main_py, include="/")
    assert "E006" not in str(e.value)


@pytest.mark.parametrize("bad", [5, {"lib"}, b"lib", [5], [b"lib"], "", [""], {"dir": "lib"}, "a\0b"])
def test_anything_else_is_refused_naming_the_argument(tree, bad) -> None:
    main_py, _ = tree
    for call in (lambda: load(main_py, include=bad), lambda: load_source(MAIN, "m.py", include=bad),
                 lambda: compile_file(main_py, include=bad), lambda: EffectSource.from_file(main_py, bad)):
        with pytest.raises(ShaderkitError) as e:
            call()
        (d,) = e.value.diagnostics
        assert d.code == "E006" and "include=" in d.message


def test_the_cli_refuses_an_empty_include_folder(tree, capsys) -> None:
    main_py, lib = tree
    assert main(["compile", str(main_py), "-I", str(lib), "--target", "wgsl", "-o", str(lib.parent / "o")]) == 0
    assert main(["compile", str(main_py), "-I", "", "--target", "wgsl", "-o", str(lib.parent / "o2")]) == 1
    err = capsys.readouterr().err
    assert "E006" in err and "Traceback" not in err
