"""Scene files (TOML): parse, check every key and value, resolve every reference.

`load_scene(path)` returns a `Scene` (shaderkit.render.model) or raises `ShaderkitError` with
one diagnostic per independent mistake, each at the key's line in the TOML file (found by
`Locator`, since tomllib keeps no positions). Effects are compiled here, so an unknown uniform,
option or texture is caught before anything is drawn. The format is in docs/render.md.

Codes: E801 TOML syntax, E802 unknown key, E803 wrong value type, E804 missing key,
E805 unknown effect / unreadable file, E806 effect does not compile, E807 unknown uniform,
option or texture, E808 bad entry point, E809 unknown object / target / pass / light / camera,
E810 a duplicate name, E811 a bad timeline.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Any

from shaderkit.diagnostics import Diagnostic, ShaderkitError, Span
from shaderkit.ir.types import Kind, Scalar, Vector
from shaderkit.render.model import SCREEN, Camera, Light, Pass, RenderSettings, Scene, SceneObject, Target, Timeline
from shaderkit.render.objects import ObjectChecker
from shaderkit.render.report import KeyPath
from shaderkit.render.schema import (
    CAMERA_KEYS,
    LIGHT_KEYS,
    PASS_KEYS,
    RENDER_KEYS,
    TARGET_KEYS,
    TIMELINE_KEYS,
    TOP_KEYS,
    TRANSFORM_CHANNELS,
    Conv,
    scale,
    vec3,
)
from shaderkit.render.timeline import Track
from shaderkit.render.values import BadValue, as_float, as_uniform, describe, did_you_mean

__all__ = ["load_scene", "parse_scene"]


MAX_SCENE_BYTES = 16 << 20  # a scene is a few kB of TOML; anything this large is not one


def load_scene(path: str | Path, *, allow_outside: bool = False) -> Scene:
    """Read and check the scene at `path`. The files it names must lie in the scene's folder
    (or the bundled library) unless `allow_outside` (docs/render.md, "Paths")."""
    p = Path(path)
    return parse_scene(_read_scene_text(p), p, allow_outside=allow_outside)


def _read_scene_text(p: Path) -> str:
    """The scene's text: UTF-8 (a BOM is skipped, as Python does), never a raw decode error."""
    def fail(why: str) -> ShaderkitError:
        return ShaderkitError([Diagnostic("E805", f"cannot read scene `{p}`: {why}", Span(str(p), 0, 0, 0, 0))])

    try:
        if p.exists() and not p.is_file():  # a folder, a FIFO (reading one would wait forever), a device
            raise fail("not a regular file")
        if p.stat().st_size > MAX_SCENE_BYTES:
            raise fail(f"{p.stat().st_size} bytes is too large for a scene file (limit {MAX_SCENE_BYTES >> 20} MiB)")
        data = p.read_bytes()
    except OSError as e:
        raise fail(e.strerror or str(e)) from None
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise fail("it is UTF-16 text; scene files are UTF-8 (TOML): save it as UTF-8")
    if b"\0" in data:
        raise fail("it is a binary file, not TOML text")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        raise fail(f"it is not UTF-8 text (an invalid byte on line {line}); scene files are UTF-8 (TOML)") from None


def parse_scene(text: str, path: str | Path = "scene.toml", *, allow_outside: bool = False) -> Scene:
    return _Builder(text, Path(path), allow_outside).build()


class _Builder(ObjectChecker):
    def build(self) -> Scene:
        try:
            doc = tomllib.loads(self.text)
        except tomllib.TOMLDecodeError as e:
            raise ShaderkitError([self._syntax(e)]) from None
        for k in doc:
            if k not in TOP_KEYS:
                self.error("E802", (k,), "unknown top-level key", did_you_mean(k, TOP_KEYS),
                           [f"allowed: {', '.join(TOP_KEYS)}"])
        settings = self.render_settings(doc.get("render", {}))
        camera = self.camera(doc.get("camera", {}), ("camera",), Camera())
        cameras = self.named_cameras(doc.get("cameras", {}), camera)
        lights = self.lights(doc)
        targets = self.targets(doc)
        objects = self.objects(doc, targets, lights)
        passes = self.passes(doc, settings, targets, objects, cameras, camera)
        self.placement(doc, objects, passes)
        timelines = self.timelines(doc, objects)
        if self.diags:
            raise ShaderkitError(self.diags)
        scene = Scene(self.path, settings, camera, lights, objects, targets, passes, timelines)
        scene.feedback = _feedback_targets(scene)
        _auto_mipmaps(scene, doc)
        return scene

    def _syntax(self, e: tomllib.TOMLDecodeError) -> Diagnostic:
        m = re.search(r"\(at line (\d+), column (\d+)\)", str(e))
        if m:
            line, col = int(m.group(1)), int(m.group(2))
        else:  # "(at end of document)": the last non-blank line
            lines = self.text.rstrip().splitlines()
            line, col = len(lines), len(lines[-1]) + 1 if lines else 1
        msg = re.sub(r"\s*\(at (line \d+, column \d+|end of document)\)", "", str(e)) or "invalid TOML"
        return Diagnostic("E801", f"TOML syntax: {msg}", Span(str(self.path), line, col, line, col + 1))

    def render_settings(self, t: Any) -> RenderSettings:
        v = self.keys(t, ("render",), RENDER_KEYS)
        d = RenderSettings()
        return RenderSettings(v.get("size", d.size), v.get("msaa", d.msaa), v.get("time", d.time),
                              v.get("background", d.background), v.get("ambient", d.ambient))

    def camera(self, t: Any, at: KeyPath, base: Camera) -> Camera:
        v = self.keys(t, at, CAMERA_KEYS)
        return Camera(**{k: v.get(k, getattr(base, k)) for k in CAMERA_KEYS})

    def named_cameras(self, t: Any, main: Camera) -> dict[str, Camera]:
        if not isinstance(t, dict):
            self.error("E803", ("cameras",), f"expected a table of cameras ([cameras.NAME]), got {describe(t)}")
            return {}
        return {name: self.camera(c, ("cameras", name), main) for name, c in t.items()}

    def lights(self, doc: dict) -> list[Light]:
        out: list[Light] = []
        for at, row in self.rows(doc, "lights"):
            v = self.keys(row, at, LIGHT_KEYS, required=("position",))
            name = v.get("name", f"light{at[1]}")
            if any(x.name == name for x in out):
                self.error("E810", (*at, "name"), f"a second light named `{name}`")
            k = v.get("intensity", 1.0)
            color = tuple(c * k for c in v.get("color", (1.0, 1.0, 1.0)))
            out.append(Light(name, v.get("position", (0.0, 0.0, 0.0)), color, v.get("falloff")))  # type: ignore
        return out

    def targets(self, doc: dict) -> dict[str, Target]:
        out: dict[str, Target] = {}
        for at, row in self.rows(doc, "targets"):
            v = self.keys(row, at, TARGET_KEYS, required=("name", "width", "height"))
            name = v.get("name")
            if name is None:
                continue
            if name == SCREEN:
                self.error("E810", (*at, "name"), f"`{SCREEN}` is the output picture; name the target otherwise")
                continue
            if name in out:
                self.error("E810", (*at, "name"), f"a second target named `{name}`")
            mip = v.get("mipmaps", "auto")
            out[name] = Target(name, v.get("width", 1), v.get("height", 1), v.get("format", "rgba8"),
                               mip if isinstance(mip, bool) else False, v.get("msaa", 0))
        return out

    # -- objects
    def passes(self, doc: dict, settings: RenderSettings, targets: dict[str, Target], objects: list[SceneObject],
               cameras: dict[str, Camera], main: Camera) -> list[Pass]:
        rows = self.rows(doc, "passes")
        if not rows:
            return [Pass(0, "main", SCREEN, settings.background)]
        out: list[tuple[float, Pass]] = []
        object_names = [o.name for o in objects]
        for at, row in rows:
            v = self.keys(row, at, PASS_KEYS)
            name = v.get("name", f"pass{at[1]}")
            if any(p.name == name for _, p in out):
                self.error("E810", (*at, "name"), f"a second pass named `{name}`")
            target = v.get("target", SCREEN)
            if target != SCREEN and target not in targets:
                self.error("E809", (*at, "target"), f"unknown target `{target}`",
                           did_you_mean(target, [*targets, SCREEN]), [f"targets: {', '.join([SCREEN, *targets])}"])
            for key in ("objects", "exclude"):
                for i, n in enumerate(v.get(key) or []):
                    if n not in object_names:
                        self.error("E809", (*at, key, i), f"unknown object `{n}`", did_you_mean(n, object_names))
            camera = None
            if "camera" in v:
                raw = v["camera"]
                if isinstance(raw, str):
                    camera = cameras.get(raw)
                    if camera is None:
                        self.error("E809", (*at, "camera"), f"unknown camera `{raw}`", did_you_mean(raw, cameras),
                                   [f"cameras: {', '.join(cameras) or 'none (declare them with [cameras.NAME])'}"])
                else:
                    camera = self.camera(raw, (*at, "camera"), main)
            clear = v.get("clear", settings.background if target == SCREEN else (0.0, 0.0, 0.0, 1.0))
            p = Pass(at[1], name, target, clear, v.get("objects"), v.get("exclude", []), camera,  # type: ignore
                     v.get("iterations", 1))
            out.append((v.get("order", float(at[1])), p))
        named = all(p.target == SCREEN or p.target in targets for _, p in out)
        if named and not any(p.target == SCREEN for _, p in out):
            self.error("E804", ("passes",), f"no pass draws to `{SCREEN}` (the output picture)")
        return [p for _, p in sorted(out, key=lambda x: x[0])]  # stable: equal orders keep file order

    def placement(self, doc: dict, objects: list[SceneObject], passes: list[Pass]) -> None:
        """An object's `pass` / `passes` must name passes that exist."""
        names = [p.name for p in passes]
        rows = doc.get("objects", [])
        for o in objects:
            row = rows[o.index] if o.index < len(rows) and isinstance(rows[o.index], dict) else {}
            for key in ("pass", "passes"):
                given = row.get(key)
                if not (isinstance(given, str) or isinstance(given, list) and all(isinstance(n, str) for n in given)):
                    continue  # absent, or a bad value already reported
                for i, n in enumerate([given] if isinstance(given, str) else given):
                    if n not in names:
                        at: KeyPath = ("objects", o.index, key)
                        if not isinstance(given, str):
                            at = (*at, i)
                        self.error("E809", at, f"unknown pass `{n}`", did_you_mean(n, names),
                                   [f"passes: {', '.join(names)}"])

    def timelines(self, doc: dict, objects: list[SceneObject]) -> list[Timeline]:
        out: list[Timeline] = []
        by_name = {o.name: o for o in objects}
        for at, row in self.rows(doc, "timelines"):
            v = self.keys(row, at, TIMELINE_KEYS, required=("object", "channel", "keys"))
            obj, channel = by_name.get(v.get("object", "")), v.get("channel")
            if "object" in v and obj is None:
                self.error("E809", (*at, "object"), f"unknown object `{v['object']}`",
                           did_you_mean(v["object"], by_name))
            if obj is None or channel is None or "keys" not in v:
                continue
            conv = self.channel(obj, channel, (*at, "channel"))
            if conv is None:
                continue
            keys = self.track_keys(v["keys"], (*at, "keys"), conv)
            if keys is None:
                continue
            out.append(Timeline(obj.name, channel, Track.of(keys, v.get("ease", "linear"))))
        return out

    def channel(self, obj: SceneObject, channel: str, at: KeyPath) -> Conv | None:
        if channel in TRANSFORM_CHANNELS:
            return scale if channel == "transform.scale" else vec3
        if channel.startswith("uniform."):
            name = channel.split(".", 1)[1]
            hit = obj.use.fields.get(name)
            if hit is None:
                self.error("E807", at, f"unknown uniform `{name}` for effect `{obj.use.name}`",
                           did_you_mean(name, obj.use.fields),
                           [f"uniforms of {obj.use.name}: {', '.join(obj.use.fields)}"])
                return None
            t = hit[1].type
            if not (isinstance(t, (Scalar, Vector)) and t.kind is Kind.FLOAT):
                self.error("E811", at, f"uniform `{name}` is a {t.name}: only float uniforms and vectors can be keyed")
                return None
            return lambda raw: as_uniform(raw, t)
        choices = [*TRANSFORM_CHANNELS, *(f"uniform.{n}" for n in obj.use.fields)]
        self.error("E811", at, f'unknown channel "{channel}"', did_you_mean(channel, choices),
                   ['channels: "transform.translate", "transform.rotate", "transform.scale", "uniform.NAME"'])
        return None

    def track_keys(self, raw: Any, at: KeyPath, conv: Conv) -> list[tuple[float, Any]] | None:
        if not isinstance(raw, list) or not raw:
            self.error("E811", at, f"expected a list of [t, value] keys, got {describe(raw)}")
            return None
        keys: list[tuple[float, Any]] = []
        for i, k in enumerate(raw):
            if not isinstance(k, list) or len(k) != 2:
                self.error("E811", (*at, i), f"a key is [t, value], got {describe(k)}")
                return None
            try:
                t = as_float(k[0])
            except BadValue as e:
                self.error("E803", (*at, i, 0), f"key time: {e}")
                return None
            try:
                value = conv(k[1])
            except BadValue as e:
                self.error("E803", (*at, i, 1), f"key value: {e}")
                return None
            if keys and t <= keys[-1][0]:
                self.error("E811", (*at, i, 0), f"key times must increase: {t:g} follows {keys[-1][0]:g}")
                return None
            keys.append((t, value))
        return keys


def _feedback_targets(scene: Scene) -> set[str]:
    """Targets some pass draws into while an object of that pass samples them."""
    out = set()
    for p in scene.passes:
        if p.target == SCREEN:
            continue
        for o in scene.members(p):
            if any(s.kind == "target" and s.name == p.target for s in o.textures.values()):
                out.add(p.target)
    return out


def _auto_mipmaps(scene: Scene, doc: dict) -> None:
    """`mipmaps = "auto"` (the default): a chain when some effect samples the target with an
    implicit or non-zero LOD (`sample`, `sample_lod(t, uv, lod)` with lod not the constant 0)."""
    from shaderkit.render.lod import textures_needing_mips

    explicit = {r.get("name"): r.get("mipmaps", "auto") for r in doc.get("targets", []) if isinstance(r, dict)}
    for name, t in list(scene.targets.items()):
        if explicit.get(name, "auto") != "auto":
            continue
        users = [(o, tex) for o in scene.objects for tex, s in o.textures.items()
                 if s.kind == "target" and s.name == name]
        needs = any(tex in textures_needing_mips(o.use.effect.program, (o.use.vertex, o.use.fragment))
                    for o, tex in users)
        if needs:
            scene.targets[name] = Target(t.name, t.width, t.height, t.format, True, t.msaa)
