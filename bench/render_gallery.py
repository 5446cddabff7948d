"""The pictures in docs/images: the lab, one small scene per effect, and GL against WebGPU.

Run: python bench/render_gallery.py [--out docs/images] [--size 1280x720] [--no-wgsl]

- `lab.png`: `library/lab.toml` at 1280x720 on OpenGL (what `shaderkit render` writes);
- `<effect>.png`: `library/scenes/<effect>.toml`, one scene per library effect;
- `lab_gl_wgsl_heat.png`: a heat map of |GL - WebGPU| for the lab (black = equal, white = 4/255
  or more), with the max / mean difference printed; `--keep-wgsl` also keeps `lab_wgsl.png`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def render(scene_path: Path, size: tuple[int, int] | None, backend: str = "gl"):
    from shaderkit.render.frames import render_frames
    from shaderkit.render.scene import load_scene

    scene = load_scene(scene_path)
    (picture,) = render_frames(scene, size or scene.settings.size, [scene.settings.time], backend)
    return picture


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "docs" / "images"))
    ap.add_argument("--size", default="1280x720", help="size of the lab pictures")
    ap.add_argument("--no-wgsl", action="store_true", help="skip the WebGPU picture and the heat map")
    ap.add_argument("--keep-wgsl", action="store_true", help="also write the WebGPU picture (lab_wgsl.png)")
    args = ap.parse_args()
    from shaderkit.render.compare import diff_stats, heat_map
    from shaderkit.render.images import write_png

    out = Path(args.out)
    size = tuple(int(x) for x in args.size.lower().split("x"))
    lab = render(ROOT / "library" / "lab.toml", size)  # type: ignore[arg-type]
    write_png(out / "lab.png", lab, 9)
    print(f"wrote {out / 'lab.png'}")
    for scene in sorted((ROOT / "library" / "scenes").glob("*.toml")):
        write_png(out / f"{scene.stem}.png", render(scene, None), 9)
        print(f"wrote {out / (scene.stem + '.png')}")
    if not args.no_wgsl:
        wgsl = render(ROOT / "library" / "lab.toml", size, "wgsl")  # type: ignore[arg-type]
        if args.keep_wgsl:
            write_png(out / "lab_wgsl.png", wgsl, 9)
        # full scale 4/255: the differences are 1/255 nearly everywhere they exist at all
        write_png(out / "lab_gl_wgsl_heat.png", heat_map(lab, wgsl, full_scale=4.0), 9)
        st = diff_stats(lab, wgsl)
        print(f"GL vs WebGPU at {args.size}: max {st['max']:.0f}/255, mean {st['mean']:.4f}/255, "
              f"99th percentile {st['p99']:.0f}/255, pixels off by more than 16: {100 * st['over_16']:.3f} %")


if __name__ == "__main__":
    main()
