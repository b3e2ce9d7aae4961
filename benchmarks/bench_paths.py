"""The moving camera on a scene full of paths (issue 16, part 1): frame time and picture error of
the path chunks against full detail and against no paths at all, in one process.

    python benchmarks/bench_paths.py [SCENE.xml] [--size 1024x768] [--frames 20] [--backend gl]

Default scene: the original's 4016-model solar system (../shared).  Each row is ``engine
bench`` (engine.bench.bench) turning the camera 0.5 degrees per frame about its lookAt point
(nothing cached per view survives), waiting for the GPU each frame without reading pixels back
(as a window does).  Rows:

    chunks       the default: chunks culled by the frustum, each at the level its size needs
    full detail  RenderOptions(lod=False): every visible chunk at its finest level (and every
                 mesh at full detail)
    no paths     RenderOptions(curves=False): what the rest of the frame costs

Columns: frame time (mean) and FPS, the line segments drawn per frame, the per-frame CPU time of
build_frame (the paths' choice included), the MAE of the picture at the scene's opening camera
against full detail (a still view: every chord drawn), and the MAE of a frame in motion (the
twelfth of a turning camera, as the window and bench draw it: chords already lit left out,
gl/paths.py) against full detail at its camera.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from engine.bench import _orbit, bench
from engine.core.frame import RenderOptions
from engine.ecs.frame import build_frame
from engine.ecs.scene import load_scene
from engine.render.metrics import mae
from engine.render.offscreen import backend_for, render

SOLAR = (Path(__file__).resolve().parents[2] / "shared" / "seed-project" / "solar-system"
         / "scene.xml")
ROWS = (("chunks", {}), ("full detail", {"lod": False}), ("no paths", {"curves": False}))


def moving_error(path: str, t: float, size, backend: str, frames: int = 12, **flags) -> float:
    """MAE of the last of ``frames`` frames of a camera turning 0.5 degrees a frame (drawn as
    the window draws them) against the full-detail render at that camera."""
    scene = load_scene(path)
    scene.aspect = size[0] / size[1]
    target = backend_for(scene, backend, *size)
    options = RenderOptions(axes=scene.desc.axes, progressive=True, **flags)
    for k in range(frames):
        if k:
            _orbit(scene.camera, 0.5)
        scene.update(t)
        target.draw(build_frame(scene, *size, options))
    image = target.read_color()
    full = render(scene, t, size, RenderOptions(axes=scene.desc.axes, lod=False), backend)
    return mae(image, full)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", nargs="?", default=str(SOLAR))
    parser.add_argument("--size", default="1024x768")
    parser.add_argument("--frames", type=int, default=20)
    parser.add_argument("--backend", default="gl")
    args = parser.parse_args(argv)
    if not Path(args.scene).exists():
        print(f"no scene at {args.scene} (the solar system needs ../shared)", file=sys.stderr)
        return 2
    size = tuple(int(v) for v in args.size.lower().split("x"))
    scene = load_scene(args.scene)
    t, axes = scene.desc.start_time, scene.desc.axes
    reference = render(scene, t, size, RenderOptions(axes=axes, lod=False), args.backend)
    print(f"{Path(args.scene).name}, {args.backend}, {size[0]}x{size[1]}, camera turning 0.5 "
          f"deg per frame, {args.frames} frames")
    print(f"{'paths':<12} {'frame ms':>9} {'FPS':>6} {'segments':>9} {'build ms':>10} "
          f"{'MAE vs full':>12} {'moving MAE':>11}")
    for name, flags in ROWS:
        r = bench(args.scene, args.backend, args.frames, size, orbit_deg=0.5, readback=False,
                  **flags)
        error = moving = float("nan")
        if name != "no paths":
            image = render(scene, t, size, RenderOptions(axes=axes, **flags), args.backend)
            error = mae(image, reference)
            moving = moving_error(args.scene, t, size, args.backend, **flags)
        print(f"{name:<12} {r['frame_ms_mean']:9.1f} {r['fps_mean']:6.1f} "
              f"{r['line_segments']:9d} {r['batching_ms']:10.2f} {error:12.3f} {moving:11.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
