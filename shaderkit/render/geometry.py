"""Mesh data for scene objects (built once per distinct mesh spec) and the vertex inputs an
effect reads from it."""

from __future__ import annotations

from functools import cache

from shaderkit import meshes
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import Kind, Scalar, StructType, Vector
from shaderkit.render.model import MeshSpec

__all__ = ["ATTRIBUTES", "mesh_data", "vertex_inputs"]

# what every mesh provides, and the component count of each
ATTRIBUTES = {"position": 3, "normal": 3, "uv": 2, "tangent": 3}


@cache
def mesh_data(spec: MeshSpec) -> meshes.Mesh:
    p = dict(spec.params)
    if spec.kind == "sphere":
        m = meshes.uv_sphere(p.get("rings", 24), p.get("segments", 48), p.get("radius", 1.0))
    elif spec.kind == "cube":
        m = meshes.cube(p.get("size", 1.0))
    elif spec.kind == "plane":
        m = meshes.plane(p.get("size", 2.0), p.get("divisions", 1), p.get("uv_scale", 1.0))
    elif spec.kind == "blob":
        m = meshes.blob(p.get("subdivisions", 3), p.get("radius", 1.0), p.get("lumpiness", 0.12), p.get("seed", 7))
    else:
        assert spec.path is not None
        m = meshes.load_obj(spec.path)
    for a in m.values():
        a.setflags(write=False)
    return m


def vertex_inputs(program: ir.Program, entry: str) -> list[tuple[int, str, int]]:
    """(location, attribute name, components) of a vertex entry's inputs, in location order.
    Raises ValueError naming an input no mesh provides."""
    e = program.entry(entry)
    t = e.input.type if e.input is not None else None
    out = []
    for loc, f in enumerate(t.fields if isinstance(t, StructType) else ()):
        n = f.type.size if isinstance(f.type, Vector) else 1 if isinstance(f.type, Scalar) else 0
        kind_ok = isinstance(f.type, (Scalar, Vector)) and f.type.kind is Kind.FLOAT
        if f.name not in ATTRIBUTES or not kind_ok or n != ATTRIBUTES[f.name]:
            have = ", ".join(f"{k}: vec{v}" for k, v in ATTRIBUTES.items())
            raise ValueError(f"vertex input `{f.name}: {f.type.name}` of `{entry}` has no mesh data "
                             f"(meshes give {have})")
        out.append((loc, f.name, n))
    return out
