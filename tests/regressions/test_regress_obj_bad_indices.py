"""Regression: OBJ face index 0 and 2-component normals are accepted.

Found by: issue 19, item 11.
Bug: `load_obj` read index 0 as Python's `vp[0 - 1 if 0 > 0 else 0]`, i.e. the first vertex,
took `vn 0 1` as a 2-vector (NumPy then failed or broadcast later), indexed negative
indices past the start from the end again, and let NaN coordinates, 2-corner faces and
Python's float() messages (which quote the file) through.
What must hold: each is an E805 at the scene's `obj` key naming `file:line` and the problem,
exit status 1, nothing written; a well-formed file (negative indices included) renders.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from shaderkit.commands import main
from shaderkit.meshes import ObjError, load_obj

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"


@pytest.mark.parametrize("text, line, message", [
    (TRI + "f 0 1 2\n", 4, "a face's vertex index is 0 (OBJ indices start at 1"),
    (TRI + "vn 0 1\nf 1//1 2//1 3//1\n", 4, "`vn` needs 3 numbers (x y z), found 2"),
    (TRI + "f -4 2 3\n", 4, "a face's vertex index -4 is out of range (3 vertices defined before it)"),
    (TRI + "f 1 2 4\n", 4, "a face's vertex index 4 is out of range"),
    (TRI + "vt 0 0\nf 1/2 2/1 3/1\n", 5, "a face's texture coordinate index 2 is out of range"),
    ("v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", 1, "`v` holds a number that is not finite in float32"),
    ("v 0 0 1e39\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", 1, "`v` holds a number that is not finite in float32"),
    (TRI + "f 1 2\n", 4, "a face needs at least 3 corners, found 2"),
    (TRI + "f 1.5 2 3\n", 4, "a face's vertex index is not an integer"),
    (TRI + "f 1/1/1/1 2 3\n", 4, "a face corner is not v, v/vt, v//vn or v/vt/vn"),
    ("v 0 0\n", 1, "`v` needs 3 to 7 numbers"),
])
def test_bad_obj_is_E805_with_file_and_line(tmp_path: Path, capsys, text: str, line: int, message: str) -> None:
    (tmp_path / "m.obj").write_text(text)
    f = tmp_path / "s.toml"
    f.write_text('[render]\nsize = [16, 16]\n[[objects]]\nobj = "m.obj"\neffect = "library/standard.py"\n')
    assert main(["render", str(f), "-o", str(tmp_path / "o.png")]) == 1
    err = capsys.readouterr().err
    where = f"{tmp_path / 'm.obj'}:{line}"
    assert f"s.toml:4:1: error[E805]: `objects[0].obj`: bad OBJ file: {where}: {message}" in err, err
    assert not (tmp_path / "o.png").exists()


def test_negative_indices_and_quads_load(tmp_path: Path) -> None:
    (tmp_path / "q.obj").write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf -4//-1 -3//-1 -2//-1 -1//-1\n")
    m = load_obj(tmp_path / "q.obj")
    assert m["indices"].tolist() == [0, 1, 2, 0, 2, 3] and m["normal"].tolist() == [[0, 0, 1]] * 4


def test_binary_obj_is_refused(tmp_path: Path) -> None:
    (tmp_path / "b.obj").write_bytes(b"v 0 0 0\n\xff\xfe\x00")
    with pytest.raises(ObjError, match="not a text file"):
        load_obj(tmp_path / "b.obj")
