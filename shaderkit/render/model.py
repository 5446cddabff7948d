"""The scene model: what a checked scene file says, with every reference resolved.

`shaderkit.render.scene.load_scene` builds these from TOML; the frame planner and both
renderers only read them. Nothing here touches a graphics API.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from shaderkit.ir.nodes import UniformBlock, UniformField
from shaderkit.render.compiled import CompiledEffect
from shaderkit.render.timeline import Track
from shaderkit.render.transforms import look_at, perspective

__all__ = ["SCREEN", "Camera", "EffectUse", "Light", "MeshSpec", "Pass", "RenderSettings", "Scene", "SceneObject",
           "Target", "TextureSource", "Timeline", "Transform"]

SCREEN = "screen"  # the pass target that is the output picture

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Camera:
    position: Vec3 = (0.0, 1.5, 5.0)
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    fov_y: float = 50.0  # degrees, vertical
    near: float = 0.05
    far: float = 100.0

    def view(self) -> np.ndarray:
        return look_at(self.position, self.target, self.up)

    def proj(self, aspect: float) -> np.ndarray:
        return perspective(self.fov_y, aspect, self.near, self.far)


@dataclass(frozen=True)
class Light:
    name: str
    position: Vec3
    color: Vec3  # already multiplied by the intensity
    falloff: float | None = None  # fed to `light_falloff` when set


@dataclass(frozen=True)
class MeshSpec:
    kind: str  # sphere | cube | plane | blob | obj
    params: tuple[tuple[str, object], ...] = ()
    path: Path | None = None  # for obj


@dataclass(frozen=True)
class Transform:
    translate: Vec3 = (0.0, 0.0, 0.0)
    rotate: Vec3 = (0.0, 0.0, 0.0)  # Euler degrees, x then y then z
    scale: Vec3 = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class TextureSource:
    kind: str  # "image" (procedural or file) | "target"
    name: str  # "procedural:noise", a file path, or the target's name
    image: np.ndarray | None = field(default=None, compare=False, hash=False)
    bits: int = 8  # of the file's channels: 16-bit files are uploaded at 16 bits


@dataclass
class EffectUse:
    """One compiled effect variant and the entry pair an object draws with."""

    effect: CompiledEffect
    vertex: str
    fragment: str
    fields: dict[str, tuple[UniformBlock, UniformField]]  # every uniform field by name

    @property
    def name(self) -> str:
        return self.effect.name


@dataclass
class SceneObject:
    index: int
    name: str
    mesh: MeshSpec
    transform: Transform
    use: EffectUse
    uniforms: dict[str, np.ndarray]  # explicit values, canonical (see values.as_uniform)
    textures: dict[str, TextureSource]
    light: str | None = None  # a light's name; None = the nearest
    passes: list[str] | None = None  # placement filters (None = any)
    targets: list[str] | None = None
    visible: bool = True

    @property
    def transparent(self) -> bool:
        return self.use.effect.program.render_state.queue in ("transparent", "overlay") \
            or self.use.effect.program.render_state.blend != "opaque"


@dataclass(frozen=True)
class Target:
    name: str
    width: int
    height: int
    format: str = "rgba8"  # rgba8 | rgba16f | rgba32f
    mipmaps: bool = False  # regenerate the mip chain after each pass that draws into it
    msaa: int = 0


@dataclass
class Pass:
    index: int
    name: str
    target: str  # SCREEN or a target's name
    clear: tuple[float, float, float, float]
    objects: list[str] | None = None  # None = every object
    exclude: list[str] = field(default_factory=list)
    camera: Camera | None = None  # None = the scene's camera
    iterations: int = 1  # draw the pass this many times per frame (feedback depth)


@dataclass(frozen=True)
class Timeline:
    object: str
    channel: str  # "transform.translate" | "transform.rotate" | "transform.scale" | "uniform.NAME"
    track: Track


@dataclass(frozen=True)
class RenderSettings:
    size: tuple[int, int] = (1280, 720)
    msaa: int = 4
    time: float = 0.0
    background: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    ambient: Vec3 | None = None  # fed to `ambient` when set


@dataclass
class Scene:
    path: Path
    settings: RenderSettings
    camera: Camera
    lights: list[Light]
    objects: list[SceneObject]
    targets: dict[str, Target]
    passes: list[Pass]  # in drawing order
    timelines: list[Timeline]
    feedback: set[str] = field(default_factory=set)  # targets drawn while sampled: ping-pong

    def object(self, name: str) -> SceneObject:
        return next(o for o in self.objects if o.name == name)

    def members(self, p: Pass) -> list[SceneObject]:
        """The objects drawn in pass `p`: both the pass's and the object's filters apply."""
        out = []
        for o in self.objects:
            if not o.visible or o.name in p.exclude:
                continue
            if p.objects is not None and o.name not in p.objects:
                continue
            if o.passes is not None and p.name not in o.passes:
                continue
            if o.targets is not None and p.target not in o.targets:
                continue
            out.append(o)
        return out
