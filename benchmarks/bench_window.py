"""The real window's frame rate beside ``engine bench`` of the same scene, in one run.

For each scene and backend: ``engine run SCENE --backend B --size 1024x768 --print-fps`` on a
private Xvfb display, as shipped (the Menu panel drawn when installed, no vsync), for
``--seconds`` (default 14); the median of the window's own per-second FPS counter after the
first two seconds (the first frame and warm-up); then ``engine bench`` of the same scene, backend
and size.  Needs Xvfb (apt: xvfb).

    python benchmarks/bench_window.py [--seconds S] [--backends gl,soft] [--drag] [SCENE.xml ...]

With ``--drag`` the mouse drags across the window the whole time (xdotool: button 1 held, 6
pixels a step, about 60 steps a second), so the camera keeps moving, and the bench beside it
turns its camera too (``engine bench --orbit 0.5``): the moving frame rate.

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
import threading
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


def _drag(env: dict, stop: threading.Event) -> None:
    """Hold button 1 and sweep the pointer left and right over the window until ``stop``."""
    def xdotool(*words):
        subprocess.run(["xdotool", *words], env=env, capture_output=True, timeout=10)

    xdotool("mousemove", "500", "380")
    xdotool("mousedown", "1")
    sweep = 0
    try:
        # one xdotool process per sweep of 50 steps (its own sleeps between them): a process
        # per step, 60 a second, took a sixth of this 2-core machine from the engine measured
        while not stop.is_set():
            step = ["mousemove_relative", "--", "6" if sweep % 2 == 0 else "-6", "0",
                    "sleep", f"{1 / 60:.4f}"]
            xdotool(*(step * 50))
            sweep += 1
    finally:
        xdotool("mouseup", "1")


def window_fps(scene: Path, backend: str, seconds: float, env: dict,
               drag: bool = False) -> tuple[float, int, str]:
    """(median FPS after the first two seconds, seconds sampled, the backend line)."""
    stop = threading.Event()
    dragger = threading.Thread(target=_drag, args=(env, stop), daemon=True) if drag else None
    if dragger is not None:  # starts pressing once the window is up (after its first second)
        threading.Timer(3.0, dragger.start).start()
    try:
        done = subprocess.run([sys.executable, "-m", "engine.cli", "run", str(scene),
                               "--backend", backend, "--size", SIZE, "--print-fps",
                               "--quit-after", str(seconds)],
                              env=env, capture_output=True, text=True, timeout=seconds + 300)
    finally:
        stop.set()
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip().splitlines()[-1])
    samples = [float(line.split()[1]) for line in done.stdout.splitlines()
               if line.startswith("fps ") and not line.startswith("fps median")]
    kept = samples[4:] if drag else samples[2:]  # dragging starts 3 s in
    used = next((line for line in done.stderr.splitlines() if "using the" in line), "")
    return (statistics.median(kept) if kept else float("nan")), len(kept), used


def bench_fps(scene: Path, backend: str, frames: int, orbit: bool = False) -> dict:
    done = subprocess.run([sys.executable, "-m", "engine.cli", "bench", str(scene), "--backend",
                           backend, "--size", SIZE, "--frames", str(frames), "--json",
                           *(["--orbit", "0.5", "--no-readback"] if orbit else [])],
                          capture_output=True, text=True, timeout=1200)
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip())
    return json.loads(done.stdout)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", type=Path)
    parser.add_argument("--seconds", type=float, default=14.0)
    parser.add_argument("--backends", default="gl,soft")
    parser.add_argument("--drag", action="store_true",
                        help="drag the mouse the whole time (a moving camera)")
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
                fps, sampled, used = window_fps(scene, backend, args.seconds, env, args.drag)
                bench = bench_fps(scene, backend, 30 if backend == "soft" else 100, args.drag)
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
