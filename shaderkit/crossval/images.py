"""`--images`: every output as a PNG, and a heat map of the difference for each failure."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["variant_tag", "write_images"]


def _to_image(a: np.ndarray, stage: str) -> np.ndarray:
    """An output as an 8-bit picture: colour as is, other data min-max scaled; vertex and compute
    data laid out as a square grid of invocations."""
    x = a.astype(np.float64)
    if stage == "vertex":
        n = x.shape[0]
        side = int(np.ceil(np.sqrt(n)))
        pad = np.zeros((side * side, x.shape[1]))
        pad[:n] = x
        x = pad.reshape(side, side, -1)
    elif stage == "compute":
        x = x[0]
    if x.ndim == 2:
        x = x[..., None]
    x = x[..., :3]
    if stage != "fragment":
        lo, hi = np.nanmin(x), np.nanmax(x)
        x = (x - lo) / (hi - lo) if hi > lo else np.zeros_like(x)
    x = np.nan_to_num(np.clip(x, 0.0, 1.0))
    if x.shape[-1] == 1:
        x = np.repeat(x, 3, -1)
    elif x.shape[-1] == 2:
        x = np.concatenate([x, np.zeros_like(x[..., :1])], -1)
    return (x[::-1] * 255.0 + 0.5).astype(np.uint8)  # row 0 at the bottom of the picture


def _heat(err: np.ndarray, stage: str, scale: float, boundary: np.ndarray | None = None) -> np.ndarray:
    e = err.reshape(err.shape[: (1 if stage == "vertex" else 3 if stage == "compute" else 2)] + (-1,)).max(-1)
    if stage == "vertex":
        side = int(np.ceil(np.sqrt(e.shape[0])))
        pad = np.zeros(side * side)
        pad[: e.shape[0]] = e
        e = pad.reshape(side, side)
    elif stage == "compute":
        e = e[0]
    t = np.clip(np.nan_to_num(e / scale, nan=1.0, posinf=1.0), 0.0, 1.0)
    rgb = np.stack([np.clip(3 * t, 0, 1), np.clip(3 * t - 1, 0, 1), np.clip(3 * t - 2, 0, 1)], -1)
    if boundary is not None and boundary.shape == rgb.shape[:2]:
        rgb[boundary & (t > 0)] = (0.0, 0.6, 1.0)  # tolerated at a discard/branch threshold: blue
    return (rgb[::-1] * 255 + 0.5).astype(np.uint8)  # black -> red -> yellow -> white


def write_images(folder: Path, stem: str, stage: str, outputs: dict[str, np.ndarray],
                 ref: dict[str, np.ndarray] | None, failed: bool, boundary: np.ndarray | None = None) -> None:
    """Every output as a PNG; with `failed`, a heat map of each output's difference (boundary
    lanes blue) and of the discard mask's (`discarded.diff.png`: red fails, blue boundary)."""
    from PIL import Image

    folder.mkdir(parents=True, exist_ok=True)
    for name, a in outputs.items():
        if name == "discarded":
            img = (np.repeat(a[..., None], 3, -1)[::-1] * 255).astype(np.uint8) if a.ndim == 2 else None
        else:
            img = _to_image(a, stage)
        if img is not None:
            Image.fromarray(img).save(folder / f"{stem}.{name}.png")
        if not failed or ref is None or name not in ref or a.shape != ref[name].shape:
            continue
        if name == "discarded":
            if a.ndim == 2:
                differ = (a != ref[name]).astype(np.float64)
                Image.fromarray(_heat(differ[..., None], stage, 1.0, boundary)).save(folder / f"{stem}.{name}.diff.png")
            continue
        err = np.abs(a.astype(np.float64) - ref[name].astype(np.float64))
        scale = float(np.nanmax(np.where(np.isfinite(err), err, 0))) or 1.0
        Image.fromarray(_heat(err, stage, scale, boundary)).save(folder / f"{stem}.{name}.diff.png")


def variant_tag(options: dict[str, object]) -> str:
    return "_".join(f"{k}-{v}" for k, v in sorted(options.items())) or "default"
