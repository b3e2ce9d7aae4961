"""The numpy software rasterizer: the same pictures as the gl backend, with numpy alone.

``draw`` reads as the pipeline: vertex -> clip (near plane) -> divide -> viewport -> cull ->
rasterize -> depth test into a visibility buffer -> (after every batch) shade each visible pixel
once -> lines (overlays, or the whole scene in wireframe) with the depth test.  Every stage works
on arrays of all the triangles of a chunk of instances; no per-pixel or per-triangle Python.
"""

from __future__ import annotations

import logging
import os
import sys
from pathlib import Path

import numpy as np

from engine.backends.base import Backend
from engine.backends.soft.clip import clip_near, clip_segments
from engine.backends.soft.raster import (
    barycentric_coefficients, rasterize, rasterize_lines, screen_area2,
)
from engine.backends.soft.shading import combine, shade, vertex_colors
from engine.core.cores import machine_cores
from engine.core.depth import CLEAR_DEPTH, depth_projection
from engine.core.frame import (BOUNDS_COLOR, FrameData, LightData, bounds_clip, lines_clip_matrix,
                               paths_clip_matrices)
from engine.core.indices import distinct
from engine.core.paths import transform_rows

log = logging.getLogger("engine.backends")

#: Triangles per vertex-stage chunk (instances are grouped up to this many).
TRIANGLES_PER_CHUNK = 1 << 17
WIRE_COLOR = (1.0, 1.0, 1.0)
#: Pixels shaded per block.
SHADE_BLOCK = 1 << 16
# varyings per corner: position relative to the eye (3), normal (3), texcoord (2); Gouraud
# shading puts the vertex's lit colour and specular in the first two slots instead
_POS, _NRM, _UV = slice(0, 3), slice(3, 6), slice(6, 8)
_LIT, _SPEC = _POS, _NRM  # Gouraud's names for the same slots


def compiled_kernels():
    """engine.backends.soft.kernels (numba: fill, shade and lines compiled, about 5x faster)
    when numba is installed -- the ``[fast]`` extra -- unless ``CGENGINE_SOFT_KERNELS=numpy``
    asks for the numpy reference; else None.  The first use on a machine compiles them (once:
    cached)."""
    if os.environ.get("CGENGINE_SOFT_KERNELS", "numba") == "numpy":
        return None
    from engine.core.compiled import available, import_kernels

    if not available():
        return None
    kernels = import_kernels("engine.backends.soft.kernels")
    global _SAID_COMPILING
    if kernels is not None and not _SAID_COMPILING:
        _SAID_COMPILING = True
        _say_if_compiling(kernels)
    return kernels


def _say_if_compiling(kernels) -> None:
    """The first frame on a machine compiles the kernels (about 8 s, once): said where a person
    waits for it (a terminal), logged elsewhere.  Known from numba's cache folder holding no
    index for them yet."""
    try:
        folder = Path(kernels.fill._cache._cache_path)  # numba's own (private) record of it
        cached = any(folder.glob("kernels.fill-*.nbi"))
    except (AttributeError, OSError):
        return
    if not cached:
        note = "compiling the soft rasterizer's kernels (once; numba caches them)"
        log.info(note)
        if sys.stderr is not None and sys.stderr.isatty():
            print(f"engine: {note}...", file=sys.stderr, flush=True)


_SAID_COMPILING = False
_POOL = None


def _threads(useful: int) -> int:
    """Threads for one compiled stage: ``CGENGINE_SOFT_THREADS``, else this process's cores
    (at most 8), never more than ``useful`` parts of the work, never fewer than 1."""
    wanted = os.environ.get("CGENGINE_SOFT_THREADS", "")
    count = int(wanted) if wanted.isdigit() else min(8, machine_cores())
    return max(1, min(count, useful))


def _in_parallel(calls) -> None:
    """Run (kernel, args) calls at once: all but the first in a thread pool, the first here
    (the compiled kernels release the GIL); returns when every one is done."""
    global _POOL
    if len(calls) == 1:
        fn, args = calls[0]
        fn(*args)
        return
    if _POOL is None:
        from concurrent.futures import ThreadPoolExecutor

        _POOL = ThreadPoolExecutor(max_workers=7, thread_name_prefix="soft-raster")
    futures = [_POOL.submit(fn, *args) for fn, args in calls[1:]]
    fn, args = calls[0]
    try:
        fn(*args)
    finally:
        for future in futures:
            future.result()


class SoftBackend(Backend):
    name = "soft"

    def __init__(self, width: int, height: int):
        super().__init__(width, height)
        #: the compiled fill and shade, or None for the numpy pipeline (the reference)
        self.compiled = compiled_kernels()
        self.meshes: list = []
        self.textures: list = []
        self._atlas, self._level_table, self._tex_levels = _texture_tables([])
        self._warned: set[int] = set()
        # per frame, set by draw: the lights relative to the eye and the look
        self._lights = LightData()
        self._gouraud = False
        self._mipmapped = True   # trilinear (also for a texture_filter this backend lacks)
        self._nearest = False

    def upload(self, meshes, textures) -> None:
        from engine.backends.soft.texture import MipChain

        self.meshes = list(meshes)
        self.textures = [MipChain(img) for img in textures]  # mipmaps built once per texture
        self._atlas, self._level_table, self._tex_levels = _texture_tables(self.textures)

    # ------------------------------------------------------------------ frame

    def draw(self, frame: FrameData) -> None:
        w, h = self.width, self.height
        # lights relative to the camera (vertex and fragment positions are): the eye is at 0
        lights = frame.lights
        self._lights = lights if not len(lights) else LightData(
            lights.kind, lights.position - frame.camera_position, lights.direction,
            lights.cos_cutoff)
        self._gouraud = frame.filled and frame.shading == "gouraud"
        self._mipmapped = frame.texture_filter not in ("bilinear", "nearest")
        self._nearest = frame.texture_filter == "nearest"
        self._clear(frame)
        # camera-relative like the gl backend: clip = P R (p - eye), the translation taken out
        # in float64 per instance, so far from the origin nothing large is ever multiplied
        view = frame.view.copy()
        view[:3, 3] = 0.0
        pv = depth_projection(frame.projection) @ view
        wire = []  # wireframe segments (clip space) and their entity ids
        for number, batch in enumerate(frame.batches):
            self._batch_base = int(self._material_base[number])
            for lo, hi in _instance_chunks(len(batch.models), self.meshes[batch.mesh].triangle_count):
                with np.errstate(over="ignore", invalid="ignore"):  # checked just below
                    clip, attrs, inst = self._vertex_stage(batch, lo, hi, pv,
                                                           frame.camera_position)
                finite = np.isfinite(clip).all(axis=(1, 2)) & np.isfinite(attrs).all(axis=(1, 2))
                if not finite.all():  # e.g. an overflowing transform: skip, say so once
                    if batch.mesh not in self._warned:
                        self._warned.add(batch.mesh)
                        log.warning("soft backend: skipped %d triangles with non-finite "
                                    "coordinates in mesh %d", int((~finite).sum()), batch.mesh)
                    clip, attrs, inst = clip[finite], attrs[finite], inst[finite]
                clip, attrs, src = clip_near(clip, attrs)
                inst = inst[src]
                xy, z, inv_w = _viewport(clip, w, h)
                front = screen_area2(xy) < 0
                if frame.cull_back or batch.two_sided:
                    keep = np.flatnonzero(front)
                else:  # draw back faces too: reorder them to the front-facing order
                    keep = np.arange(len(xy))
                    back = ~front
                    for arr in (clip, attrs, xy, z, inv_w):
                        arr[back] = arr[back][:, [0, 2, 1]]
                clip, attrs, inst, xy, z, inv_w = (a[keep] for a in (clip, attrs, inst, xy, z, inv_w))
                if frame.filled:
                    self._fill(xy, z, inv_w, attrs, inst, batch)
                else:
                    edges = np.concatenate([clip[:, [0, 1]], clip[:, [1, 2]], clip[:, [2, 0]]])
                    wire.append((edges, np.tile(batch.ids[inst], 3)))
        if frame.filled:
            self._shade()
        else:
            for edges, ids in wire:
                self._lines(edges[:, 0], edges[:, 1], np.tile(WIRE_COLOR, (len(ids), 1)), ids)
        for lines in frame.overlays:  # the GPU's vertex stage: float32, anchored (Lines.anchor)
            anchor, _ = lines.anchor(frame.camera_position)
            m32 = lines_clip_matrix(frame, anchor)
            p32 = (lines.points - anchor).astype(np.float32)
            ph = (np.concatenate([p32, np.ones((len(p32), 1), np.float32)], axis=1)
                  @ m32.T).astype(np.float64)
            self._lines(ph[0::2], ph[1::2], lines.colors, None)
        for draw in frame.paths:  # the gl backend's strips: float32, one matrix per strip
            points, rows, starts = draw.vertices()
            clip = transform_rows(paths_clip_matrices(frame, draw.frames), draw.frame_of[rows],
                                  points.astype(np.float32), 4).astype(np.float64)
            self._lines(clip[starts], clip[starts + 1],
                        np.broadcast_to(np.asarray(draw.paths.color), (len(starts), 3)), None)
        if len(frame.bounds):  # the gl backend's instanced bounds, computed the same way
            clip = bounds_clip(frame).astype(np.float64)
            self._lines(clip[0::2], clip[1::2],
                        np.broadcast_to(np.asarray(BOUNDS_COLOR), (len(clip) // 2, 3)), None)

    def _clear(self, frame: FrameData) -> None:
        n = self.width * self.height
        # an 8-bit UNORM colour buffer, as GL's default framebuffer: values clamp on write
        self.color = np.tile(_unorm(np.asarray(frame.clear_color, np.float64)), (n, 1))
        # float32 reversed Z, as the gl backend's DEPTH_COMPONENT32F (engine.core.depth)
        self.depth = np.full(n, CLEAR_DEPTH, dtype=np.float32)
        self.ids = np.zeros(n, dtype=np.uint32)
        # visibility buffer: what is nearest in each pixel, shaded once at the end.  float32 at
        # this raster boundary; positions relative to the camera, so large worlds keep precision.
        self.g_attr = np.zeros((n, 8), dtype=np.float32)
        # a mip level only when textures are sampled through their mipmaps
        needs_lod = self._mipmapped and any(b.texture >= 0 for b in frame.batches)
        self.g_lod = np.zeros(n if needs_lod else 0, dtype=np.float32)
        # per pixel: the winning instance as a row of the frame's material table, and texture
        self.g_material = np.zeros(n, dtype=np.int32)
        self.g_texture = np.full(n, -1, dtype=np.int32)
        self._materials = np.concatenate([b.materials for b in frame.batches]) \
            if frame.batches else np.zeros((0, 13))
        self._material_base = np.cumsum([0] + [len(b.materials) for b in frame.batches])
        self.g_covered = np.zeros(n, dtype=bool)
        # scratch: which fragment of a pass owns each pixel (only entries it writes are read)
        self._owner = np.empty(n, dtype=np.int32)

    def _vertex_stage(self, batch, lo: int, hi: int, pv: np.ndarray, eye: np.ndarray):
        """Corners of every triangle of instances lo..hi: clip (T, 3, 4), varyings (T, 3, 8),
        instance (T,).  float64, positions relative to the eye (``pv``: clip from eye-relative
        world coordinates)."""
        mesh = self.meshes[batch.mesh]
        m = batch.models[lo:hi]
        rel = (np.einsum("nij,vj->nvi", m[:, :3, :3], mesh.positions)
               + (m[:, :3, 3] - eye)[:, None, :])
        clip = np.einsum("ij,nvj->nvi", pv[:, :3], rel) + pv[:, 3]
        v = mesh.vertex_count
        var = np.zeros((len(m), v, 8))
        var[..., _POS] = rel
        if mesh.normals is not None:
            var[..., _NRM] = np.einsum("nij,vj->nvi", batch.normal_matrices()[lo:hi],
                                       mesh.normals)
        if self._gouraud:  # light the vertices; their colours take the position/normal slots
            flat = var.reshape(-1, 8)
            lit, specular = vertex_colors(flat[:, _POS], flat[:, _NRM],
                                          np.repeat(batch.materials[lo:hi], v, axis=0),
                                          np.zeros(3), self._lights)
            flat[:, _LIT], flat[:, _SPEC] = lit, specular
        if mesh.texcoords is not None:
            var[..., _UV] = mesh.texcoords
        f = mesh.indices
        corner = (np.arange(len(m))[:, None, None] * v + f[None]).reshape(-1, 3)
        inst = np.repeat(np.arange(lo, hi), len(f))
        return clip.reshape(-1, 4)[corner], var.reshape(-1, 8)[corner], inst

    def _fill(self, xy, z, inv_w, attrs, inst, batch) -> None:
        from engine.backends.soft.texture import lod_from_derivatives

        w, h = self.width, self.height
        grads = (_uv_gradients(xy, inv_w, attrs[:, :, _UV])
                 if batch.texture >= 0 and self._mipmapped else None)
        if self.compiled is not None:
            chain = self.textures[batch.texture] if grads is not None else None
            k = self.compiled
            args = (np.ascontiguousarray(xy), np.ascontiguousarray(z),
                    np.ascontiguousarray(inv_w), np.ascontiguousarray(attrs),
                    inst.astype(np.int64, copy=False),
                    grads if grads is not None else np.zeros((0, 6)),
                    float(chain.width if chain else 1), float(chain.height if chain else 1),
                    self.width, self.height, self.depth, self.g_attr, self.g_lod,
                    self.g_material, self.g_texture, self.ids, self.g_covered, self._batch_base,
                    batch.texture, np.ascontiguousarray(batch.ids, dtype=np.uint32))
            # threads only where there is work for them: about a screen's 1/16 of pixels each
            covered = float(np.abs(screen_area2(xy)).sum()) / 2
            bands = _threads(min(self.height // k.BAND_ROWS, int(covered * 16) // (w * h)))
            _in_parallel([(k.fill, args + (band, bands)) for band in range(bands)])
            return
        for frag in rasterize(xy, z, inv_w, self.width, self.height):
            ok = (frag.depth >= 0) & (frag.depth <= 1)  # beyond the far plane: dropped
            if ok.all():
                ok = slice(None)
            pix, depth = frag.pix[ok], frag.depth[ok]
            win = self._depth_test(pix, depth)
            sel = win if isinstance(ok, slice) else np.flatnonzero(ok)[win]
            tri, bary, p = frag.tri[sel], frag.bary[sel], pix[win]
            interp = np.einsum("fk,fkc->fc", bary, attrs[tri])  # 2x faster than the explicit sum
            self.g_attr[p] = interp
            if grads is not None:  # the mipmap level needs the texcoords' screen derivatives
                g = grads[tri]  # (F, 6): d(sum l q uv)/dx (2), d(sum l q)/dx, the same for y
                uv, q = interp[:, 6:8], frag.q[sel][:, None]
                dx = (g[:, 0:2] - uv * g[:, 2:3]) / q
                dy = (g[:, 3:5] - uv * g[:, 5:6]) / q
                chain = self.textures[batch.texture]
                self.g_lod[p] = lod_from_derivatives(dx[:, 0], dx[:, 1], dy[:, 0], dy[:, 1],
                                                     chain.width, chain.height)
            instance = inst[tri]
            self.g_material[p] = self._batch_base + instance
            self.g_texture[p] = batch.texture
            self.ids[p] = batch.ids[instance]
            self.g_covered[p] = True

    def _depth_test(self, pix: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """Depth-test fragments (greater-or-equal: reversed Z) into the depth buffer; returns
        the indices of the one fragment per pixel that now owns it (of equal depths, the last,
        as GL_GEQUAL)."""
        depth = depth.astype(np.float32)
        np.maximum.at(self.depth, pix, depth)
        win = np.flatnonzero(depth >= self.depth[pix])
        self._owner[pix[win]] = win
        return win[self._owner[pix[win]] == win]

    def _shade(self) -> None:
        """Shade every covered pixel once, in blocks (bounded memory at any resolution).

        An untextured pixel is the textured formula with a white texel:
        tex (Ka + Ke + sum D) + sum S = Ka + Ke + sum D + sum S when tex = 1.  Positions are
        relative to the camera, so the camera sits at the origin and the lights move with it.
        Gouraud pixels carry interpolated vertex colours instead: only the texture is applied."""
        covered = np.flatnonzero(self.g_covered)
        if self.compiled is not None:
            k = self.compiled
            lights = self._lights
            mode = k.NEAREST if self._nearest else k.TRILINEAR if self._mipmapped else k.BILINEAR
            rest = (self.g_attr, self.g_material, self.g_texture, self.g_lod,
                    np.ascontiguousarray(self._materials, dtype=np.float64), self._gouraud,
                    np.ascontiguousarray(lights.kind, dtype=np.int64),
                    np.ascontiguousarray(lights.position, dtype=np.float64),
                    np.ascontiguousarray(lights.direction, dtype=np.float64),
                    np.ascontiguousarray(lights.cos_cutoff, dtype=np.float64), mode,
                    self._atlas, self._level_table, self._tex_levels, self.color)
            parts = np.array_split(covered, _threads(len(covered) // 4096))
            _in_parallel([(k.shade, (part,) + rest) for part in parts])
            return
        for start in range(0, len(covered), SHADE_BLOCK):
            px = covered[start:start + SHADE_BLOCK]
            attr = self.g_attr[px].astype(np.float64)
            tex = self._texels(px, attr[:, _UV])
            if self._gouraud:
                rgb = combine(attr[:, _LIT], attr[:, _SPEC], tex)
            else:
                rgb = shade(attr[:, _POS], attr[:, _NRM], self._materials[self.g_material[px]],
                            np.zeros(3), self._lights, tex)
            self.color[px] = _unorm(rgb)

    def _texels(self, px: np.ndarray, uv: np.ndarray):
        """Texture colours (P, 3) of pixels px (white where untextured), or None if none is."""
        from engine.backends.soft.texture import sample, sample_nearest

        tex_ids = self.g_texture[px]
        if not (tex_ids >= 0).any():
            return None
        tex = np.ones((len(px), 3))
        for handle in distinct(tex_ids[tex_ids >= 0]).tolist():
            sel = np.flatnonzero(tex_ids == handle)
            chain = self.textures[handle]
            if self._nearest:
                tex[sel] = sample_nearest(chain, uv[sel, 0], uv[sel, 1])
            elif self._mipmapped:
                tex[sel] = sample(chain, uv[sel, 0], uv[sel, 1], self.g_lod[px[sel]])
            else:  # GL_LINEAR on level 0
                tex[sel] = sample(chain, uv[sel, 0], uv[sel, 1], 0.0)
        return tex

    def _lines(self, p0: np.ndarray, p1: np.ndarray, colors: np.ndarray, ids) -> None:
        if self.compiled is not None:  # clipped, projected and stepped in one compiled pass
            with_ids = ids is not None
            self.compiled.lines(
                np.ascontiguousarray(p0, np.float64), np.ascontiguousarray(p1, np.float64),
                np.ascontiguousarray(_unorm(colors)),
                np.ascontiguousarray(ids, np.uint32) if with_ids else np.zeros(0, np.uint32),
                with_ids, self.width, self.height, self.depth, self.color, self.ids)
            return
        keep, q0, q1 = clip_segments(p0, p1)
        if not len(keep):
            return
        w, h = self.width, self.height
        a, za = _to_screen(q0, w, h)
        b, zb = _to_screen(q1, w, h)
        pix, depth, seg = rasterize_lines(a, b, za, zb, w, h)
        win = self._depth_test(pix, depth)
        self.color[pix[win]] = _unorm(colors[keep[seg[win]]])
        if ids is not None:
            self.ids[pix[win]] = ids[keep[seg[win]]]

    # ------------------------------------------------------------------ read back

    def read_color(self) -> np.ndarray:
        return self.color.reshape(self.height, self.width, 3).copy()

    def read_depth(self) -> np.ndarray:
        return self.depth.reshape(self.height, self.width).copy()

    def read_ids(self) -> np.ndarray:
        return self.ids.reshape(self.height, self.width).copy()


def _texture_tables(chains):
    """The textures as the compiled shade reads them: every chain's padded atlas in one
    (texels, 4) uint8 array (each chain's atlas then becomes a view of its part: no second
    copy), a (levels, 4) table of atlas offset, width, height and pitch per level, and per
    texture its first row in that table and its level count."""
    table, first, start = [], [], 0
    for chain in chains:
        first.append((len(table), chain.num_levels))
        table += [(start + int(chain.offsets[k]), int(chain.widths[k]), int(chain.heights[k]),
                   int(chain.pitches[k])) for k in range(chain.num_levels)]
        start += len(chain.atlas)
    atlas = (np.concatenate([c.atlas for c in chains]) if chains
             else np.zeros((0, 4), np.uint8))
    atlas.flags.writeable = False  # the borders must stay copies of the levels they wrap
    start = 0
    for chain in chains:
        chain.atlas = atlas[start:start + len(chain.atlas)]
        chain._texels = chain.atlas.view(np.uint32).reshape(-1)
        start += len(chain.atlas)
    return (atlas, np.array(table, np.int64).reshape(-1, 4),
            np.array(first, np.int64).reshape(-1, 2))


def _unorm(rgb: np.ndarray) -> np.ndarray:
    """Colours in [0, 1] (any range: clamped) to 8-bit, rounding to nearest; NaN -> 0."""
    return np.rint(np.clip(np.nan_to_num(rgb, nan=0.0), 0.0, 1.0) * 255.0).astype(np.uint8)


def _instance_chunks(n: int, triangles: int):
    per = max(1, TRIANGLES_PER_CHUNK // max(triangles, 1))
    for lo in range(0, n, per):
        yield lo, min(n, lo + per)


def _viewport(clip: np.ndarray, width: int, height: int):
    """NDC [-1, 1] -> screen [0, width] x [0, height] (y down), depth z/w in [0, 1] (reversed
    Z: 1 near); plus 1/w."""
    inv_w = 1.0 / np.maximum(clip[..., 3], 1e-300)
    ndc = clip[..., :3] * inv_w[..., None]
    xy = np.stack([(ndc[..., 0] + 1) * 0.5 * width, (1 - ndc[..., 1]) * 0.5 * height], axis=-1)
    return xy, ndc[..., 2], inv_w


def _to_screen(q: np.ndarray, width: int, height: int):
    xy, z, _ = _viewport(q[:, None, :], width, height)
    return xy[:, 0], z[:, 0]


def _uv_gradients(xy, inv_w, uv) -> np.ndarray:
    """Per triangle, the screen gradients of N = sum(l_i q_i uv_i) and S = sum(l_i q_i) (the
    l_i are affine in x and y, q_i = 1/w_i): (T, 6) = (dN/dx, dS/dx, dN/dy, dS/dy).  At a
    fragment, d(uv)/dx = (dN/dx - uv dS/dx) / S, since uv = N / S."""
    coeff = barycentric_coefficients(xy, screen_area2(xy))
    out = np.empty((len(xy), 6))
    for axis, col in ((0, 0), (1, 3)):
        a = coeff[:, :, axis] * inv_w  # d(l_i q_i)/d axis, (T, 3)
        out[:, col:col + 2] = (a[:, :, None] * uv).sum(axis=1)
        out[:, col + 2] = a.sum(axis=1)
    return out
