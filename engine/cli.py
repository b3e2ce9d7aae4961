"""``engine``: the scene engine's command line.

    engine info SCENE.xml [--assets DIR]...      what a scene holds, and its warnings
    engine validate SCENE.xml [--assets DIR]...  exit 0 when it loads, 2 with the error
    engine render SCENE.xml -o OUT.png [...]     draw a frame headless
    engine run SCENE.xml [--backend gl|soft]     the interactive window
    engine bench SCENE.xml [--backend B] [--frames N] [--size WxH] [--json]
    engine bench --report DIR [--quick]          run time against error: DIR/report.md + plots
    engine check SCENES... --golden DIR [...]    compare renders with golden images (CI)
    engine backends                              the render backends and whether they run here

Every command is a function ``(args) -> exit code`` registered by ``build_parser``; user errors
(EngineError) print one line and exit 2.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import os
import signal
import sys
import time
from pathlib import Path

from engine import __version__
from engine.core.console import KeptWarnings, configure_logging, printable
from engine.core import interrupts
from engine.core.errors import EngineError, Terminated
from engine.core.memory import skip_final_collection
from engine.core.textnum import is_integer, is_number


class _OneLineParser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line and exit code 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def _load(args, backend: str | None = None, drawn: bool = True):
    """(scene, seconds to load, warnings logged while loading); warnings still print.
    ``backend``: the one that will draw, for the memory budget checked before loading;
    ``drawn``: False for a scene only checked or described (no texture levels made ahead)."""
    from engine.ecs.scene import load_scene

    collect = KeptWarnings()
    logging.getLogger().addHandler(collect)
    try:
        start = time.perf_counter()
        scene = load_scene(args.scene, assets=args.assets, strict=args.strict, backend=backend,
                           mipmaps=drawn)
        return scene, time.perf_counter() - start, collect.messages
    finally:
        logging.getLogger().removeHandler(collect)


def _vec(v) -> str:
    return "(" + ", ".join(f"{x:g}" for x in v) + ")"


def info_text(scene, seconds: float, warnings: list[str]) -> str:
    """The report of ``engine info`` (also used by tests)."""
    from engine.core.steps import CurveTranslate, GrowScale, TimedRotate, TimedScale

    cam = scene.camera
    arrays = scene.arrays
    lights = scene.lights()
    timed = [s for steps in arrays.steps for s in steps]
    count = lambda kind: sum(isinstance(s, kind) for s in timed)  # noqa: E731
    aligned = sum(isinstance(s, CurveTranslate) and (s.align or s.outward) for s in timed)
    triangles = sum(scene.meshes.meshes[h].triangle_count for h in arrays.model_mesh.tolist())
    distinct = sum(scene.meshes.meshes[h].triangle_count for h in scene.meshes.base_handles())
    center, radius = scene.bounds()
    lines = [
        f"scene: {scene.path}",
        f"window: {scene.window[0]}x{scene.window[1]}",
        f"camera: {cam.kind} at {_vec(cam.position)} looking at {_vec(cam.look_at)}, up "
        f"{_vec(cam.up)}, fov {cam.fov_deg:g}, near {cam.near:g}, far {cam.far:g}",
        f"lights: {len(lights)}" + "".join(
            f"\n  {light.kind}" + (f" at {_vec(light.position)}" if light.kind != "directional" else "")
            + (f" direction {_vec(light.direction)}" if light.kind != "point" else "")
            + (f" cutoff {light.cutoff_deg:g}" if light.kind == "spot" else "")
            for light in lights),
        f"entities: {len(arrays.entity)} groups, {scene.total_models} models{_skipped(scene)}, "
        f"{len(lights)} lights",
        f"meshes: {len(scene.meshes)} files, {distinct} distinct triangles, {triangles} "
        f"triangles drawn when everything is visible",
        f"textures: {len(scene.textures)}",
        f"animated groups: {len(arrays.animated)} (timed rotations {count(TimedRotate)}, "
        f"Catmull-Rom translations {count(CurveTranslate)} of which {aligned} aligned, "
        f"timed scales {count(TimedScale)}, growing scales {count(GrowScale)})",
        f"bounds: centre {_vec(center)}, radius {radius:g}" if radius >= 0 else "bounds: empty",
        f"files read: {len(scene.desc.files)} XML",
        f"load time: {seconds:.3f} s",
        f"warnings: {len(warnings)}",
        *(f"  {w}" for w in warnings),
    ]
    return "\n".join(lines)


def cmd_info(args) -> int:
    scene, seconds, warnings = _load(args, drawn=False)
    # names and paths come from files: each line printable, the report's own newlines kept
    print("\n".join(printable(line) for line in info_text(scene, seconds, warnings).split("\n")))
    return 0


def cmd_validate(args) -> int:
    scene, _, warnings = _load(args, drawn=False)
    print(f"{printable(str(args.scene))}: valid ({len(scene.arrays.entity)} groups, {scene.total_models} models"
          f"{_skipped(scene)}, {len(warnings)} warnings)")
    return 0


def _skipped(scene) -> str:
    """", N skipped (file missing)" when models were left out, else ""."""
    n = scene.skipped_models
    return f", {n} model{'s' * (n != 1)} skipped (file missing)" if n else ""


def _size(text: str) -> tuple[int, int]:
    w, sep, h = text.lower().partition("x")
    if not (sep and is_integer(w) and is_integer(h) and "-" not in text and int(w) > 0
            and int(h) > 0):
        raise argparse.ArgumentTypeError(f"size must be WIDTHxHEIGHT, e.g. 512x512, got '{text}'")
    return int(w), int(h)


def _seconds(text: str) -> float:
    if not is_number(text):
        raise argparse.ArgumentTypeError(f"time must be a number of seconds, got '{text}'")
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"time must be finite, got '{text}'")
    return value


def _degrees(text: str) -> float:
    if not is_number(text) or not math.isfinite(float(text)):
        raise argparse.ArgumentTypeError(f"expected a finite number of degrees, got '{text}'")
    return float(text)


def _count(text: str) -> int:
    if not is_integer(text) or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got '{text}'")
    return int(text)


def _non_negative(text: str) -> float:
    value = _seconds(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got '{text}'")
    return value


def _positive(text: str) -> float:
    value = _seconds(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got '{text}'")
    return value


def cmd_render(args) -> int:
    from engine.core.frame import RenderOptions
    from engine.render.offscreen import render_frame, save_image

    from engine.backends import choose

    drawing, why = choose(args.backend)  # once: the budget, the message and the summary
    animation = args.frames > 1 or "%" in args.output.name
    if animation:
        _check_animation_output(args.output)
    with _local_farm(args, args.frames if animation else 1, drawing.name) as farm, \
            _cluster_farm(args if animation else None) as cluster:
        if cluster is not None:  # its workers load the scene while this process does
            from engine.render.farm import SceneJob

            cluster.prepare(SceneJob(scene=os.path.abspath(args.scene),
                                     assets=tuple(os.path.abspath(a) for a in args.assets)))
        scene, _, _ = _load(args, drawing.name)
        options = RenderOptions(polygon=args.polygon, axes=scene.desc.axes and not args.no_axes,
                                curves=not args.no_curves, bounds=args.bounds,
                                normals=args.normals, cull_back=not args.no_cull,
                                lod=not args.no_lod, shading=args.shading,
                                texture_filter=args.texture_filter)
        if args.time is None:
            args.time = scene.desc.start_time
        if args.backend == "auto":
            print(f"engine: {why}", file=sys.stderr)
        if not animation:
            used = render_frame(scene, args.time, args.size, options, backend=args.backend)
            image = used.read_color()
            save_image(image, args.output)
            print(f"wrote {args.output}: {image.shape[1]}x{image.shape[0]} at t = "
                  f"{args.time:g} s, {scene.drawn_models}/{scene.total_models} models drawn"
                  f"{_skipped(scene)} ({used.name} backend)")
            return 0
        from engine.render.offscreen import render_animation

        def progress(i, n):
            bar = "#" * (30 * i // n)
            print(f"\r[{bar:<30}] {i}/{n} frames", end="", file=sys.stderr, flush=True)

        render_animation(scene, args.output, args.frames, args.fps, args.time, args.size,
                         options, args.backend, progress if sys.stderr.isatty() else None,
                         farm=cluster or farm)
        workers = (f"{cluster.workers} cluster workers" if cluster else
                   f"{farm.workers} workers" if farm else "1 worker")
        print(f"wrote {args.output}: {args.frames} frames at {args.fps:g} fps from t = "
              f"{args.time:g} s ({drawing.name} backend, {workers})")
        return 0


@contextlib.contextmanager
def _local_farm(args, frames: int, backend: str, preload: bool = True):
    """The worker processes of ``--workers`` (default: every core, at most one per frame or
    scene), started now so that they load the scene while this process does (``preload``);
    None for one worker, one frame, or a ``--cluster``."""
    from engine.core.errors import UsageError
    from engine.render.farm import LocalFarm, SceneJob, default_workers

    if args.cluster is not None and args.workers is not None:
        raise UsageError("--workers is for this machine; a --cluster has its own workers")
    workers = args.workers if args.workers is not None else default_workers(frames)
    if args.cluster is not None or frames < 2 or workers < 2:
        yield None
        return
    job = SceneJob(scene=os.path.abspath(args.scene),
                   assets=tuple(os.path.abspath(a) for a in args.assets), backend=backend) \
        if preload else None
    with LocalFarm(min(workers, frames), preload_job=job) as farm:
        yield farm


@contextlib.contextmanager
def _cluster_farm(args):
    """The Dask cluster of ``--cluster``, connected now (an unreachable one fails before
    anything is loaded); None without one, or without ``args``."""
    if args is None or args.cluster is None:
        yield None
        return
    from engine.render.cluster import ClusterFarm

    with ClusterFarm(args.cluster) as farm:
        yield farm


def _check_animation_output(path: Path) -> None:
    from engine.core.errors import UsageError

    if "%" not in path.name and path.suffix.lower() not in (".gif", ".webp"):
        raise UsageError(f"an animation is written as .gif, .webp or a pattern like "
                         f"frames_%04d.png, not '{path}'")


def cmd_run(args) -> int:
    from engine.backends import backend_class

    if args.backend not in ("auto", "gl", "soft"):
        backend_class(args.backend)  # an unknown name: one line, exit 2
    scene, _, _ = _load(args)
    from engine.core.frame import RenderOptions
    from engine.window.present import WindowGLError

    try:
        import pyglet

        pyglet.options["debug_gl"] = False  # the window checks the error flag once a frame
        from engine.window import run

        done = run(scene, args.backend, quit_after=args.quit_after,
                   options=RenderOptions(shading=args.shading, axes=scene.desc.axes,
                                         texture_filter=args.texture_filter),
                   t=scene.desc.start_time if args.time is None else args.time,
                   paused=args.pause, size=args.size, print_fps=args.print_fps,
                   panel=not args.no_panel, vsync=args.vsync)
    except WindowGLError as exc:
        print(f"engine: {exc} (try --backend soft)", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - no display, no GL: say so in one line
        if type(exc).__name__ in ("NoSuchDisplayException", "NoSuchConfigException"):
            print("engine: no display to open a window on (DISPLAY is not set); render headless "
                  "instead: engine render SCENE.xml -o out.png", file=sys.stderr)
            return 2
        raise
    if args.print_fps and done["fps_median"] is not None:
        print(f"fps median {done['fps_median']:.1f} over {done['seconds']} s, "
              f"{done['frames']} frames ({done['backend']} backend)")
    return 0


def cmd_bench(args) -> int:
    if args.report is not None:
        from engine.report import write_report

        # the report's ladders fix their own options: a timing flag would be silently ignored
        ignored = [("a SCENE.xml" if dest == "scene" else "--" + dest.replace("_", "-"))
                   for dest, default in args.timing_defaults.items()
                   if getattr(args, dest) != default]
        if ignored:
            print(f"engine bench: --report DIR writes its own fixed runs; drop "
                  f"{', '.join(ignored)}", file=sys.stderr)
            return 2

        if args.teapot is not None and not args.teapot.is_file():
            print(f"engine bench: no teapot file at {printable(str(args.teapot))}",
                  file=sys.stderr)
            return 2
        done = write_report(args.report, args.quick, teapot=args.teapot,
                            progress=lambda line: print(line, file=sys.stderr, flush=True))
        print("\n".join(done["files"]))
        return 0
    if args.scene is None or args.quick or args.teapot is not None:
        alone = "--quick" if args.quick else "--teapot" if args.teapot is not None else None
        print("engine bench: " + (f"{alone} goes with --report DIR" if alone else
                                  "give a SCENE.xml to time, or --report DIR"), file=sys.stderr)
        return 2
    from engine.bench import bench, report

    start = time.perf_counter()
    result = bench(args.scene, args.backend, args.frames, args.size, args.assets, start,
                   lod=not args.no_lod, orbit_deg=args.orbit, shading=args.shading,
                   texture_filter=args.texture_filter, readback=not args.no_readback)
    print(report(result, args.json))
    return 0


def cmd_check(args) -> int:
    from engine.backends import choose
    from engine.render.check_report import write_check_report
    from engine.render.golden import failed, relative, run_check, scene_list, summary

    start = time.perf_counter()
    scenes = scene_list(args.scenes)
    if not scenes:
        print("engine check: no scenes given (files, or folders holding *.xml)", file=sys.stderr)
        return 2
    backend = choose(args.backend)[0].name
    times = args.time or [None]
    look = {"shading": args.shading, "texture_filter": args.texture_filter}
    with _local_farm(args, len(scenes), backend, preload=False) as farm, \
            _cluster_farm(args) as cluster:
        results = run_check(scenes, args.golden, times, cluster or farm, backend=backend,
                            size=args.size, assets=args.assets, look=look,
                            max_mae=args.max_mae, update=args.update,
                            say=lambda text: print(printable(text), flush=True))
    seconds = time.perf_counter() - start
    settings = {"backend": backend, "size": args.size, "times": times,
                "max_mae": args.max_mae, "golden": str(args.golden), "update": args.update,
                **look}
    written = write_check_report(results, args.report, settings, seconds)
    print(f"{summary(results, seconds)}; report: {relative(written['html'])}")
    return 1 if failed(results) else 0


def cmd_backends(args) -> int:
    from engine.backends import describe

    for name, ok, why in describe():
        print(f"{name:8s} {'available' if ok else 'unavailable'}  {why}")
    return 0


def _scene_arguments(parser: argparse.ArgumentParser, optional: bool = False) -> None:
    parser.add_argument("scene", type=Path, metavar="SCENE.xml", help="the XML world file",
                        nargs="?" if optional else None)
    parser.add_argument("--assets", type=Path, action="append", default=[], metavar="DIR",
                        help="another folder to look for models and textures in (repeatable)")
    parser.add_argument("--strict", action="store_true", help="treat warnings as errors")


def _farm_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--workers", type=_count, default=None, metavar="K",
                        help="worker processes drawing frames at once (default: every core; "
                             "1: draw them in this process)")
    parser.add_argument("--cluster", default=None, metavar="tcp://HOST:PORT",
                        help="draw on the workers of this Dask scheduler instead (the scene's "
                             "files are shipped to them; needs the [cluster] extra)")


def _look_arguments(parser: argparse.ArgumentParser) -> None:
    from engine.core.frame import SHADING_MODES, TEXTURE_FILTERS, RenderOptions

    default = RenderOptions()
    parser.add_argument("--shading", choices=SHADING_MODES, default=default.shading,
                        help="phong: light every pixel (default); gouraud: light the vertices "
                             "and interpolate, as the fixed-function pipeline of the teacher's "
                             "screenshots")
    parser.add_argument("--texture-filter", choices=TEXTURE_FILTERS,
                        default=default.texture_filter,
                        help="texture minification: trilinear mipmaps (default), bilinear on "
                             "the full-size image only (unmipmapped, the teacher's look) or "
                             "nearest texel")


def build_parser() -> argparse.ArgumentParser:
    parser = _OneLineParser(
        prog="engine",
        description="A 3D scene-graph engine for XML scenes (Computação Gráfica).",
    )
    parser.add_argument("--version", action="version", version=f"engine {__version__}")
    commands = parser.add_subparsers(metavar="COMMAND", parser_class=_OneLineParser)
    info = commands.add_parser("info", help="what a scene holds: camera, lights, counts, bounds, "
                               "warnings")
    _scene_arguments(info)
    info.set_defaults(run=cmd_info)
    validate = commands.add_parser("validate", help="check a scene: exit 0 if it loads, 2 with "
                                   "the error")
    _scene_arguments(validate)
    validate.set_defaults(run=cmd_validate)
    render = commands.add_parser("render", help="draw one frame of a scene to an image, headless")
    _scene_arguments(render)
    render.add_argument("-o", "--output", required=True, type=Path, metavar="OUT.png")
    render.add_argument("--backend", default="auto",
                        help="soft, gl or auto (default: gl if it can run here, else soft)")
    render.add_argument("--size", type=_size, default=None, metavar="WxH",
                        help="image size (default: the scene's window)")
    render.add_argument("--time", type=_seconds, default=None, metavar="SECONDS",
                        help="scene time (default: the scene's <window time>, else 0)")
    render.add_argument("--frames", type=_count, default=1, metavar="N",
                        help="render N frames (an animation: .gif, .webp or frames_%%04d.png)")
    render.add_argument("--fps", type=_positive, default=25.0, metavar="F",
                        help="frames per second of an animation (default 25)")
    _farm_arguments(render)
    render.add_argument("--polygon", choices=("auto", "fill", "line"), default="auto",
                        help="auto: filled (lit with lights, else unlit) unless the scene has "
                             "no lights, textures or colours: then a white wireframe")
    render.add_argument("--no-axes", action="store_true",
                        help="hide the X/Y/Z axes (a scene's <window axis=\"false\"> does too)")
    render.add_argument("--no-curves", action="store_true", help="hide the Catmull-Rom paths")
    render.add_argument("--no-cull", action="store_true", help="draw back faces too")
    render.add_argument("--bounds", action="store_true", help="show bounding spheres")
    render.add_argument("--normals", action="store_true", help="show vertex normals")
    render.add_argument("--no-lod", action="store_true",
                        help="always draw full meshes (no coarser levels of detail)")
    _look_arguments(render)
    render.set_defaults(run=cmd_render)
    from engine.window import HELP

    run = commands.add_parser("run", help="open a window: fly the camera, toggle the views, "
                              "click to pick (F1 in the window lists the keys)",
                              epilog="keys in the window:\n" + HELP,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    _scene_arguments(run)
    run.add_argument("--backend", default="auto", help="gl, soft or auto (default auto)")
    run.add_argument("--quit-after", type=_positive, default=None, metavar="SECONDS",
                     help="close the window after this long (demos, smoke tests)")
    run.add_argument("--time", type=_seconds, default=None, metavar="SECONDS",
                     help="start the scene's clock here (default: the scene's <window time>, "
                          "else 0)")
    run.add_argument("--pause", action="store_true", help="start with the clock paused (P)")
    run.add_argument("--size", type=_size, default=None, metavar="WxH",
                     help="the window's size (default: the scene's <window>)")
    run.add_argument("--print-fps", action="store_true",
                     help="print when the first frame was drawn (seconds from the process's "
                          "start), the frame rate every second, and its median at exit")
    run.add_argument("--no-panel", action="store_true",
                     help="the text HUD instead of the Menu panel")
    run.add_argument("--vsync", action="store_true",
                     help="wait for the display's refresh (default: draw as fast as it can)")
    _look_arguments(run)
    run.set_defaults(run=cmd_run)
    bench = commands.add_parser("bench", help="frame-time statistics of a scene (table or --json)")
    _scene_arguments(bench, optional=True)  # not with --report
    bench.add_argument("--backend", default="auto", help="gl, soft or auto (default auto)")
    bench.add_argument("--frames", type=_count, default=100, metavar="N")
    bench.add_argument("--size", type=_size, default=None, metavar="WxH")
    bench.add_argument("--json", action="store_true", help="one JSON object instead of a table")
    bench.add_argument("--no-lod", action="store_true", help="always draw full meshes")
    _look_arguments(bench)
    bench.add_argument("--orbit", type=_degrees, default=0.0, metavar="DEG",
                       help="turn the camera DEG degrees about its lookAt point every frame "
                            "(a moving view: nothing cached per view survives)")
    bench.add_argument("--no-readback", action="store_true",
                       help="do not read each frame's pixels back (wait for the GPU instead), "
                            "as a window does; by default they are read, as engine render does")
    timing = ("scene", "backend", "frames", "size", "no_lod", "orbit", "shading",
              "texture_filter", "json", "no_readback")  # what --report does not use
    bench.add_argument("--report", type=Path, default=None, metavar="DIR",
                       help="instead of timing a scene, write DIR/report.md (run time against "
                            "error of primitives, renderers and path previews) and its plots")
    bench.add_argument("--quick", action="store_true",
                       help="with --report: small ladders only (about 20 s)")
    bench.add_argument("--teapot", type=Path, default=None, metavar="PATH",
                       help="with --report: the Bezier patch file measured (default: the "
                            "bundled Newell teapot)")
    bench.set_defaults(run=cmd_bench,
                       timing_defaults={dest: bench.get_default(dest) for dest in timing})
    check = commands.add_parser("check", help="render scenes and compare them with golden "
                                "images (exit 1 when one differs); --update writes them")
    check.add_argument("scenes", nargs="+", type=Path, metavar="SCENE.xml|DIR",
                       help="scene files, or folders: every *.xml below them")
    check.add_argument("--golden", type=Path, required=True, metavar="DIR",
                       help="the golden PNGs, named after each scene's path below the scenes' "
                            "common folder (NAME.png, NAME.tT.png for --time T)")
    check.add_argument("--update", action="store_true",
                       help="write the renders as the new goldens instead of comparing")
    check.add_argument("--time", type=_seconds, action="append", default=None,
                       metavar="SECONDS", help="check the scenes at this time (repeatable; "
                                               "default: each scene's own start time)")
    check.add_argument("--backend", default="soft",
                       help="soft (default: the same pixels on every machine), gl or auto")
    check.add_argument("--size", type=_size, default=None, metavar="WxH",
                       help="image size (default: each scene's window)")
    check.add_argument("--max-mae", type=_non_negative, default=1.0, metavar="X",
                       help="the largest mean absolute difference per channel (0-255) that "
                            "passes (default 1.0)")
    check.add_argument("--report", type=Path, default=Path("check-report"), metavar="DIR",
                       help="where report.json, index.html and the images of what did not "
                            "pass are written (default ./check-report)")
    check.add_argument("--assets", type=Path, action="append", default=[], metavar="DIR",
                       help="another folder to look for models and textures in (repeatable)")
    _farm_arguments(check)
    _look_arguments(check)
    check.set_defaults(run=cmd_check)
    backends = commands.add_parser("backends", help="list the render backends and whether "
                                   "they can run here")
    backends.set_defaults(run=cmd_backends)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help / --version (0) or a one-line usage error (2)
        return int(exc.code or 0)
    command = getattr(args, "run", None)
    if command is None:
        parser.print_help(sys.stderr)
        return 2
    configure_logging()
    previous = {}
    with contextlib.suppress(ValueError):  # not the main thread (a test): leave the signals be
        for signum in (signal.SIGINT, signal.SIGTERM):
            inherited = signal.getsignal(signum)
            if signum == signal.SIGINT and inherited is not signal.default_int_handler:
                continue  # Ctrl-C ignored (nohup) or handled by whoever runs us: left so
            previous[signum] = signal.signal(signum, interrupts.handler)
    try:
        code = command(args)
        interrupts.check()  # a signal whose exception Python dropped on the way (interrupts)
        return code
    except EngineError as exc:
        print(f"engine: {printable(str(exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # Ctrl-C or a kill: outputs are atomic, nothing is left
        interrupts.taken()
        what = "terminated" if isinstance(exc, Terminated) else "interrupted"
        bar = command is cmd_render and args.frames > 1 and sys.stderr.isatty()
        print(("\n" if bar else "") + f"engine: {what}", file=sys.stderr)  # off the progress bar
        return 143 if isinstance(exc, Terminated) else 130
    except BrokenPipeError:  # `engine info x.xml | head`: the reader left; nothing to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    finally:
        for signum, before in previous.items():
            signal.signal(signum, before)


def entry() -> int:
    """The ``engine`` program (its console script and ``python -m engine.cli``): main(), then
    the end of the process without the interpreter's final collection.  A caller that goes on
    after main() keeps its collector."""
    code = main()
    skip_final_collection()
    return code


if __name__ == "__main__":
    sys.exit(entry())
