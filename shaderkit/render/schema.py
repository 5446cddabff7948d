"""What each table of a scene file may hold: the allowed keys and the value converters.

A converter takes the TOML value and returns the checked one, or raises `BadValue` saying
what was expected; `Reporter.keys` turns that into a diagnostic at the key's line.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from shaderkit.render.timeline import EASINGS
from shaderkit.render.values import BadValue, as_bool, as_float, as_int, as_str, as_vec, describe, did_you_mean

__all__ = ["BUNDLED_LIBRARY", "CAMERA_KEYS", "LIGHT_KEYS", "MESH_PARAMS", "OBJECT_KEYS", "PASS_KEYS", "RENDER_KEYS",
           "TARGET_KEYS", "TIMELINE_KEYS", "TOP_KEYS", "TRANSFORM_CHANNELS", "Conv", "scale", "vec3"]

BUNDLED_LIBRARY = Path(__file__).resolve().parent.parent.parent / "library"

Conv = Callable[[Any], Any]


def vec3(v: Any) -> tuple[float, float, float]:
    return as_vec(v, 3)  # type: ignore[return-value]


def _colour4(v: Any) -> tuple[float, float, float, float]:
    c = as_vec(v, (3, 4))
    return (*c, 1.0) if len(c) == 3 else c  # type: ignore[return-value]


def scale(v: Any) -> tuple[float, float, float]:
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return (float(v),) * 3  # type: ignore[return-value]
    try:
        return vec3(v)
    except BadValue:
        raise BadValue(f"expected a number or a list of 3 numbers, got {describe(v)}") from None


def _names(v: Any) -> list[str]:
    if isinstance(v, str):
        return [v]
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise BadValue(f"expected a name or a list of names, got {describe(v)}")
    return list(v)


def _positive(v: Any) -> float:
    return as_float(v, lo=1e-9)


# The largest picture: 8192 is WebGPU's portable texture limit (and within every GL driver's);
# the pixel cap keeps the colour, depth and multisampled buffers of one frame near 1 GiB.
MAX_PICTURE_SIDE = 8192
MAX_PICTURE_PIXELS = 1 << 25


def _size(v: Any) -> tuple[int, int]:
    if not isinstance(v, list) or len(v) != 2:
        raise BadValue(f"expected [width, height], got {describe(v)}")
    w, h = as_int(v[0], 1, MAX_PICTURE_SIDE), as_int(v[1], 1, MAX_PICTURE_SIDE)
    if w * h > MAX_PICTURE_PIXELS:
        raise BadValue(f"{w}x{h} is {w * h} pixels; a picture has at most {MAX_PICTURE_PIXELS} (e.g. 8192x4096)")
    return w, h


def _msaa(v: Any) -> int:
    n = as_int(v)
    if n not in (0, 1, 2, 4, 8):
        raise BadValue(f"expected 0, 1, 2, 4 or 8 samples, got {n}")
    return n


def _table(v: Any) -> dict:
    if not isinstance(v, dict):
        raise BadValue(f"expected a table, got {describe(v)}")
    return v


def _one_of(*choices: str) -> Conv:
    def conv(v: Any) -> str:
        s = as_str(v)
        if s not in choices:
            hint = did_you_mean(s, choices)
            raise BadValue(f'expected one of {", ".join(choices)}; got "{s}"' + (f" ({hint})" if hint else ""))
        return s
    return conv


RENDER_KEYS: dict[str, Conv] = {"size": _size, "msaa": _msaa, "time": as_float, "background": _colour4,
                                "ambient": vec3}
CAMERA_KEYS: dict[str, Conv] = {"position": vec3, "target": vec3, "up": vec3,
                                "fov_y": lambda v: as_float(v, 1.0, 179.0), "near": _positive, "far": _positive}
LIGHT_KEYS: dict[str, Conv] = {"name": as_str, "position": vec3, "color": vec3, "intensity": as_float,
                               "falloff": lambda v: as_float(v, lo=0.0)}
TARGET_KEYS: dict[str, Conv] = {"name": as_str, "width": lambda v: as_int(v, 1, 8192),
                                "height": lambda v: as_int(v, 1, 8192),
                                "format": _one_of("rgba8", "rgba16f", "rgba32f"),
                                "mipmaps": lambda v: v if v == "auto" else as_bool(v), "msaa": _msaa}
PASS_KEYS: dict[str, Conv] = {"name": as_str, "target": as_str, "clear": _colour4, "objects": _names,
                              "exclude": _names, "camera": lambda v: v, "iterations": lambda v: as_int(v, 1, 64),
                              "order": as_float}
TIMELINE_KEYS: dict[str, Conv] = {"object": as_str, "channel": as_str, "keys": lambda v: v,
                                  "ease": _one_of(*EASINGS)}
OBJECT_KEYS: dict[str, Conv] = {
    "name": as_str, "mesh": _one_of("sphere", "cube", "plane", "blob"), "obj": as_str,
    "translate": vec3, "rotate": vec3, "scale": scale, "effect": as_str, "entry": lambda v: v,
    "options": _table, "uniforms": _table, "textures": _table, "pass": _names, "passes": _names,
    "targets": _names, "light": as_str, "visible": as_bool,
}
MESH_PARAMS: dict[str, dict[str, Conv]] = {
    "sphere": {"rings": lambda v: as_int(v, 3, 512), "segments": lambda v: as_int(v, 3, 1024), "radius": _positive},
    "cube": {"size": _positive},
    "plane": {"size": _positive, "divisions": lambda v: as_int(v, 1, 1024), "uv_scale": _positive},
    "blob": {"subdivisions": lambda v: as_int(v, 0, 6), "radius": _positive, "lumpiness": as_float,
             "seed": as_int},
    "obj": {},
}
TOP_KEYS = ("render", "camera", "cameras", "lights", "objects", "targets", "passes", "timelines")
TRANSFORM_CHANNELS = ("transform.translate", "transform.rotate", "transform.scale")
