"""The moving camera on a scene full of paths (issue 16, part 1): frame time and picture error of
the path chunks against full detail and against no paths at all, in one process.

    python benchmarks/bench_paths.py [SCENE.xml] [--size 1024x768] [--frames 20] [--backend gl]

Default scene: the original's 4016-model solar system (../shared).  Each row turns the camera
0.5 degrees per frame about its lookAt point (nothing cached per view survives) and waits for
the GPU each frame without reading pixels back (as a window does).  Rows:

    chunks       the default: chunks culled by the frustum, each at the level its size needs
    full detail  RenderOptions(lod=False): every visible chunk at its finest level (and every
                 mesh at full detail)
    no paths     RenderOptions(curves=False): what the rest of the frame costs

Columns: frame time (mean) and FPS, the path segments drawn per frame, the per-frame CPU time of
build_frame (the paths' choice included), and the MAE of the first frame's picture against full
detail.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from engine.bench import _orbit
from engine.core.frame import RenderOptions
from engine.ecs.frame import build_frame
from engine.ecs.scene import load_scene
from engine.render.metrics import mae
from engine.render.offscreen import backend_for

SOLAR = (Path(__file__).resolve().parents[2] / "shared" / "seed-project" / "solar-system"
         / "scene.xml")


def run(scene, backend: str, size, frames: int, options: RenderOptions, start: float):
    width, height = size
    scene.aspect = width / height
    camera = scene.camera
    position = np.array(camera.position, np.float64)
    target = None
    times, builds, segments, first = [], [], [], None
    for i in range(frames + 1):
        t0 = time.perf_counter()
        if i:
            _orbit(camera, 0.5)
        scene.update(start + i / 60)
        t1 = time.perf_counter()
        frame = build_frame(scene, width, height, options)
        t2 = time.perf_counter()
        if target is None:
            target = backend_for(scene, backend, width, height)
        target.draw(frame)
        if first is None:
            first = target.read_color()
        else:
            target.finish()
        t3 = time.perf_counter()
        if i:
            times.append(t3 - t0)
            builds.append(t2 - t1)
            segments.append(sum(int((d.paths.count[d.which, d.level] - 1).sum())
                                for d in frame.paths)
                            + sum(len(o.colors) for o in frame.overlays))
    camera.position = position
    return np.mean(times) * 1e3, np.mean(builds) * 1e3, int(np.median(segments)), first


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
    start = scene.desc.start_time
    axes = scene.desc.axes
    rows = [("chunks", RenderOptions(axes=axes)),
            ("full detail", RenderOptions(axes=axes, lod=False)),
            ("no paths", RenderOptions(axes=axes, curves=False))]
    results = {name: run(scene, args.backend, size, args.frames, options, start)
               for name, options in rows}
    reference = results["full detail"][3]
    print(f"{Path(args.scene).name}, {args.backend}, {size[0]}x{size[1]}, camera turning 0.5 "
          f"deg per frame, {args.frames} frames")
    print(f"{'paths':<12} {'frame ms':>9} {'FPS':>6} {'segments':>9} {'build ms':>10} "
          f"{'MAE vs full':>12}")
    for name, (frame_ms, build_ms, segments, image) in results.items():
        error = mae(image, reference) if name != "no paths" else float("nan")
        print(f"{name:<12} {frame_ms:9.1f} {1e3 / frame_ms:6.1f} {segments:9d} {build_ms:10.2f} "
              f"{error:12.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
