"""``engine bench``: frame-time statistics of a scene with a backend, as a table or JSON.

Time to first frame counts from the start of loading to the first image read back.  Per frame:
the systems (animation, transforms, bounds, culling: Scene.timings), batching (FrameData),
drawing (the backend; by default with the image read back, as ``engine render`` does, so GL work
is finished; ``readback=False`` waits for the GPU with glFinish instead and transfers nothing,
as a window does), draw calls (one per batch, plus one per overlay: axes, near paths, normals;
one per path draw, static and moving; one for all bounding spheres), line segments drawn (paths and overlays) and drawn entities.
"""

from __future__ import annotations

import json
import time

import numpy as np

from engine.core.frame import RenderOptions
from engine.ecs.frame import build_frame
from engine.render.offscreen import backend_for


def _orbit(camera, degrees: float) -> None:
    """Turn the camera's position about its lookAt point, around its up axis."""
    axis = np.asarray(camera.up, np.float64)
    axis = axis / max(np.linalg.norm(axis), 1e-300)
    a = np.radians(degrees)
    r = np.asarray(camera.position, np.float64) - camera.look_at
    r = (r * np.cos(a) + np.cross(axis, r) * np.sin(a) + axis * (axis @ r) * (1 - np.cos(a)))
    camera.position = np.asarray(camera.look_at, np.float64) + r


def bench(scene_path, backend: str, frames: int, size=None, assets=None, load_start=None,
          lod: bool = True, orbit_deg: float = 0.0, shading: str = "phong",
          texture_filter: str = "trilinear", readback: bool = True, curves: bool = True) -> dict:
    from engine.ecs.scene import load_scene

    start = load_start if load_start is not None else time.perf_counter()
    scene = load_scene(scene_path, assets=assets)
    width, height = size or scene.window
    scene.aspect = width / height
    options = RenderOptions(lod=lod, shading=shading, texture_filter=texture_filter,
                            progressive=True,  # frames as the window draws them
                            axes=scene.desc.axes, curves=curves)
    start_time = scene.desc.start_time  # the clock runs from the scene's own start
    target = None
    rows = []
    first = None
    for i in range(frames + 1):
        t0 = time.perf_counter()
        if orbit_deg and i:
            _orbit(scene.camera, orbit_deg)
        scene.update(start_time + i / 60)
        t1 = time.perf_counter()
        frame = build_frame(scene, width, height, options)
        t2 = time.perf_counter()
        if target is None:
            target = backend_for(scene, backend, width, height)
        target.draw(frame)
        if readback or first is None:
            target.read_color()
        else:
            target.finish()
        t3 = time.perf_counter()
        if first is None:
            first = t3 - start
            continue  # the first frame (uploads) is reported apart
        rows.append((t3 - t0, dict(scene.timings), t2 - t1, t3 - t2,
                     len(frame.batches) + len(frame.overlays) + len(frame.paths)
                     + (1 if len(frame.bounds) else 0),
                     sum(int((d.paths.count[d.which, d.level] - 1).sum()) for d in frame.paths)
                     + sum(len(o.colors) for o in frame.overlays)))
    total = np.array([r[0] for r in rows]) * 1e3
    systems = {k: float(np.mean([r[1][k] for r in rows])) for k in rows[0][1]} if rows else {}
    return {
        "backend": target.name if target else backend,
        "size": [width, height],
        "frames": len(rows),
        "fps_mean": float(1e3 / total.mean()) if len(total) else 0.0,
        "frame_ms_mean": float(total.mean()) if len(total) else 0.0,
        "frame_ms_median": float(np.median(total)) if len(total) else 0.0,
        "frame_ms_p95": float(np.percentile(total, 95)) if len(total) else 0.0,
        "systems_ms": systems,
        "batching_ms": float(np.mean([r[2] for r in rows]) * 1e3) if rows else 0.0,
        "draw_ms": float(np.mean([r[3] for r in rows]) * 1e3) if rows else 0.0,
        "draw_calls": int(np.median([r[4] for r in rows])) if rows else 0,
        "line_segments": int(np.median([r[5] for r in rows])) if rows else 0,
        "drawn_entities": scene.drawn_models,
        "total_entities": scene.total_models,
        "first_frame_s": float(first),
        "lod": lod,
        "orbit_deg": orbit_deg,
        "shading": shading,
        "texture_filter": texture_filter,
        "readback": readback,
        "motion_frames": int(getattr(target, "motion_frames", 0)),
        "triangles": int(sum(scene.meshes.meshes[b.mesh].triangle_count * len(b.models)
                             for b in frame.batches)),
        # levels of detail whose distance to their mesh moving frames measured (choose_lods)
        "lod_levels_measured": len(scene.meshes.measured),
        "lod_levels": sum(len(chain) for chain in scene.meshes.lods.values()),
    }


def report(result: dict, as_json: bool) -> str:
    if as_json:
        return json.dumps(result)
    r = result
    systems = ", ".join(f"{k.replace('System', '').lower()} {v:.2f}" for k, v in r["systems_ms"].items())
    return "\n".join([
        f"backend {r['backend']}, {r['size'][0]}x{r['size'][1]}, {r['frames']} frames",
        f"frame time: mean {r['frame_ms_mean']:.2f} ms ({r['fps_mean']:.1f} FPS), median "
        f"{r['frame_ms_median']:.2f} ms, p95 {r['frame_ms_p95']:.2f} ms",
        f"per frame: systems ({systems}) ms, batching {r['batching_ms']:.2f} ms, draw "
        f"{r['draw_ms']:.2f} ms",
        f"draw calls {r['draw_calls']}, drawn entities {r['drawn_entities']}/{r['total_entities']}, "
        f"{r['triangles']} triangles (LOD {'on' if r['lod'] else 'off'}, {r['shading']} shading, "
        f"{r['texture_filter']} textures)",
        "pixels read back every frame (as engine render; --no-readback leaves that out)"
        if r["readback"] else "pixels not read back (--no-readback: the GPU waited for instead)",
        *([f"paths in motion as in the window: chords already lit left out in "
           f"{r['motion_frames']} of {r['frames']} frames (--no-lod draws every chord)"]
          if r.get("motion_frames") else []),
        *([f"levels of detail in motion as in the window: {r['lod_levels_measured']} of "
           f"{r['lod_levels']} levels chosen by their measured error (at rest: their bound)"]
          if r.get("lod_levels_measured") else []),
        f"time to first frame: {r['first_frame_s']:.3f} s"
        + (f"; camera turning {r['orbit_deg']:g} deg per frame" if r["orbit_deg"] else ""),
    ])
