"""Scene loading and per-frame update benchmarks (prints tables; not a test).

    python benchmarks/bench_scene.py [--frames N] [--sizes 12500,25000,50000,100000] [--quick]

1. The original project's solar system (../shared/seed-project/solar-system/scene.xml, 4016
   models): time to a ready Scene, and update(t) of all systems per frame.
2. Synthetic scenes of N animated entities -- N/2 groups with one timed step each (a third timed
   rotations, a third aligned Catmull-Rom loops, a third plain loops), each holding one model,
   under N/200 spinning parents -- to show update time per entity stays flat (linear growth).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from engine.core.steps import CurveTranslate, Scale, TimedRotate, Translate  # noqa: E402
from engine.ecs.scene import Scene, load_scene  # noqa: E402
from engine.io import write_3d  # noqa: E402
from engine.io.scene_desc import AssetRef, CameraDesc, GroupDesc, ModelDesc, SceneDesc  # noqa: E402
from generator.registry import default_registry  # noqa: E402

SOLAR = REPO.parent / "shared" / "seed-project" / "solar-system" / "scene.xml"


def frame_times(scene: Scene, frames: int) -> np.ndarray:
    """Milliseconds of ``frames`` updates at 60 Hz steps (after 10 warm-up frames)."""
    out = []
    for i in range(frames + 10):
        start = time.perf_counter()
        scene.update(i / 60)
        out.append(time.perf_counter() - start)
    return np.array(out[10:]) * 1e3


def synthetic(entities: int, folder: Path) -> SceneDesc:
    rng = np.random.default_rng(7)
    ball = AssetRef("ball.3d", folder)
    groups, per_parent = [], 100
    n_groups = entities // 2
    for p in range(max(1, n_groups // per_parent)):
        children = []
        for j in range(per_parent):
            kind = (p * per_parent + j) % 3
            if kind == 0:
                steps = (Translate(rng.normal(size=3) * 50), TimedRotate(3 + j % 7, [0, 1, 0]),
                         Scale([0.5] * 3))
            else:
                steps = (CurveTranslate(10 + j % 5, rng.normal(size=(8, 3)) * 50, kind == 1),
                         Scale([0.5] * 3))
            children.append(GroupDesc(steps=steps, models=[ModelDesc(ball)]))
        groups.append(GroupDesc(steps=(TimedRotate(60 + p % 11, [0, 1, 0]),), children=children))
    camera = CameraDesc(np.array([150.0, 150.0, 150.0]), np.zeros(3), far=5000.0)
    return SceneDesc(folder / "synthetic.xml", camera=camera, groups=groups)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--sizes", default="12500,25000,50000,100000")
    parser.add_argument("--quick", action="store_true", help="sizes 5000,10000 and 60 frames")
    args = parser.parse_args(argv)
    sizes = [5000, 10000] if args.quick else [int(s) for s in args.sizes.split(",")]
    frames = 60 if args.quick else args.frames

    if SOLAR.is_file():
        loads = []
        for _ in range(3):
            start = time.perf_counter()
            scene = load_scene(SOLAR)
            loads.append(time.perf_counter() - start)
        ms = frame_times(scene, frames)
        print("solar system (4016 models)")
        print(f"  load to a ready Scene: best {min(loads):.3f} s, median {statistics.median(loads):.3f} s")
        print(f"  update(t): mean {ms.mean():.2f} ms, median {np.median(ms):.2f} ms, "
              f"p95 {np.percentile(ms, 95):.2f} ms, min {ms.min():.2f} ms; drawn "
              f"{scene.drawn_models}/{scene.total_models}")
        print("  per system (last frame, ms): "
              + ", ".join(f"{k} {v:.2f}" for k, v in scene.timings.items()))
    else:
        print(f"solar system skipped: {SOLAR} not found")

    print("\nsynthetic animated scenes (half groups with a timed step, half models)")
    print(f"{'entities':>9} {'groups':>7} {'build s':>8} {'median ms':>10} {'p95 ms':>8} "
          f"{'us/entity':>10}  per system (median frame, ms)")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        write_3d(folder / "ball.3d", default_registry().get("sphere")(radius=1, slices=8, stacks=4))
        for n in sizes:
            start = time.perf_counter()
            scene = Scene(synthetic(n, folder))
            build = time.perf_counter() - start
            ms = frame_times(scene, frames)
            systems = ", ".join(f"{k.replace('System', '')} {v:.1f}" for k, v in scene.timings.items())
            total = len(scene.arrays.entity) + scene.total_models
            print(f"{total:>9} {len(scene.arrays.entity):>7} {build:>8.2f} {np.median(ms):>10.2f} "
                  f"{np.percentile(ms, 95):>8.2f} {1e3 * np.median(ms) / total:>10.3f}  {systems}")
            scene.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
