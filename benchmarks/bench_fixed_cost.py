"""The fixed CPU cost of a frame (issue 16, part 2): what the engine's own Python does per frame
for a small scene, apart from the driver's drawing.

    python benchmarks/bench_fixed_cost.py [SCENE.xml ...] [--frames 500] [--size 64x64]

Default scenes: the teacher's test_4_3 and test_4_6 (../shared), five-model lit scenes.  For each,
on the gl backend at a small size (so the pixels cost nothing), per frame in milliseconds:

    update      Scene.update(t): animation, transforms, bounds, culling
    build       build_frame: batches, lights, paths, overlays
    submit      GLBackend.draw with every moderngl draw call (VertexArray.render and
                render_indirect) replaced by a no-op: state, uniforms, buffers -- what the
                engine itself spends to hand the frame over
    draw calls  the same draw with the real calls (llvmpipe does its vertex work there)
    fixed       update + build + submit: the target is 1 ms

Both a still camera and one turning 0.5 degrees a frame are measured.  Medians of ``--frames``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import moderngl

from engine.bench import _orbit
from engine.core.frame import RenderOptions
from engine.ecs.frame import build_frame
from engine.ecs.scene import load_scene
from engine.render.offscreen import backend_for

TESTS = (Path(__file__).resolve().parents[2] / "shared" / "seed-tests" / "scenes"
         / "test_files_phase_4")


def measure(path: Path, frames: int, size, orbit: float) -> dict:
    scene = load_scene(path)
    width, height = size
    scene.aspect = width / height
    options = RenderOptions(axes=scene.desc.axes)
    target = backend_for(scene, "gl", width, height)
    real = moderngl.VertexArray.render, moderngl.VertexArray.render_indirect
    rows = {"update": [], "build": [], "submit": [], "draw calls": []}
    for i in range(frames + 20):
        if orbit:
            _orbit(scene.camera, orbit)
        t0 = time.perf_counter()
        scene.update(i / 60)
        t1 = time.perf_counter()
        frame = build_frame(scene, width, height, options)
        t2 = time.perf_counter()
        moderngl.VertexArray.render = moderngl.VertexArray.render_indirect = (
            lambda *args, **kwargs: None)
        try:
            target.draw(frame)
        finally:
            moderngl.VertexArray.render, moderngl.VertexArray.render_indirect = real
        t3 = time.perf_counter()
        target.draw(frame)
        target.finish()
        t4 = time.perf_counter()
        if i >= 20:  # after the warm-up (uploads, shader compiles)
            for name, value in zip(rows, (t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
                rows[name].append(value * 1e3)
    out = {name: statistics.median(values) for name, values in rows.items()}
    out["fixed"] = out["update"] + out["build"] + out["submit"]
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", type=Path)
    parser.add_argument("--frames", type=int, default=500)
    parser.add_argument("--size", default="64x64")
    args = parser.parse_args(argv)
    scenes = args.scenes or [TESTS / "test_4_3.xml", TESTS / "test_4_6.xml"]
    missing = [s for s in scenes if not s.exists()]
    if missing:
        print(f"no scene at {missing[0]} (the teacher's scenes need ../shared)", file=sys.stderr)
        return 2
    size = tuple(int(v) for v in args.size.lower().split("x"))
    print(f"gl backend, {size[0]}x{size[1]}, median of {args.frames} frames, ms")
    print(f"{'scene':<12} {'camera':<8} {'update':>7} {'build':>7} {'submit':>7} {'fixed':>7} "
          f"{'draw calls':>11}")
    for path in scenes:
        for camera, orbit in (("still", 0.0), ("turning", 0.5)):
            r = measure(path, args.frames, size, orbit)
            print(f"{path.stem:<12} {camera:<8} {r['update']:7.3f} {r['build']:7.3f} "
                  f"{r['submit']:7.3f} {r['fixed']:7.3f} {r['draw calls']:11.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
