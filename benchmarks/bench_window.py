"""The real window's frame rate beside ``engine bench`` of the same scene, in one run.

For each scene and backend: ``engine run SCENE --backend B --size 1024x768 --print-fps`` on a
private Xvfb display, as shipped (the Menu panel drawn when installed, no vsync), for
``--seconds`` (default 14); the median of the window's own per-second FPS counter after the
first two seconds (the first frame and warm-up); then ``engine bench`` of the same scene, backend
and size.  Needs Xvfb (apt: xvfb).

    python benchmarks/bench_window.py [--seconds S] [--backends gl,soft] [SCENE.xml ...]

Without scenes: the original's solar system (../shared/seed-project/solar-system/scene.xml) and
the Quickstart's ``generator solarSystem 1 6 5 1`` scene, generated into a temporary folder.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED_SOLAR = ROOT.parent / "shared" / "seed-project" / "solar-system" / "scene.xml"
SIZE = "1024x768"


def start_xvfb() -> tuple[subprocess.Popen, dict]:
    read, write = os.pipe()
    proc = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x1024x24",
                             "-nolisten", "tcp"], pass_fds=(write,),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as pipe:
        number = pipe.readline().strip()
    return proc, {**os.environ, "DISPLAY": f":{number}"}


def window_fps(scene: Path, backend: str, seconds: float, env: dict) -> tuple[float, int, str]:
    """(median FPS after the first two seconds, seconds sampled, the backend line)."""
    done = subprocess.run([sys.executable, "-m", "engine.cli", "run", str(scene), "--backend",
                           backend, "--size", SIZE, "--print-fps", "--quit-after", str(seconds)],
                          env=env, capture_output=True, text=True, timeout=seconds + 300)
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip().splitlines()[-1])
    samples = [float(line.split()[1]) for line in done.stdout.splitlines()
               if line.startswith("fps ") and not line.startswith("fps median")]
    kept = samples[2:]
    used = next((line for line in done.stderr.splitlines() if "using the" in line), "")
    return (statistics.median(kept) if kept else float("nan")), len(kept), used


def bench_fps(scene: Path, backend: str, frames: int) -> dict:
    done = subprocess.run([sys.executable, "-m", "engine.cli", "bench", str(scene), "--backend",
                           backend, "--size", SIZE, "--frames", str(frames), "--json"],
                          capture_output=True, text=True, timeout=1200)
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip())
    return json.loads(done.stdout)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", type=Path)
    parser.add_argument("--seconds", type=float, default=14.0)
    parser.add_argument("--backends", default="gl,soft")
    args = parser.parse_args()
    scenes = list(args.scenes)
    tmp = tempfile.TemporaryDirectory()
    if not scenes:
        if SHARED_SOLAR.exists():
            scenes.append(SHARED_SOLAR)
        demo = Path(tmp.name) / "demo"
        subprocess.run([sys.executable, "-m", "generator.cli", "solarSystem", "1", "6", "5", "1",
                        str(demo)], check=True, capture_output=True)
        scenes.append(demo / "scene.xml")
    xvfb, env = start_xvfb()
    rows = []
    try:
        for scene in scenes:
            for backend in args.backends.split(","):
                fps, sampled, used = window_fps(scene, backend, args.seconds, env)
                bench = bench_fps(scene, backend, 30 if backend == "soft" else 100)
                rows.append((scene, backend, fps, sampled, bench, used))
                print(f"{scene}: {backend}: window {fps:.1f} FPS, bench {bench['fps_mean']:.1f}"
                      f" FPS ({used})", file=sys.stderr, flush=True)
    finally:
        xvfb.terminate()
        tmp.cleanup()
    print(f"| scene | backend | window FPS (median of {args.seconds - 2:g} s) | engine bench FPS "
          f"(mean) | bench median frame ms | first frame s |")
    print("|---|---|---|---|---|---|")
    for scene, backend, fps, sampled, bench, _ in rows:
        name = "original solar system" if scene == SHARED_SOLAR else scene.parent.name
        print(f"| {name} | {backend} | {fps:.1f} ({sampled} samples) | {bench['fps_mean']:.1f} | "
              f"{bench['frame_ms_median']:.1f} | {bench['first_frame_s']:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
