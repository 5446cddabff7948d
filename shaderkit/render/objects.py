"""Checking `[[objects]]`: the mesh, the effect (compiled here, once per variant), its entry
points, options, uniforms and textures. Part of the scene builder (`shaderkit.render.scene`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from shaderkit.check.options import coerce_option_value
from shaderkit.diagnostics import ShaderkitError
from shaderkit.ir.nodes import Stage
from shaderkit.render.compiled import CompiledEffect, compile_effect
from shaderkit.render.geometry import vertex_inputs
from shaderkit.render.model import SCREEN, EffectUse, Light, MeshSpec, SceneObject, Target, TextureSource, Transform
from shaderkit.render.procedural import GENERATORS
from shaderkit.render.report import KeyPath, Reporter
from shaderkit.render.schema import BUNDLED_LIBRARY, MESH_PARAMS, OBJECT_KEYS
from shaderkit.render.values import BadValue, as_uniform, describe, did_you_mean

__all__ = ["ObjectChecker"]


def _inside(p: Path, root: Path) -> bool:
    """`p` (symbolic links followed) lies in folder `root`."""
    return p.resolve().is_relative_to(root.resolve())


class ObjectChecker(Reporter):
    def __init__(self, text: str, path: Path, allow_outside: bool = False):
        super().__init__(text, path)
        self.allow_outside = allow_outside
        self.effects: dict[tuple, CompiledEffect | None] = {}

    def objects(self, doc: dict, targets: dict[str, Target], lights: list[Light]) -> list[SceneObject]:
        out: list[SceneObject] = []
        names: set[str] = set()
        for at, row in self.rows(doc, "objects"):
            kind = row.get("mesh") if "mesh" in row else ("obj" if "obj" in row else None)
            if kind is not None and (not isinstance(kind, str) or kind not in MESH_PARAMS):
                kind = "?"  # a bad `mesh` value (reported by `keys`): accept every mesh's parameters
            if kind == "?":
                params = {k: c for ps in MESH_PARAMS.values() for k, c in ps.items()}
            else:
                params = MESH_PARAMS.get(kind or "", {})
            allowed = {**OBJECT_KEYS, **params}

            def other_mesh(k: str, kind: str | None = kind) -> str | None:
                owners = [m for m, ps in MESH_PARAMS.items() if k in ps]
                return f"`{k}` is a parameter of mesh {' / '.join(owners)}, not {kind}" if owners else None

            v = self.keys(row, at, allowed, required=("effect",), extra_hint=other_mesh)
            name = v.get("name", f"object{at[1]}")
            if name in names:
                self.error("E810", (*at, "name"), f"a second object named `{name}`")
            names.add(name)
            mesh = self.mesh(row, v, at, kind)
            use = self.effect_use(v, at) if "effect" in v else None
            if use is None:
                continue
            uniforms = self.uniforms(v.get("uniforms", {}), (*at, "uniforms"), use)
            textures = self.textures(v.get("textures", {}), (*at, "textures"), use, targets)
            light = v.get("light")
            if light is not None and light not in {x.name for x in lights}:
                self.error("E809", (*at, "light"), f"unknown light `{light}`",
                           did_you_mean(light, [x.name for x in lights]))
            passes = (v.get("pass") or []) + (v.get("passes") or []) if ("pass" in v or "passes" in v) else None
            for t in v.get("targets") or []:
                if t != SCREEN and t not in targets:
                    self.error("E809", (*at, "targets"), f"unknown target `{t}`", did_you_mean(t, [*targets, SCREEN]))
            if mesh is None:
                continue  # reported; the rest of the object was still checked
            tr = Transform(v.get("translate", (0.0, 0.0, 0.0)), v.get("rotate", (0.0, 0.0, 0.0)),
                           v.get("scale", (1.0, 1.0, 1.0)))
            out.append(SceneObject(at[1], name, mesh, tr, use, uniforms, textures, light, passes,  # type: ignore
                                   v.get("targets"), v.get("visible", True)))
        return out

    def mesh(self, row: dict, v: dict, at: KeyPath, kind: str | None) -> MeshSpec | None:
        if "mesh" in row and "obj" in row:
            self.error("E803", (*at, "obj"), "give either `mesh` or `obj`, not both")
            return None
        if kind is None:
            self.error("E804", at, "missing key `mesh` (sphere, cube, plane, blob) or `obj` (a file)")
            return None
        if kind == "?":
            return None  # the bad `mesh` value is already reported
        params = tuple(sorted((k, v[k]) for k in MESH_PARAMS[kind] if k in v))
        if kind != "obj":
            return MeshSpec(kind, params)
        if "obj" not in v:
            return None
        p = self.resolve(v["obj"], (*at, "obj"))
        if p is None:
            return None
        if not p.is_file():
            self.error("E805", (*at, "obj"), f"no such file `{v['obj']}`", notes=[f"looked for {p}"])
            return None
        from shaderkit.meshes import ObjError, load_obj

        try:
            m = load_obj(p)
        except OSError as e:
            self.error("E805", (*at, "obj"), f"cannot read OBJ `{v['obj']}`: {e.strerror or e}")
            return None
        except ObjError as e:  # names the file and line, never echoes the file's text
            self.error("E805", (*at, "obj"), f"bad OBJ file: {e}")
            return None
        if len(m["indices"]) == 0:
            self.error("E805", (*at, "obj"), f"OBJ `{v['obj']}` has no faces")
            return None
        return MeshSpec("obj", (), p)

    def resolve(self, rel: str, at: KeyPath) -> Path | None:
        """The file a scene names: relative to the scene's folder, where `library/...` falls
        back to the bundled library. Absolute paths and paths that leave the folder (`..`, a
        symbolic link out) are refused unless `allow_outside`: a scene from somewhere else
        must not make shaderkit read the machine's other files. Reported; None when refused."""
        if not rel or "\0" in rel:
            self.error("E805", at, "a file name must be a non-empty path without NUL bytes")
            return None
        given = Path(rel)
        root = self.path.parent
        p = given if given.is_absolute() else root / given
        if not given.is_absolute() and not p.exists() and given.parts[:1] == ("library",):
            bundled = BUNDLED_LIBRARY.joinpath(*given.parts[1:])
            if bundled.exists() and _inside(bundled, BUNDLED_LIBRARY):
                return bundled
        if not self.allow_outside and not _inside(p, root):
            where = "an absolute path" if given.is_absolute() else "outside the scene's folder"
            self.error("E805", at, f"`{rel}` is {where}",
                       "name files relative to the scene's folder, or render with --allow-outside-paths "
                       "(load_scene(..., allow_outside=True)) if you trust this scene",
                       [f"the scene's folder: {root.resolve()}"])
            return None
        return p

    def load_effect(self, path: Path, at: KeyPath) -> CompiledEffect | None:
        key = (str(path.resolve()), ())
        if key in self.effects:
            return self.effects[key]
        effect: CompiledEffect | None = None
        try:
            effect = compile_effect(path)
        except ShaderkitError as e:
            self.error("E806", (*at, "effect"), f"effect `{path}` does not compile (its errors follow)")
            self.diags.extend(e.diagnostics)
        self.effects[key] = effect
        return effect

    def effect_use(self, v: dict, at: KeyPath) -> EffectUse | None:
        rel = v["effect"]
        path = self.resolve(rel, (*at, "effect"))
        if path is None:
            return None
        if not path.is_file():
            hint = None
            if not rel.endswith(".py"):
                hint = f'effects are .py files, e.g. "library/{Path(rel).stem}.py"'
            elif Path(rel).parts[:1] == ("library",):
                hint = did_you_mean(Path(rel).name, [p.name for p in BUNDLED_LIBRARY.glob("*.py")])
            looked = [str(path)]
            if Path(rel).parts[:1] == ("library",):
                looked.append(str(BUNDLED_LIBRARY.joinpath(*Path(rel).parts[1:])))
            self.error("E805", (*at, "effect"), f"unknown effect `{rel}` (no such file)", hint,
                       [f"looked for {' and '.join(looked)}"])
            return None
        if path.suffix != ".py":  # (an effect's diagnostics quote its lines: only effect files)
            self.error("E805", (*at, "effect"), f"`{rel}` is not an effect: effects are .py files",
                       f'e.g. "library/{Path(rel).stem}.py"')
            return None
        base = self.load_effect(path, at)
        if base is None:
            return None
        # with bad options, keep checking the rest against the default variant (the scene
        # fails anyway, but every independent mistake is reported at once)
        effect = self.with_options(base, v.get("options", {}), (*at, "options")) or base
        vs, fs = self.entries(effect, v.get("entry"), (*at, "entry"))
        if vs is None or fs is None:
            return None
        try:
            vertex_inputs(effect.program, vs)
        except ValueError as e:
            self.error("E808", (*at, "entry" if "entry" in v else "effect"), str(e))
            return None
        fields = {f.name: (b, f) for b in effect.program.uniforms for f in b.fields}
        return EffectUse(effect, vs, fs, fields)

    def with_options(self, base: CompiledEffect, opts: dict, at: KeyPath) -> CompiledEffect | None:
        if not opts:
            return base
        decls = base.option_decls
        values: dict[str, object] = {}
        ok = True
        for k, raw in opts.items():
            d = decls.get(k)
            if d is None:
                self.error("E807", (*at, k), f"unknown option for effect `{base.name}`",
                           did_you_mean(k, decls), [f"options of {base.name}: {', '.join(decls) or 'none'}"])
                ok = False
                continue
            try:
                values[k] = coerce_option_value(raw, d.type, d.choices)
            except ValueError as e:
                self.error("E803", (*at, k), f"bad value for option {k}: {e}")
                ok = False
        if not ok:
            return None
        key = (str(Path(base.path).resolve()), tuple(sorted(values.items())))
        if key not in self.effects:
            try:
                self.effects[key] = compile_effect(Path(base.path), values)
            except ShaderkitError as e:
                self.error("E806", at, f"effect `{base.name}` does not compile with these options (errors follow)")
                self.diags.extend(e.diagnostics)
                self.effects[key] = None
        return self.effects[key]

    def entries(self, effect: CompiledEffect, raw: Any, at: KeyPath) -> tuple[str | None, str | None]:
        eps = effect.program.entry_points
        by_stage = {s: [e.name for e in eps if e.stage is s] for s in (Stage.VERTEX, Stage.FRAGMENT)}
        chosen: dict[Stage, str] = {}
        if raw is not None:
            names: list[Any] = []
            if isinstance(raw, str):
                names = [raw]
            elif isinstance(raw, list):
                names = raw
            elif isinstance(raw, dict):
                for k in raw:
                    if k not in ("vertex", "fragment"):
                        self.error("E802", (*at, k), "unknown key", did_you_mean(k, ("vertex", "fragment")),
                                   ["allowed here: vertex, fragment"])
                names = [raw[k] for k in ("vertex", "fragment") if k in raw]
            else:
                self.error("E803", at, f"expected an entry name, a list of names or a table, got {describe(raw)}")
                return None, None
            for n in names:
                e = next((e for e in eps if e.name == n), None) if isinstance(n, str) else None
                if e is None or e.stage is Stage.COMPUTE:
                    allv = by_stage[Stage.VERTEX] + by_stage[Stage.FRAGMENT]
                    self.error("E808", at, f"effect `{effect.name}` has no vertex or fragment entry {describe(n)}",
                               did_you_mean(str(n), allv), [f"entry points: {', '.join(allv)}"])
                    return None, None
                chosen[e.stage] = e.name
        out: list[str | None] = []
        for stage in (Stage.VERTEX, Stage.FRAGMENT):
            if stage in chosen:
                out.append(chosen[stage])
            elif len(by_stage[stage]) == 1:
                out.append(by_stage[stage][0])
            else:
                which = ", ".join(by_stage[stage]) or "none"
                self.error("E808", at if raw is not None else at[:-1],
                           f"effect `{effect.name}` has {stage.value} entries {which}: name one with `entry`"
                           if by_stage[stage] else f"effect `{effect.name}` has no {stage.value} entry point")
                out.append(None)
        return out[0], out[1]

    def uniforms(self, t: dict, at: KeyPath, use: EffectUse) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        for k, raw in t.items():
            hit = use.fields.get(k)
            if hit is None:
                self.error("E807", (*at, k), f"unknown uniform for effect `{use.name}`", did_you_mean(k, use.fields),
                           [f"uniforms of {use.name}: {', '.join(use.fields)}"])
                continue
            try:
                out[k] = as_uniform(raw, hit[1].type)
            except BadValue as e:
                self.error("E803", (*at, k), f"wrong value for uniform `{k}` ({hit[1].type.name}): {e}")
        return out

    def textures(self, t: dict, at: KeyPath, use: EffectUse, targets: dict[str, Target]) -> dict[str, TextureSource]:
        from shaderkit.render.images import ImageError, read_texture

        known = [x.name for x in use.effect.program.textures]
        out: dict[str, TextureSource] = {}
        for k, raw in t.items():
            if k not in known:
                self.error("E807", (*at, k), f"unknown texture for effect `{use.name}`", did_you_mean(k, known),
                           [f"textures of {use.name}: {', '.join(known) or 'none'}"])
                continue
            if not isinstance(raw, str):
                self.error("E803", (*at, k),
                           f'expected "procedural:NAME", "target:NAME" or a file, got {describe(raw)}')
                continue
            if raw.startswith("procedural:"):
                gen = raw.split(":", 1)[1]
                if gen not in GENERATORS:
                    self.error("E807", (*at, k), f"unknown procedural texture `{gen}`", did_you_mean(gen, GENERATORS),
                               [f"procedural textures: {', '.join(GENERATORS)}"])
                    continue
                out[k] = TextureSource("image", raw)
            elif raw.startswith("target:"):
                name = raw.split(":", 1)[1]
                if name not in targets:
                    self.error("E809", (*at, k), f"unknown target `{name}`", did_you_mean(name, targets),
                               [f"targets: {', '.join(targets) or 'none (declare them with [[targets]])'}"])
                    continue
                out[k] = TextureSource("target", name)
            else:
                p = self.resolve(raw, (*at, k))
                if p is None:
                    continue
                if not p.is_file():
                    self.error("E805", (*at, k), f"no such image file `{raw}`", notes=[f"looked for {p}"])
                    continue
                try:
                    img, bits = read_texture(p)
                except ImageError as e:  # the file's name and the problem, never its bytes
                    self.error("E805", (*at, k), f"cannot read image `{raw}`: {e}", notes=[f"looked for {p}"])
                    continue
                out[k] = TextureSource("image", str(p), img, bits)
        for name in known:
            out.setdefault(name, TextureSource("image", "procedural:white"))
        return out

    # -- passes and timelines
