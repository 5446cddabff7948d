"""Frames of a scene: the pictures a renderer (`renderer.make_renderer`) draws at given times."""

from __future__ import annotations

from typing import Any

from shaderkit.render.renderer import make_renderer

__all__ = ["make_renderer", "render_frames"]  # (make_renderer re-exported for the bench)


def render_frames(scene: Any, size: tuple[int, int], times: list[float], backend: str = "gl",
                  msaa: int | None = None) -> list[Any]:
    """Top-down RGB8 pictures of `scene` at each time (the renderer is kept across frames, so
    feedback targets carry over from one frame to the next)."""
    from shaderkit.render.images import to_rgb8

    r = make_renderer(scene, size, backend, msaa)
    try:
        return [to_rgb8(r.frame(t)) for t in times]
    finally:
        r.release()
