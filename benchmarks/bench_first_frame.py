"""Where the time to the first frame goes (issue 16, part 3), from a cold process.

    python benchmarks/bench_first_frame.py [SCENE.xml] [--backend gl] [--size 1024x768]
                                           [--window] [--runs N]

Default scene: the original's 4016-model solar system (../shared).  A fresh interpreter imports
the engine, loads the scene, builds the first frame, draws it and reads it back, with a timer
around each stage below (the stages do not overlap; "other" is the rest of the whole).  With
``--window`` it runs ``engine run SCENE --print-fps`` instead, on a private Xvfb display, as a
user starts it, until the window's first frame is drawn (its "first frame" line):

    start-up      the interpreter's own start, before the first import (the kernel's clock)
    imports       engine, numpy, lxml, moderngl (and pyglet, the CLI) ... up to a scene's code
    XML           read_scene: parse and check the world file (SceneDesc)
    models        reading the .3d files (each once)
    textures      decoding the images on the main thread (the prefetch's threads decode
                  beside the stages: the main thread's waits for them are in "scene")
    scene         building the esper world and its arrays (less models and textures)
    paths         the path chunks and their finest level
    window        importing pyglet.window and opening the window (--window)
    panel         starting the Menu panel (imgui; --window; after the first frame now)
    frame         build_frame less the paths: culling, batches, levels of detail
    upload        the backend's start and upload (mipmaps included) less shader compiles
    shaders       compiling the GL programs
    draw          the first draw and its read-back (in the window: the copy to the screen)

Prints one table: wall seconds per stage, and the total from the process's start (the median
of ``--runs`` cold processes, with each run's total).

Bytecode: the processes read the engine's compiled modules, as an installed package does (pip
compiles a package's modules when it installs it; an editable install's are compiled on its
first run and kept): one untimed process runs first, with PYTHONDONTWRITEBYTECODE taken out of
the environment, and writes them.  Some sandboxes set that variable -- this project's machine
does -- and then every process compiled the engine's 80 modules again, 0.14-0.2 s of each
(importing the engine and the window: 0.22-0.31 s with the bytecode, 0.36-0.51 s without,
alternated); before this benchmark made sure of the bytecode its figures included that.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

SOLAR = (Path(__file__).resolve().parents[2] / "shared" / "seed-project" / "solar-system"
         / "scene.xml")

_CHILD = r"""
import json, sys, time
start = time.perf_counter()
import os
def process_seconds():  # by the kernel's clock (engine.core.console's, kept here: any engine)
    with open("/proc/self/stat", "rb") as stat:
        ticks = int(stat.read().rsplit(b")", 1)[1].split()[19])
    return time.clock_gettime(time.CLOCK_BOOTTIME) - ticks / os.sysconf("SC_CLK_TCK")
spent = {"start-up": process_seconds()}  # the interpreter's own, before any import
active = []

import threading
def timed(owner, name, stage):
    inner = getattr(owner, name)
    def wrapper(*args, **kwargs):
        if threading.current_thread() is not threading.main_thread():
            return inner(*args, **kwargs)  # the texture prefetch's: beside the stages
        t0 = time.perf_counter()
        active.append(stage)
        try:
            return inner(*args, **kwargs)
        finally:
            active.pop()
            dt = time.perf_counter() - t0
            spent[stage] = spent.get(stage, 0.0) + dt
            if active:  # not counted twice: taken out of the enclosing stage
                spent[active[-1]] = spent.get(active[-1], 0.0) - dt
    setattr(owner, name, wrapper)

import engine.ecs.scene as scene_mod, engine.io.scene_xml as xml_mod, engine.io.assets as assets
import engine.ecs.frame as frame_mod, engine.core.paths as paths_mod
import engine.render.offscreen as offscreen
import moderngl
from engine.core.frame import RenderOptions
if sys.argv[5] == "window":
    import pyglet, engine.cli as cli, engine.window.app as app_mod, engine.window.panel as panel
    import engine.window.present as present
imports = time.perf_counter() - start
timed(xml_mod, "read_scene", "XML")
timed(assets.AssetCache, "mesh", "models")
timed(assets, "read_texture", "textures")
timed(scene_mod, "Scene", "scene")
timed(frame_mod, "_PathOverlay", "paths")
timed(paths_mod.PathLevels, "points", "paths")
timed(frame_mod, "build_frame", "frame")
timed(offscreen, "backend_for", "upload")
timed(moderngl.Context, "program", "shaders")
path, backend, width, height = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
if sys.argv[5] == "window":  # engine run, as a user starts it, until its first frame is drawn
    timed(offscreen, "build_frame", "frame")  # offscreen.render_frame's own reference
    timed(present.FramePresenter, "draw_scene", "draw")
    timed(pyglet.gl, "glFinish", "draw")  # the first frame's GL work, waited for
    timed(pyglet.window.Window, "__init__", "window")
    timed(panel.MenuPanel, "draw", "panel")
    timed(panel, "MenuPanel", "panel")
    timed(panel, "available", "panel")
    timed(app_mod, "_choose_backend", "window")  # the window's own GL context for moderngl
    timed(app_mod, "make_window_class", "window")  # importing pyglet.window opens the display
    import engine.window.hud as hud
    timed(hud.TextOverlays, "init_overlays", "hud")
    timed(hud.TextOverlays, "draw_text_overlays", "hud")
    first = {}
    def first_frame():  # called once, as the first frame's line is printed
        first.update(spent, total=real_seconds(), imports=imports)
        return first["total"]
    real_seconds, app_mod.process_seconds = app_mod.process_seconds, first_frame
    cli.main(["run", path, "--backend", backend, "--size", f"{width}x{height}", "--print-fps",
              "--quit-after", "0.3"])
    print(json.dumps(first))
    sys.exit(0)
scene = scene_mod.load_scene(path)
scene.aspect = width / height
scene.update(scene.desc.start_time)
frame = frame_mod.build_frame(scene, width, height, RenderOptions(axes=scene.desc.axes))
target = offscreen.backend_for(scene, backend, width, height)
t0 = time.perf_counter()
target.draw(frame)
target.read_color()
spent["draw"] = time.perf_counter() - t0
spent["imports"] = imports
spent["total"] = process_seconds()
print(json.dumps(spent))
"""

STAGES = ("start-up", "imports", "XML", "models", "textures", "scene", "paths", "window",
          "panel", "hud", "frame", "upload", "shaders", "draw")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", nargs="?", default=str(SOLAR))
    parser.add_argument("--backend", default="gl")
    parser.add_argument("--size", default="1024x768")
    parser.add_argument("--window", action="store_true",
                        help="engine run in a window on a private Xvfb display, until its "
                             "first frame is drawn")
    parser.add_argument("--runs", type=int, default=1, metavar="N",
                        help="cold processes in a row; the table is the median run's")
    args = parser.parse_args(argv)
    if not Path(args.scene).exists():
        print(f"no scene at {args.scene} (the solar system needs ../shared)", file=sys.stderr)
        return 2
    width, height = args.size.lower().split("x")
    env, xvfb = dict(os.environ), None
    if args.window:
        from bench_window import start_xvfb

        xvfb, env = start_xvfb()
    # the bytecode written by an untimed first process, read by the timed ones (docstring)
    env = {k: v for k, v in env.items() if k != "PYTHONDONTWRITEBYTECODE"}
    command = [sys.executable, "-c", _CHILD, args.scene, args.backend, width, height,
               "window" if args.window else "headless"]
    runs = []
    try:
        for k in range(args.runs + 1):
            done = subprocess.run(command, capture_output=True, text=True, timeout=600,
                                  env=env)
            if done.returncode != 0:
                print(done.stderr.strip().splitlines()[-1], file=sys.stderr)
                return 1
            if k:
                runs.append(json.loads(done.stdout.strip().splitlines()[-1]))
    finally:
        if xvfb is not None:
            xvfb.terminate()
    totals = sorted(run["total"] for run in runs)
    spent = next(run for run in runs if run["total"] == totals[(len(totals) - 1) // 2])
    total = spent.pop("total")
    print(f"{Path(args.scene).name}, {args.backend}, {args.size}: first frame, cold process "
          "(the modules' bytecode read)")
    print(f"{'stage':<10} {'s':>7} {'share':>6}")
    for stage in STAGES:
        value = spent.get(stage, 0.0)
        print(f"{stage:<10} {value:7.3f} {value / total:6.1%}")
    other = total - sum(spent.get(s, 0.0) for s in STAGES)
    print(f"{'other':<10} {other:7.3f} {other / total:6.1%}")
    print(f"{'total':<10} {total:7.3f}  (from the process's start: median of {len(runs)} "
          f"run{'s' * (len(runs) > 1)}, all: {', '.join(f'{t:.2f}' for t in totals)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
