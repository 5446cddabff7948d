"""One frame, planned without a graphics API: what each pass draws, in which order, with
which uniform values. Both renderers (GL, WebGPU) execute the same plan, so they agree on
everything but rasterisation, and the ordering rules are testable on their own.

Order inside a pass: queue `background`, `geometry`, `transparent`, `overlay`. Opaque queues
are drawn front to back (early depth rejection skips hidden fragments, which matters on a
software rasteriser); transparent and overlay back to front, by the distance from the camera
to the object's origin; ties keep the file order, so an outline listed after its object is
drawn after it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from shaderkit.ir.types import Kind, Matrix, Scalar, Type, Vector
from shaderkit.render.model import SCREEN, Camera, Light, Pass, Scene, SceneObject, TextureSource, Transform
from shaderkit.render.transforms import to_uniform, trs

__all__ = ["QUEUES", "Draw", "PassPlan", "PingPong", "object_states", "plan_frame"]

QUEUES = {"background": 0, "geometry": 1, "transparent": 2, "overlay": 3}


@dataclass
class Draw:
    obj: SceneObject
    values: dict[str, dict[str, np.ndarray]]  # uniform block -> field -> canonical value
    textures: dict[str, TextureSource]
    distance: float


@dataclass
class PassPlan:
    pass_: Pass
    size: tuple[int, int]  # (width, height) of what it draws into
    camera: Camera
    draws: list[Draw]


@dataclass
class ObjectState:
    transform: Transform
    uniforms: dict[str, np.ndarray]  # explicit + timeline values


def object_states(scene: Scene, t: float) -> dict[str, ObjectState]:
    """Every object's transform and explicit uniforms at time `t`, timelines applied."""
    states = {o.name: ObjectState(o.transform, dict(o.uniforms)) for o in scene.objects}
    for tl in scene.timelines:
        st = states[tl.object]
        value = tl.track.at(t)
        if tl.channel.startswith("transform."):
            part = tl.channel.split(".", 1)[1]
            v = tuple(float(x) for x in np.broadcast_to(value, (3,)))
            st.transform = replace(st.transform, **{part: v})
        else:
            st.uniforms[tl.channel.split(".", 1)[1]] = value
    return states


def _light_for(scene: Scene, obj: SceneObject, where: np.ndarray) -> Light | None:
    if obj.light is not None:
        return next(x for x in scene.lights if x.name == obj.light)
    if not scene.lights:
        return None
    return min(scene.lights, key=lambda x: float(np.sum((np.asarray(x.position) - where) ** 2)))


def _fits(t: Type, value: np.ndarray) -> bool:
    """A built-in (all float) fills a field of the same name only if the types agree."""
    if isinstance(t, Matrix):
        return value.shape == (t.size, t.size)
    if isinstance(t, Vector):
        return t.kind is Kind.FLOAT and value.shape == (t.size,)
    return isinstance(t, Scalar) and t.kind is Kind.FLOAT and value.shape == ()


def _default(value: object) -> np.ndarray:
    return np.asarray(value if value is not None else 0.0, np.float64)


def draw_values(scene: Scene, obj: SceneObject, state: ObjectState, camera: Camera, aspect: float,
                t: float) -> dict[str, dict[str, np.ndarray]]:
    """Uniform values for one draw: field defaults, then the built-ins the effect declares,
    then the object's own `uniforms` and timelines (an explicit value always wins)."""
    model = trs(state.transform.translate, state.transform.rotate, state.transform.scale)
    light = _light_for(scene, obj, np.asarray(state.transform.translate))
    builtin: dict[str, np.ndarray] = {
        "model": to_uniform(model), "view": to_uniform(camera.view()), "proj": to_uniform(camera.proj(aspect)),
        "camera_pos": np.asarray(camera.position), "time": np.asarray(t),
    }
    if light is not None:
        builtin["light_pos"] = np.asarray(light.position)
        builtin["light_color"] = np.asarray(light.color)
        if light.falloff is not None:
            builtin["light_falloff"] = np.asarray(light.falloff)
    if scene.settings.ambient is not None:
        builtin["ambient"] = np.asarray(scene.settings.ambient)
    out: dict[str, dict[str, np.ndarray]] = {}
    for block in obj.use.effect.program.uniforms:
        vals: dict[str, np.ndarray] = {}
        for f in block.fields:
            v = _default(f.default)
            b = builtin.get(f.name)
            if b is not None and _fits(f.type, np.asarray(b)):
                v = np.asarray(b)
            if f.name in state.uniforms:
                v = state.uniforms[f.name]
            vals[f.name] = v
        out[block.name] = vals
    return out


def _sort(draws: list[Draw]) -> list[Draw]:
    def key(d: Draw) -> tuple[int, float]:
        q = QUEUES.get(d.obj.use.effect.program.render_state.queue, 1)
        back_to_front = q >= QUEUES["transparent"] or d.obj.transparent
        return (max(q, 2) if d.obj.transparent else q, -d.distance if back_to_front else d.distance)

    return sorted(draws, key=key)  # stable: ties keep the file order


def plan_frame(scene: Scene, t: float, screen: tuple[int, int]) -> list[PassPlan]:
    states = object_states(scene, t)
    plans = []
    for p in scene.passes:
        size = screen if p.target == SCREEN else (scene.targets[p.target].width, scene.targets[p.target].height)
        camera = p.camera or scene.camera
        eye = np.asarray(camera.position)
        draws = []
        for obj in scene.members(p):
            st = states[obj.name]
            values = draw_values(scene, obj, st, camera, size[0] / size[1], t)
            dist = float(np.linalg.norm(np.asarray(st.transform.translate) - eye))
            draws.append(Draw(obj, values, obj.textures, dist))
        plans.append(PassPlan(p, size, camera, _sort(draws)))
    return plans


class PingPong:
    """Which copy of each target a pass reads and which it writes.

    A target holds its latest finished picture in slot `current`. A pass drawing into an
    ordinary target overwrites that slot (nothing samples it meanwhile); a pass drawing into
    a feedback target (one its own objects sample) writes the other slot while reads see the
    current one, i.e. last frame's picture, and the slots swap when the pass ends. So a
    camera filming the monitor that shows it sees the monitor as it was one step earlier.
    """

    def __init__(self, names: list[str], feedback: set[str]):
        self.current = {n: 0 for n in names}
        self.feedback = set(feedback)

    def read(self, name: str) -> int:
        return self.current[name]

    def write(self, name: str) -> int:
        c = self.current[name]
        return 1 - c if name in self.feedback else c

    def finish(self, name: str) -> None:
        if name in self.feedback:
            self.current[name] = 1 - self.current[name]
