"""Regression: a scene may name any file on the machine, and a diagnostic echoes its first line.

Found by: issue 19, item 4.
Bug: `effect`, `obj` and texture paths were joined to the scene's folder or taken as given when
absolute, so `effect = "/etc/passwd"` was compiled (its first line quoted in the E001 that
followed) and `obj = "../../secret"` was parsed (Python's float() error quoted the line).
What must hold (docs/render.md, "Paths"): files are named relative to the scene's folder;
absolute paths and `..` or symbolic links that leave it are E805 at the key unless
`--allow-outside-paths`; an effect must be a .py file; a bad OBJ or image is reported by its
file name and the problem, never by its content.
"""

from __future__ import annotations

from pathlib import Path

from shaderkit.commands import main

SECRET = "root:x:0:0:TOPSECRET"


def scene(tmp_path: Path, body: str) -> Path:
    d = tmp_path / "scene"
    d.mkdir(exist_ok=True)
    f = d / "s.toml"
    f.write_text('[render]\nsize = [16, 16]\n\n[[objects]]\n' + body)
    return f


def render(f: Path, capsys, *extra: str) -> tuple[int, str]:
    rc = main(["render", str(f), "-o", str(f.parent / "out.png"), *extra])
    return rc, capsys.readouterr().err


def test_absolute_and_escaping_paths_are_refused(tmp_path: Path, capsys) -> None:
    outside = tmp_path / "secret.txt"
    outside.write_text(SECRET + "\n")
    cases = [
        (f'mesh = "cube"\neffect = "{outside}"\n', "objects[0].effect", "is an absolute path"),
        ('mesh = "cube"\neffect = "../secret.txt"\n', "objects[0].effect", "is outside the scene's folder"),
        ('obj = "../secret.txt"\neffect = "library/standard.py"\n', "objects[0].obj", "outside the scene's folder"),
        ('mesh = "cube"\neffect = "library/standard.py"\ntextures = { albedo_map = "../secret.txt" }\n',
         "objects[0].textures.albedo_map", "outside the scene's folder"),
    ]
    for body, key, why in cases:
        f = scene(tmp_path, body)
        rc, err = render(f, capsys)
        assert rc == 1 and f"error[E805]: `{key}`" in err and why in err and "--allow-outside-paths" in err, err
        assert SECRET not in err and not (f.parent / "out.png").exists()


def test_a_symbolic_link_out_of_the_folder_is_refused(tmp_path: Path, capsys) -> None:
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    f = scene(tmp_path, 'obj = "link.obj"\neffect = "library/standard.py"\n')
    (f.parent / "link.obj").symlink_to(tmp_path / "tri.obj")
    rc, err = render(f, capsys)
    assert rc == 1 and "`link.obj` is outside the scene's folder" in err, err
    assert render(f, capsys, "--allow-outside-paths")[0] == 0


def test_the_opt_in_allows_outside_files_but_not_non_effects(tmp_path: Path, capsys) -> None:
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    f = scene(tmp_path, 'obj = "../tri.obj"\neffect = "library/standard.py"\n')
    assert render(f, capsys, "--allow-outside-paths")[0] == 0
    outside = tmp_path / "secret.txt"
    outside.write_text(SECRET + "\n")
    f = scene(tmp_path, f'mesh = "cube"\neffect = "{outside}"\n')
    rc, err = render(f, capsys, "--allow-outside-paths")
    assert rc == 1 and "is not an effect: effects are .py files" in err and SECRET not in err, err


def test_bad_files_inside_are_named_not_quoted(tmp_path: Path, capsys) -> None:
    f = scene(tmp_path, 'obj = "m.obj"\neffect = "library/standard.py"\n')
    (f.parent / "m.obj").write_text(f"v {SECRET} 0 0\n")
    rc, err = render(f, capsys)
    assert rc == 1 and "m.obj:1: `v` holds something that is not a number" in err and SECRET not in err, err
    f = scene(tmp_path, 'mesh = "cube"\neffect = "library/standard.py"\ntextures = { albedo_map = "t.png" }\n')
    (f.parent / "t.png").write_text(SECRET + "\n")
    rc, err = render(f, capsys)
    assert rc == 1 and "cannot read image `t.png`: not an image file" in err and SECRET not in err, err


def test_the_bundled_library_and_scene_relative_files_still_work(tmp_path: Path, capsys) -> None:
    f = scene(tmp_path, 'obj = "meshes/tri.obj"\neffect = "library/standard.py"\n')
    (f.parent / "meshes").mkdir()
    (f.parent / "meshes" / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert render(f, capsys)[0] == 0 and (f.parent / "out.png").exists()
