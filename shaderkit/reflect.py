"""Reflection: what an engine needs to bind an effect's compiled code, as plain JSON data."""

from __future__ import annotations

from shaderkit.ir.nodes import EntryPoint, Program, Stage
from shaderkit.ir.types import StructType, Type
from shaderkit.version import __version__


def _type_name(t: Type) -> str:
    return t.name


def _fields(st: StructType | None) -> list[dict]:
    if st is None:
        return []
    out = []
    loc = 0
    for f in st.fields:
        item: dict = {"name": f.name, "type": _type_name(f.type)}
        if f.builtin is not None:
            item["builtin"] = f.builtin
        else:
            item["location"] = loc
            loc += 1
        out.append(item)
    return out


def entry_reflection(e: EntryPoint) -> dict:
    inputs = _fields(e.input.type) if e.input is not None and isinstance(e.input.type, StructType) else []
    if e.stage is Stage.VERTEX:
        # vertex attributes are located by field index (no builtins among them)
        inputs = [{"name": f["name"], "type": f["type"], "location": i} for i, f in enumerate(inputs)]
    if e.stage is Stage.FRAGMENT:
        outputs = [{"name": "color", "type": "vec4", "location": 0}]
    elif e.stage is Stage.VERTEX:
        outputs = _fields(e.return_type) if isinstance(e.return_type, StructType) else []
    else:
        outputs = [{"name": "value", "type": _type_name(e.return_type), "buffer": "out_data"}]
    item = {
        "name": e.name,
        "stage": e.stage.value,
        "inputs": inputs,
        "outputs": outputs,
        "uniform_blocks": list(e.uniforms),
        "textures": list(e.textures),
    }
    if e.stage is Stage.COMPUTE:
        item["workgroup_size"] = list(e.workgroup_size)
    return item


def reflect(program: Program) -> dict:
    from shaderkit.backends.wgsl import wgsl_interface_names

    rs = program.render_state
    samplers = wgsl_interface_names(program)["samplers"]
    return {
        "effect": program.effect,
        "source": program.path,
        "compiler": f"shaderkit {__version__}",
        "options": dict(program.options),
        "entry_points": [entry_reflection(e) for e in program.entry_points],
        "uniform_blocks": [
            {
                "name": u.name,
                "instance": u.instance,
                "binding": u.binding,
                "std140_size": u.std140_size,
                "wgsl_size": u.wgsl_size,
                "fields": [
                    {"name": f.name, "type": _type_name(f.type), "default": _jsonable(f.default),
                     "std140_offset": f.std140_offset, "wgsl_offset": f.wgsl_offset}
                    for f in u.fields
                ],
            }
            for u in program.uniforms
        ],
        "textures": [
            {"name": t.name, "filter": t.filter, "wrap": t.wrap, "gl_unit": t.unit, "glsl450_binding": t.vk_binding,
             "wgsl_texture_binding": t.wgsl_texture_binding, "wgsl_sampler_binding": t.wgsl_sampler_binding,
             "wgsl_sampler_name": samplers.get(t.name, f"{t.name}_sampler")}
            for t in program.textures
        ],
        "render_state": {"blend": rs.blend, "depth_test": rs.depth_test, "depth_write": rs.depth_write,
                         "cull": rs.cull, "queue": rs.queue},
        "interface": {
            "glsl": {"vertex_input": "{field}", "varying": "v_{field}", "fragment_output": "out_color",
                     "uniform_block": "{block}", "compute_output": "out_data"},
            "wgsl": {"entry_point": "{entry}", "texture": "{texture}", "sampler": "{texture}_sampler",
                     "group": 0, "clip_space": "y flipped and z remapped to [0, 1] in the vertex wrapper; "
                     "use front_face = cw"},
        },
    }


def _jsonable(v):
    if isinstance(v, tuple):
        return [_jsonable(x) for x in v]
    return v
