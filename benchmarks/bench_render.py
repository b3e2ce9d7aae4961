"""Soft-backend frame times (prints tables; not a test).

    python benchmarks/bench_render.py [--quick]

0. test_4_6 at 512x512 on the compiled soft rasterizer, its numpy reference and gl (llvmpipe),
   interleaved in one run, each frame drawn and read back: the issue-16 targets are soft
   <= 50 ms and <= 5x gl.
1. The teacher's test_4_6 (textured, two point lights) at 512x512: frame time, triangles/s,
   shaded pixels/s, with the default look and with the teacher's (Gouraud, unmipmapped).
2. Frame time against triangle count: the teapot at tessellation T = 10 ... 64, lit.
3. Frame time against resolution: test_4_6 from 256x256 to 1920x1080, with the peak memory of a
   fresh process rendering that size (the whole `engine render` command, imports included).
4. A scene without lights or textures (wireframe and filled) to show the work skipped.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from engine.core.frame import LightData, RenderOptions  # noqa: E402
from engine.ecs import load_scene  # noqa: E402
from engine.render.offscreen import render, render_frame  # noqa: E402
from engine.render.reference import TEACHER_LOOK, regenerate_scene  # noqa: E402

SHARED = REPO.parent / "shared"
SCENE_4_6 = SHARED / "seed-tests" / "scenes" / "test_files_phase_4" / "test_4_6.xml"
TEAPOT = SHARED / "seed-tests" / "models" / "teapot.patch"


def frame_ms(scene, size, frames, options=None):
    render(scene, 0.0, size, options)  # upload and warm up
    times = []
    for i in range(frames):
        start = time.perf_counter()
        backend = render_frame(scene, 0.01 * i, size, options)
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times)), backend


def triangles_drawn(scene) -> int:
    arrays = scene.arrays
    vis = scene.visible_models()
    return int(sum(scene.meshes.meshes[int(h)].triangle_count for h in arrays.model_mesh[vis]))


def compiled_against_gl(scene_path: Path, frames: int, rounds: int = 3) -> None:
    """Section 0: median frame times (draw + read_color) of soft compiled / soft numpy / gl,
    their rounds interleaved (this VM's speed drifts), and the ratios to gl."""
    from engine.backends.soft.backend import compiled_kernels

    kernels = compiled_kernels()
    runs = {"soft, compiled": ("soft", kernels), "soft, numpy": ("soft", None),
            "gl (llvmpipe)": ("gl", None)}
    if kernels is None:
        print("  (numba is not installed: the [fast] extra; soft runs the numpy path only)")
        del runs["soft, compiled"]
    scenes = {name: load_scene(scene_path) for name in runs}
    times = {name: [] for name in runs}
    for name, (backend, k) in runs.items():  # upload, compile or load the kernels, warm up
        target = render_frame(scenes[name], 0.0, (512, 512), None, backend)
        if backend == "soft":
            target.compiled = k
        target.read_color()
    for _ in range(rounds):
        for name, (backend, _) in runs.items():
            for i in range(frames):
                start = time.perf_counter()
                render_frame(scenes[name], 0.01 * i, (512, 512), None, backend).read_color()
                times[name].append(time.perf_counter() - start)
    gl = float(np.median(times["gl (llvmpipe)"])) if "gl (llvmpipe)" in times else None
    for name, samples in times.items():
        ms = 1e3 * float(np.median(samples))
        ratio = f"{ms / (1e3 * gl):5.2f}x gl" if gl else ""
        print(f"  {name:16s} {ms:7.1f} ms  {ratio}")


def teapot_scene(folder: Path, t: int) -> Path:
    from generator.cli import generate
    from generator.registry import default_registry

    generate(default_registry(), "patch", [str(TEAPOT), str(t), str(folder / f"teapot_{t}.3d")])
    path = folder / f"teapot_{t}.xml"
    path.write_text(
        "<world><window width='512' height='512'/><camera><position x='0' y='4' z='8'/>"
        "<lookAt x='0' y='1' z='0'/></camera><lights><light type='point' posX='4' posY='6' "
        "posZ='4'/></lights><group><transform><rotate angle='-90' x='1' y='0' z='0'/>"
        f"</transform><models><model file='teapot_{t}.3d'/></models></group></world>")
    return path


def render_peak_mb(scene_path: Path, size, folder: Path) -> float:
    """Peak resident memory (MB) of a fresh ``engine render`` of ``scene_path`` at ``size``
    (soft backend)."""
    # VmHWM: this process's own high-water mark (ru_maxrss is inherited from the parent at fork)
    code = ("import sys; from engine.cli import main; code = main(sys.argv[1:]); "
            "hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')][0]; "
            "print(int(hwm.split()[1]) / 1024); sys.exit(code)")
    done = subprocess.run([sys.executable, "-c", code, "render", str(scene_path), "-o",
                           str(folder / "peak.png"), "--backend", "soft", "--size",
                           f"{size[0]}x{size[1]}"], capture_output=True, text=True, cwd=REPO,
                          check=True)
    return float(done.stdout.split()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    frames = 3 if args.quick else 7
    if not SCENE_4_6.is_file():
        print(f"skipped: {SCENE_4_6} not found")
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        scene_path = regenerate_scene(SCENE_4_6, tmp, TEAPOT.parent)
        print("test_4_6 at 512x512: draw + read back, median of "
              f"{3 * frames} frames in 3 interleaved rounds")
        compiled_against_gl(scene_path, frames)
        scene = load_scene(scene_path)
        print("\ntest_4_6 at 512x512 (soft)")
        for label, options in (("Phong, trilinear", None),
                               ("Gouraud, bilinear", TEACHER_LOOK)):
            ms, backend = frame_ms(scene, (512, 512), frames, options)
            tris = triangles_drawn(scene)
            pixels = int((backend.read_ids() > 0).sum())  # covered by a surface: shaded once
            print(f"  {label:18s} frame {ms:.1f} ms (median of {frames}); {tris} triangles, "
                  f"{pixels} shaded pixels; {tris / ms * 1e3 / 1e6:.2f} M triangles/s, "
                  f"{pixels / ms * 1e3 / 1e6:.2f} M pixels/s")

        print("\nteapot, lit, 512x512: frame time against triangle count")
        print(f"{'T':>4} {'triangles':>10} {'frame ms':>9} {'M tri/s':>8}")
        for t in ([10, 32] if args.quick else [10, 16, 24, 32, 48, 64]):
            s = load_scene(teapot_scene(tmp, t))
            ms, _ = frame_ms(s, (512, 512), frames, RenderOptions(axes=False, curves=False))
            n = triangles_drawn(s)
            print(f"{t:>4} {n:>10} {ms:>9.1f} {n / ms / 1e3:>8.2f}")

        print("\ntest_4_6: frame time against resolution")
        print(f"{'size':>10} {'frame ms':>9} {'peak RSS MB':>12}")
        sizes = [(256, 256), (512, 512)] if args.quick else [(256, 256), (512, 512), (1024, 768),
                                                             (1280, 720), (1920, 1080)]
        for size in sizes:
            ms, _ = frame_ms(scene, size, frames)
            print(f"{size[0]:>5}x{size[1]:<4} {ms:>9.1f} {render_peak_mb(scene_path, size, tmp):>12.0f}")

        print("\nwork skipped: the same scene without lights and textures")
        for label, options in (("wireframe (auto, no lights)", RenderOptions(polygon="line")),
                               ("filled, no lights", RenderOptions(polygon="fill"))):
            s = load_scene(regenerate_scene(SCENE_4_6, tmp, TEAPOT.parent))
            s.texture_of[:] = -1                          # no textures
            s.__dict__["_frame_cache"] = {"lights": LightData()}  # no lights
            ms, _ = frame_ms(s, (512, 512), frames, options)
            print(f"  {label:30s} {ms:7.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
