"""Scene -> FrameData: the visible models batched by (mesh, texture), the lights, the paths, the
overlays.

Runs after ``Scene.update(t)``: it reads the culling result and the world matrices and makes no
esper queries per frame (lights and curve geometry are collected once per scene and cached).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from engine.core.frame import LOD_PIXELS, Batch, FrameData, LightData, Lines, RenderOptions
from engine.core.indices import distinct
from engine.core.normals import directions
from engine.core.paths import (PATH_ERROR, PathDraw, choose_levels, chunk_spheres, stretch,
                               strip_frames)
from engine.core.steps import CurveTranslate, is_timed
from engine.core.transforms import cofactor3, static_step_matrix
from engine.core.zorder import spatial_order
from engine.io import path_cache

AXIS_LENGTH = 100_000.0
CURVE_COLOR = (1.0, 1.0, 1.0)        # the teacher's references draw the paths white
NORMALS_COLOR = (0.0, 0.0, 1.0)
_PATH_KEYS = itertools.count()  # a fresh key per scene's path overlay
_KIND_CODE = {"directional": 0, "point": 1, "spot": 2}


def axes_lines() -> Lines:
    """X red, Y green, Z blue, from -100000 to 100000."""
    pts = np.zeros((6, 3))
    for k in range(3):
        pts[2 * k, k], pts[2 * k + 1, k] = -AXIS_LENGTH, AXIS_LENGTH
    return Lines(pts, np.eye(3), key="axes", pivot=(0.0, 0.0, 0.0))  # exact about the origin


class _PathOverlay:
    """Every Catmull-Rom path as geometry (engine.core.paths): cut into chunks whose levels are
    sampled, when first drawn, in the frame the path is defined in -- the parent's world matrix
    times the static steps that precede it in its <transform> (the original drew it with the
    parent's matrix only, losing a preceding rotate or scale) -- and per frame culled, given a
    level and a matrix each.  Paths whose frame moves get new matrices each frame; the others'
    are computed once."""

    def __init__(self, scene):
        arrays = scene.arrays
        loops, periods, rows, prefixes = [], [], [], []
        identity = np.eye(4)
        for row, steps in enumerate(arrays.steps):
            prefix = identity  # replaced, never changed in place
            for step in steps:
                if isinstance(step, CurveTranslate):
                    loops.append(step.points)
                    periods.append(step.period)
                    rows.append(row)
                    prefixes.append(prefix)
                    break  # after the first path the frame itself moves; only that one is drawn
                if is_timed(step):
                    break
                prefix = prefix @ static_step_matrix(step)
        self.rows = np.array(rows, dtype=np.int64)
        self.prefix = np.array(prefixes).reshape(-1, 4, 4)
        self.paths = path_cache.levels(loops, periods, ("paths", next(_PATH_KEYS)),
                                       CURVE_COLOR, PATH_ERROR)
        parent = arrays.parent[self.rows]
        moving = (parent >= 0) & arrays.dynamic[np.maximum(parent, 0)]
        self.moving_loops = np.flatnonzero(moving)
        chunk_moves = moving[self.paths.chunk_loop]
        self.moving, self.static = np.flatnonzero(chunk_moves), np.flatnonzero(~chunk_moves)
        self._frames = None  # (C, 4, 4) world-from-strip of every loop, the static ones kept
        self._camera, self._chosen = None, None  # the static chunks' choice and its camera

    def _strip_frames(self, arrays, loops: np.ndarray) -> np.ndarray:
        parent = arrays.parent[self.rows[loops]]
        frames = np.where((parent >= 0)[:, None, None], arrays.world[np.maximum(parent, 0)],
                          np.eye(4)) @ self.prefix[loops]
        return strip_frames(self.paths, frames, loops)

    def _spheres(self, chunks):
        return chunk_spheres(self.paths, chunks, self._frames, self.paths.chunk_loop[chunks],
                             self._scale)

    def draws(self, arrays, view, projection, eye, height: int, lod: bool,
              progressive: bool = False):
        """(PathDraws: the static chunks, keyed, then the moving ones; Lines: the chunks too
        near the camera for float32, in world space).  The static chunks' spheres are computed
        once, their choice kept while the camera and the view size stay."""
        if not len(self.paths):
            return (), Lines()
        if self._frames is None:
            self._frames = self._strip_frames(arrays, np.arange(len(self.rows)))
            self._scale = stretch(self._frames)
            # drawn in world order, not loop by loop (spatial_order)
            self.static = self.static[spatial_order(self._spheres(self.static).centre)]
            self._static_spheres = self._spheres(self.static)
        camera = (view.tobytes(), projection.tobytes(), eye.tobytes(), height, lod)
        if camera != self._camera:
            self._camera = camera
            self._chosen = choose_levels(self.paths, self._static_spheres, view, projection,
                                         eye, height, lod)
        parts = [(*self._chosen, self.paths.key)]
        if len(self.moving):
            self._frames = self._frames.copy()  # a keyed draw's frames stay as they were
            self._frames[self.moving_loops] = self._strip_frames(arrays, self.moving_loops)
            self._scale = self._scale.copy()
            self._scale[self.moving_loops] = stretch(self._frames[self.moving_loops])
            parts.append((*choose_levels(self.paths, self._spheres(self.moving), view,
                                         projection, eye, height, lod), None))
        self.paths.sample_one()  # a level the frame before wanted (not on the first frame)
        draws, close = [], []
        for which, level, near, key in parts:
            level = self.paths.drawable(level, now=not progressive)
            far = ~near
            if far.any():
                draws.append(PathDraw(self.paths, which[far], level[far], self._frames,
                                      self.paths.chunk_loop[which[far]], key))
            if near.any():
                close.append(PathDraw(self.paths, which[near], level[near], self._frames,
                                      self.paths.chunk_loop[which[near]]).world_segments())
        if not close:
            return tuple(draws), Lines()
        return tuple(draws), _segments(np.concatenate([c[0] for c in close]),
                                       np.concatenate([c[1] for c in close]))


def _segments(start: np.ndarray, end: np.ndarray) -> Lines:
    """World segments from each of ``start`` to the matching ``end``, all in the path colour."""
    pts = np.empty((2 * len(start), 3))
    pts[0::2], pts[1::2] = start, end
    # one colour for all: a read-only broadcast view, not a (K, 3) copy
    return Lines(pts, np.broadcast_to(np.asarray(CURVE_COLOR), (len(start), 3)))


def _normal_lines(scene, visible: np.ndarray) -> Lines:
    parts = []
    arrays = scene.arrays
    for i in visible.tolist():
        mesh = scene.meshes.meshes[int(arrays.model_mesh[i])]
        if mesh.normals is None:
            continue
        m = arrays.world[arrays.model_group[i]]
        base = mesh.positions @ m[:3, :3].T + m[:3, 3]
        tip = (mesh.positions + mesh.normals) @ m[:3, :3].T + m[:3, 3]
        pts = np.empty((2 * len(base), 3))
        pts[0::2], pts[1::2] = base, tip
        parts.append(Lines(pts, np.tile(NORMALS_COLOR, (len(base), 1))))
    return Lines.concatenate(parts)


def light_data(scene) -> LightData:
    lights = scene.lights()
    if not lights:
        return LightData()
    direction, _ = directions([l.direction for l in lights])  # 1e200 long: still a direction
    return LightData(
        kind=np.array([_KIND_CODE[l.kind] for l in lights], dtype=np.int64),
        position=np.array([l.position for l in lights], dtype=np.float64).reshape(-1, 3),
        direction=direction,
        cos_cutoff=np.cos(np.radians([l.cutoff_deg for l in lights])),
    )


#: point-triangle pairs of level measuring (engine.core.surface_error) a moving frame spends:
#: about 1-3 ms here; a 960-triangle sphere's four levels take some 40 frames
MEASURE_PAIRS = 8192


def choose_lods(scene, models: np.ndarray, mesh: np.ndarray, height: int,
                measured: bool = False) -> np.ndarray:
    """Per model, the coarsest level of its mesh whose error, projected at the model's distance,
    covers at most LOD_PIXELS pixels (error x scale / (distance tan(fov/2)) x height / 2).
    The levels are built here the first time (MeshStore.build_lods; then nothing to do).

    The error is each level's bound, or with ``measured`` (a frame of a moving camera) its
    measured distance where that is known: the meshes in view have their levels queued and
    MEASURE_PAIRS of the queue measured first (MeshStore.measure)."""
    scene.meshes.build_lods()
    if not scene.meshes.lods:
        return mesh
    if measured:
        scene.meshes.want_measured(distinct(mesh))
        scene.meshes.measure(MEASURE_PAIRS)
    arrays = scene.arrays
    cam = scene.camera
    spheres = arrays.spheres[len(arrays.entity) + models]
    scale = spheres[:, 3] / np.maximum(scene.meshes.radii[mesh], 1e-300)  # world per mesh unit
    offset = spheres[:, :3] - cam.position
    distance = np.maximum(np.sqrt(np.einsum("ij,ij->i", offset, offset)) - spheres[:, 3],
                          cam.near)
    pixels_per_unit = height / (2 * math.tan(math.radians(cam.fov_deg) / 2) * distance)
    handles, errors = _lod_table(scene.meshes, measured)
    if not len(handles):
        return mesh
    # per model, its mesh's levels (finest first; inf pads the shorter chains): the coarsest
    # one that is good enough wins, as a loop over the levels would leave it
    ok = errors[mesh] * (scale * pixels_per_unit)[:, None] <= LOD_PIXELS
    last = ok.shape[1] - 1 - np.argmax(ok[:, ::-1], axis=1)
    return np.where(ok.any(axis=1), handles[mesh, last], mesh)


def _lod_table(meshes, measured: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(handles, errors) (H, K): row h lists mesh h's coarser levels and their errors (finest
    first; with ``measured``, the measured ones where known), padded with h itself at error
    inf; made once per set of levels and of measurements (one numpy pass per frame for the
    choice, whatever the number of meshes)."""
    key = (len(meshes.meshes), len(meshes.lods), len(meshes.measured) if measured else -1)
    slot = "_lod_table_measured" if measured else "_lod_table"
    cached = meshes.__dict__.get(slot)
    if cached is not None and cached[0] == key:
        return cached[1]
    depth = max((len(chain) for chain in meshes.lods.values()), default=0)
    count = len(meshes.meshes)
    handles = np.repeat(np.arange(count)[:, None], max(depth, 1), axis=1)
    errors = np.full((count, max(depth, 1)), np.inf)
    for base, chain in meshes.lods.items():
        for k, (handle, error) in enumerate(chain):
            handles[base, k] = handle
            errors[base, k] = meshes.measured.get(handle, error) if measured else error
    table = (handles, errors) if depth else (np.zeros((0, 1), np.int64), errors[:0])
    meshes.__dict__[slot] = (key, table)
    return table


def fills(scene, polygon: str, has_lights: bool | None = None) -> bool:
    """Whether ``polygon`` ("auto", "fill", "line") draws the scene filled.  "auto" fills a
    scene with lights, or with a model that has a texture or a colour of its own; only scenes
    with none of these (the teacher's phases 1-3) are white wireframes.  ``has_lights``: when
    the caller knows (None: asked of the scene)."""
    if polygon != "auto":
        return polygon == "fill"
    if scene.has_surfaces:
        return True
    return bool(scene.lights()) if has_lights is None else has_lights


def unlit_materials(materials: np.ndarray, given: np.ndarray) -> np.ndarray:
    """The material rows (n, 13) that draw as OpenGL does with lighting off: the texture times
    the model's diffuse colour where the scene gave one (white elsewhere), at full brightness.
    With no lights the shading is ambient + emissive, so that colour goes in the emissive
    slot and ambient and specular are zero -- no shader of its own, no lighting work."""
    out = np.zeros_like(materials)
    out[:, 9:12] = np.where(given[:, None], materials[:, 0:3], 1.0)
    return out


def build_frame(scene, width: int, height: int, options: RenderOptions | None = None) -> FrameData:
    """The FrameData of the scene's current state (call ``scene.update(t)`` first).

    In a scene where nothing moves, the frame before is returned as it was while the camera,
    the size, the options, the culling answer and the model tables stay (and no path level is
    waiting to be sampled): a still view of a still scene costs no numpy work here."""
    options = options or RenderOptions()
    cache = scene.__dict__.setdefault("_frame_cache", {})
    arrays = scene.arrays
    # a frame of a moving camera (the view changed since the frame before) drawn the window's
    # way chooses its levels of detail by their measured errors (choose_lods); a view at rest
    # by their bounds, which renders use too
    view_key = scene.view_matrix_key()
    moving = (options.progressive and options.lod and cache.get("view") is not None
              and cache["view"] != view_key)
    cache["view"] = view_key
    key = None
    if not arrays.dynamic.any():
        cam = scene.camera
        paths = cache.get("curves")
        waiting = paths is not None and len(paths.paths) and paths.paths.waiting
        key = None if waiting else (
            width, height, _options_key(options), view_key, moving, cam.fov_deg,
            cam.near, cam.far, id(arrays), arrays.__dict__.get("cull_count"),
            id(scene.materials), id(scene.texture_of))
        kept = cache.get("frame")
        if key is not None and kept is not None and kept[0] == key:
            return kept[1]
    frame = _build_frame(scene, width, height, options, cache, moving)
    if key is not None:
        cache["frame"] = (key, frame)
    return frame


def _batches(scene, visible, mesh, tex, materials) -> list[Batch]:
    """One Batch per (mesh, texture) among the visible models (mesh: each one's level)."""
    arrays = scene.arrays
    order = np.lexsort((tex, mesh))
    visible, mesh, tex = visible[order], mesh[order], tex[order]
    cuts = np.flatnonzero((np.diff(mesh) != 0) | (np.diff(tex) != 0)) + 1
    batches = []
    ends = [0, *cuts.tolist(), len(visible)] if len(visible) else [0]
    world = arrays.world[arrays.model_group[visible]]
    normals = cofactor3(world[:, :3, :3])  # every batch's at once
    for start, stop in zip(ends[:-1], ends[1:]):
        models = visible[start:stop]
        handle = int(mesh[start])
        batches.append(Batch(handle, int(tex[start]), world[start:stop], materials[models],
                             arrays.model_entity[models].astype(np.uint32),
                             scene.meshes.two_sided[handle], normals[start:stop]))
    return batches


def _options_key(options: RenderOptions) -> tuple:
    return (options.polygon, options.cull_back, options.axes, options.curves, options.bounds,
            options.normals, options.lod, options.shading, options.texture_filter,
            options.progressive)


def _build_frame(scene, width: int, height: int, options: RenderOptions, cache: dict,
                 moving: bool = False):
    if "lights" not in cache:
        cache["lights"] = light_data(scene)
    lights = cache["lights"]
    filled = fills(scene, options.polygon, len(lights) > 0)
    lit = filled and len(lights) > 0
    materials = scene.materials
    if filled and not lit:  # kept while the model tables are the same (rebuilt: recomputed)
        source, unlit = cache.get("unlit", (None, None))
        if source is not scene.materials:
            unlit = unlit_materials(scene.materials, scene.colour_given)
            cache["unlit"] = (scene.materials, unlit)
        materials = unlit

    arrays = scene.arrays
    visible = scene.visible_models()
    mesh, tex = arrays.model_mesh[visible], scene.texture_of[visible]
    if options.lod:
        mesh = choose_lods(scene, visible, mesh, height, measured=moving)
    # a camera that moves over a still scene keeps its batches while the same models, at the
    # same levels of detail, stay in view (their matrices and materials cannot have changed)
    batch_key = None if arrays.dynamic.any() else (
        visible.tobytes(), mesh.tobytes(), id(arrays), id(materials), id(scene.texture_of))
    kept = cache.get("batches")
    if batch_key is not None and kept is not None and kept[0] == batch_key:
        batches = kept[1]
    else:
        batches = _batches(scene, visible, mesh, tex, materials)
        cache["batches"] = (batch_key, batches)

    view, projection = scene.view_matrix(), scene.projection_matrix(width / height)
    eye = np.asarray(scene.camera.position, np.float64)
    overlays, paths = [], ()
    if options.axes:
        if "axes" not in cache:
            cache["axes"] = axes_lines()
        overlays.append(cache["axes"])
    if options.curves:
        if "curves" not in cache:
            cache["curves"] = _PathOverlay(scene)
        paths, near = cache["curves"].draws(arrays, view, projection, eye, height, options.lod,
                                            options.progressive)
        overlays.append(near)
    bounds = np.zeros((0, 4))
    if options.bounds:
        bounds = arrays.spheres[len(arrays.entity) + visible]
        bounds = bounds[bounds[:, 3] > 0]
    if options.normals:
        overlays.append(_normal_lines(scene, visible))

    return FrameData(
        width=width, height=height, view=view, projection=projection, camera_position=eye,
        lights=lights, batches=batches,
        overlays=tuple(o for o in overlays if len(o.colors)), paths=paths,
        filled=filled, lit=lit, cull_back=options.cull_back, bounds=bounds,
        shading=options.shading, texture_filter=options.texture_filter,
        motion_paths=options.progressive and options.lod,
    )
