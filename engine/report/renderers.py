"""Section 2: per renderer, frame time against image error, across resolutions and meshes.

The scene is a lit, textured sphere (a point light with a specular highlight, a checker texture)
filling most of a square view, its mesh written by the project's generator at several
tessellations into a temporary folder.  The reference image for a resolution R is the soft
backend at 4x supersampling: the sphere at :data:`REFERENCE_FACTOR` times the finest tessellation
drawn at 4R x 4R, box-filtered to R x R (float64 means of 4 x 4 blocks, rounded to uint8 since the
image metrics compare 8-bit images).  Each backend's image is compared with it by
engine.render.metrics (``mae``: mean absolute difference per channel in 0-255 units;
``fraction_over``: share of pixels off by more than 32 in some channel).

Frame time is the median of a few frames after a first one (the upload) of ``render_frame`` plus
the read-back: the scene update, batching, drawing and reading the colour buffer, which is what a
user waits for per image.

    result = {"sizes", "levels", "backends", "reference": {size: {"level", "triangles",
              "time_s"}}, "rows": [row, ...], "notes": [str, ...]}
    row = {"backend", "size", "level", "triangles", "frame_s", "mae", "frac_over_32"}
    devices = {backend: what draws, e.g. the OpenGL renderer string}
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from engine.report.tables import markdown_table, ms

TITLE = "Renderers: frame time against image error"
FIGURE = "renderers.png"
BACKENDS = ("soft", "gl")
SIZES, QUICK_SIZES = (128, 256, 512), (64, 128, 256)
LEVELS, QUICK_LEVELS = (8, 16, 32, 64, 128), (8, 16, 32)
FRAMES, QUICK_FRAMES = 5, 3
SUPERSAMPLE = 4
#: The reference sphere has this many times the finest measured level's slices and stacks.
REFERENCE_FACTOR = 4

_SCENE = """<world>
    <window width="256" height="256" />
    <camera>
        <position x="0" y="1.2" z="3.2" />
        <lookAt x="0" y="0" z="0" />
        <up x="0" y="1" z="0" />
        <projection fov="40" near="1" far="100" />
    </camera>
    <lights> <light type="point" posX="2" posY="3" posZ="3" /> </lights>
    <group>
        <transform> <rotate angle="20" x="0" y="1" z="0" /> </transform>
        <models>
            <model file="{model}">
                <texture file="checker.png" />
                <color>
                    <diffuse R="220" G="220" B="220" /> <ambient R="40" G="40" B="40" />
                    <specular R="120" G="120" B="120" /> <shininess value="40" />
                </color>
            </model>
        </models>
    </group>
</world>
"""


def _options():
    from engine.core.frame import RenderOptions

    # Only the sphere: no axes or paths, and every triangle drawn (no levels of detail).
    return RenderOptions(axes=False, curves=False, lod=False)


def checker_texture(width: int = 256, height: int = 128, cells=(16, 8)) -> np.ndarray:
    """(height, width, 3) uint8: cream and blue squares, ``cells`` (along u, along v)."""
    u, v = np.meshgrid((np.arange(width) + 0.5) / width, (np.arange(height) + 0.5) / height)
    odd = (np.floor(u * cells[0]) + np.floor(v * cells[1])) % 2 == 1
    return np.where(odd[..., None], np.uint8([45, 95, 170]), np.uint8([235, 230, 215]))


def write_sphere_scene(folder: Path, level: int) -> tuple[Path, int]:
    """Write ``sphere_N.3d`` (radius 1, N slices and stacks, by the generator) and its scene
    ``sphere_N.xml`` into ``folder`` (which holds checker.png); returns (scene path, triangles)."""
    from engine.io import write_3d
    from generator.registry import default_registry

    mesh = default_registry().get("sphere").generate(radius=1.0, slices=level, stacks=level)
    model = folder / f"sphere_{level}.3d"
    write_3d(model, mesh, comment=f"sphere 1 {level} {level}")
    scene = folder / f"sphere_{level}.xml"
    scene.write_text(_SCENE.format(model=model.name), encoding="utf-8")
    return scene, mesh.triangle_count


def box_downsample(image: np.ndarray, factor: int) -> np.ndarray:
    """Mean of each ``factor`` x ``factor`` block, rounded: (H f, W f, 3) uint8 -> (H, W, 3) uint8."""
    h, w = image.shape[0] // factor, image.shape[1] // factor
    blocks = image.reshape(h, factor, w, factor, 3).astype(np.float64)
    return np.rint(blocks.mean(axis=(1, 3))).astype(np.uint8)


def available_backends(names=BACKENDS) -> tuple[list[str], list[str]]:
    """(backends that can run here, notes saying why the others cannot)."""
    from engine.backends import backend_class
    from engine.core.errors import EngineError

    ok, notes = [], []
    for name in names:
        try:
            runs, why = backend_class(name).availability()
        except EngineError as exc:
            runs, why = False, str(exc)
        if runs:
            ok.append(name)
        else:
            notes.append(f"The {name} backend was skipped: {why}.")
    return ok, notes


def _frames(scene, size: int, backend: str, frames: int):
    """(median seconds per frame, last image, the backend instance) after one warm-up frame."""
    from engine.render.offscreen import render_frame

    options = _options()
    target = render_frame(scene, 0.0, (size, size), options, backend)
    image = target.read_color()
    times = []
    for _ in range(frames):
        start = time.perf_counter()
        target = render_frame(scene, 0.0, (size, size), options, backend)
        image = target.read_color()
        times.append(time.perf_counter() - start)
    return float(np.median(times)), image, target


def _device(target) -> str:
    """What draws for a backend instance: the OpenGL renderer string, or 'numpy (CPU)'."""
    ctx = getattr(target, "ctx", None)
    if ctx is None:
        return "numpy (CPU)"
    try:
        with ctx:  # glGetString answers only while the context is current
            return str(ctx.info.get("GL_RENDERER") or "OpenGL")
    except Exception:  # noqa: BLE001 - a description only
        return "OpenGL"


def _close(targets: dict) -> None:
    for target in targets.values():
        target.close()
    targets.clear()


def _references(folder: Path, sizes, level: int, progress) -> tuple[dict, dict]:
    """{size: reference image} and {size: {"level", "triangles", "time_s"}}."""
    from engine.ecs.scene import load_scene
    from engine.render.offscreen import render_frame

    path, triangles = write_sphere_scene(folder, level)
    scene = load_scene(path)
    images, info = {}, {}
    target = None
    for size in sizes:
        start = time.perf_counter()
        big = SUPERSAMPLE * size
        target = render_frame(scene, 0.0, (big, big), _options(), "soft")
        images[size] = box_downsample(target.read_color(), SUPERSAMPLE)
        info[size] = {"level": level, "triangles": triangles,
                      "time_s": time.perf_counter() - start}
        if progress:
            progress(f"  reference {size}x{size} ({big}x{big}, {triangles:,} triangles): "
                     f"{info[size]['time_s']:.1f} s")
    if target is not None:
        target.close()
    return images, info


def measure(quick: bool, progress=None, backends=BACKENDS) -> dict:
    """Render the sphere at every level, size and available backend; compare with the reference."""
    from PIL import Image

    from engine.ecs.scene import load_scene
    from engine.render.metrics import fraction_over, mae

    sizes = QUICK_SIZES if quick else SIZES
    levels = QUICK_LEVELS if quick else LEVELS
    frames = QUICK_FRAMES if quick else FRAMES
    names, notes = available_backends(backends)
    rows: list[dict] = []
    info: dict[str, str] = {}
    with tempfile.TemporaryDirectory(prefix="engine-report-") as tmp:
        folder = Path(tmp)
        Image.fromarray(checker_texture()).save(folder / "checker.png")
        refs, ref_info = _references(folder, sizes, REFERENCE_FACTOR * max(levels), progress)
        for level in levels:
            start = time.perf_counter()
            path, triangles = write_sphere_scene(folder, level)
            scene = load_scene(path)
            targets: dict = {}
            for size in sizes:
                for name in list(names):
                    try:
                        frame_s, image, targets[name] = _frames(scene, size, name, frames)
                    except Exception as exc:  # noqa: BLE001 - a context lost mid-run: say so
                        names.remove(name)
                        targets.pop(name, None)  # closed already when the size changed
                        notes.append(f"The {name} backend failed and was dropped: "
                                     f"{type(exc).__name__}: {exc}")
                        continue
                    info.setdefault(name, _device(targets[name]))
                    rows.append({"backend": name, "size": size, "level": level,
                                 "triangles": triangles, "frame_s": frame_s,
                                 "mae": mae(image, refs[size]),
                                 "frac_over_32": fraction_over(image, refs[size], 32)})
            _close(targets)
            if progress:
                progress(f"  sphere {level}x{level} ({triangles:,} triangles): "
                         f"{time.perf_counter() - start:.1f} s")
    return {"sizes": list(sizes), "levels": list(levels), "backends": names,
            "devices": info, "reference": ref_info, "rows": rows, "notes": notes}


def markdown(result: dict) -> str:
    """The section's text: the set-up, then one table per resolution (backends side by side)."""
    names = result["backends"]
    any_ref = next(iter(result["reference"].values()), None)
    parts = [
        "A lit, textured sphere (point light with a specular highlight, a 256×128 checker "
        "texture) fills most of a square view. The reference for each resolution is the soft "
        f"backend at {SUPERSAMPLE}× supersampling ({SUPERSAMPLE}R × {SUPERSAMPLE}R, box-filtered "
        "to R × R)"
        + (f" with {any_ref['level']} slices and stacks ({any_ref['triangles']:,} triangles)"
           if any_ref else "")
        + ". *ms* is the median time of a frame (scene update, batching, drawing, read-back) "
        "after a first one; *MAE* the mean absolute difference from the reference per channel "
        "(0–255); *>32* the percentage of pixels off by more than 32 in some channel. The error "
        "left at fine meshes is aliasing (no anti-aliasing: edge and texture pixels), which "
        "shrinks with resolution.",
    ]
    columns = ["n", "triangles"]
    for name in names:
        columns += [f"{name} ms", f"{name} MAE", f"{name} >32 %"]
    index = {(r["backend"], r["size"], r["level"]): r for r in result["rows"]}
    for size in result["sizes"]:
        ref = result["reference"].get(size)
        rows = []
        for level in result["levels"]:
            first = next((index[(b, size, level)] for b in names if (b, size, level) in index),
                         None)
            if first is None:
                continue
            cells = [level, f"{first['triangles']:,}"]
            for name in names:
                r = index.get((name, size, level))
                cells += (["-"] * 3 if r is None else
                          [ms(r["frame_s"]), f"{r['mae']:.3f}", f"{100 * r['frac_over_32']:.2f}"])
            rows.append(cells)
        title = f"### {size} × {size}"
        if ref:
            title += f" (reference: {ref['time_s']:.2f} s to upload and draw)"
        parts.append(title + "\n\n" + markdown_table(columns, rows))
    devices = result.get("devices", {})
    if devices:
        parts.append("Drawn by: " + "; ".join(f"{k}: {v}" for k, v in devices.items()) + ".")
    parts.extend(result["notes"])
    return "\n\n".join(parts)


def figure(result: dict, plt):
    """Two log-log panels: image error against frame time (a line per backend and resolution,
    along the tessellation levels), and image error against triangles."""
    from engine.report.plots import COLORS, panels, small_labels

    fig, (speed, mesh) = panels(plt, 2)
    styles = {"soft": ("o", "-"), "gl": ("s", "--")}
    for color, size in zip(COLORS, result["sizes"]):
        for name in result["backends"]:
            rows = [r for r in result["rows"] if r["backend"] == name and r["size"] == size]
            if not rows:
                continue
            marker, line = styles.get(name, ("^", ":"))
            label = f"{name} {size}²"
            speed.loglog([1e3 * r["frame_s"] for r in rows], [r["mae"] for r in rows],
                         marker=marker, ls=line, ms=3, color=color, label=label)
            mesh.loglog([r["triangles"] for r in rows], [r["mae"] for r in rows],
                        marker=marker, ls=line, ms=3, color=color, label=label)
    speed.set(xlabel="frame time (ms)", ylabel="MAE against the 4× supersampled reference",
              title="error against frame time (points: tessellations)")
    mesh.set(xlabel="triangles", ylabel="MAE (0-255 per channel)",
             title="error against triangle count")
    small_labels(speed, mesh)
    speed.legend(fontsize=7, ncol=2, loc="lower left")
    return fig
