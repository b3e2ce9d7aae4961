"""Path chunks on the GL backend: each level's strips uploaded once, rasterized by compute
shaders.

A PathDraw (engine.core.paths) names chunks, a level for each and one world-from-strip matrix per
loop.  Per frame only O(loops + chunks) crosses to the driver: the loops' clip-from-strip
matrices (float32, the camera taken out in float64 first) and one (first, count, loop) record
per drawn chunk.  One compute dispatch per level drawn: an invocation per chunk transforms its
strip, clips each chord and steps its pixels with the soft backend's line rule (kernels.lines:
Liang-Barsky clip, one pixel per column or row whose centre the chord spans), tests them against
the frame's depth texture and stores the path colour, one 32-bit word a pixel.  A level's
vertices are an RGBA32F texture, a texel each (POINTS_WIDTH to a row): one fetch per vertex
where a storage buffer of floats took three loads, 10-15 % of the pass in motion.

Why not GL lines: a path is a long one-pixel line, and a rasterizer built for triangles (Mesa's
llvmpipe: fragments in 4x4 blocks, a bin per 64x64 tile) spends on each line pixel what a block
of a triangle costs -- the solar system's 4 M line pixels took 110 ms a frame, stepped here
20-30 ms.  Of that, the depth fetch and the store are about a third each and every memory
access costs alike: a storage-buffer load, store or atomic costs more than either (tried: an
atomic nearest depth per pixel with a full-screen pass after it, a coverage bit to skip lit
pixels, a second pass skipping chords over saturated 8x8 blocks -- all slower).  Neighbouring
invocations run as the lanes of one SIMD unit, so the chunks should
come near each other (engine.ecs.frame orders them so): neighbouring lanes then step similar
chords over the same cache lines.  (Cutting chords into equal pieces for a second pass, to keep
every lane equally busy, was slower: the pieces' writes and reads cost more than the idle lanes.)
It is also one rule on both backends: gl and soft light the same pixels.

Measured on the solar system and left out (llvmpipe, 2 threads): the depth fetch is about half
the pass, but llvmpipe runs both sides of a branch and a loop's body whenever one lane needs
it, so no per-pixel test can skip a fetch (a fetch behind a never-taken branch costs the same);
a mesh-free-tile test per chord saves as many fetches as it costs (the belt's asteroids touch
92 % of its chords' 16-pixel tiles).  An imageLoad of an R32F copy of the depth is 8-12 %
faster than the texelFetch, but the copy would be a second output of every program drawn
before the paths.  Thinning the belt's chords by a screen density grid (a hash per loop
against K / density, the grid's edges kept) keeps MAE under 0.002, but even with the grid
given for free it gains under 10 %: lanes must decide alike to skip work, so the chunks must
be sorted by their hash, which costs the cache locality of space order (+20 %).  Nor does
leaving the chunks out before the pass, in space order: two compute passes (each piece of 4
chords adding its pixels to its 16-pixel tile, then each block of 64 records keeping the chunks
whose loop hash is below 8 / the depth of their thinnest tile, packed first) dropped half the
solar system's chunks for 1-1.5 ms of the pass's ~20 in motion, MAE against full detail 0.027
-> 0.11, and holes along a thin ring's edges (tests/test_paths_in_motion.py's belt: MAE 0.33):
the chords dropped are the ones the lit check already makes cheap; what costs is the chords
that draw, each pixel reached by the first few.  Nor drawing a chunk's unlit chords after
checking all of them (the lanes of a SIMD unit then wait for the most chords drawn instead of
for every chord any lane draws): the same time.  Building the
next frame on a second thread while the pass runs (the dispatch through ctypes, which lets go
of the GIL) gains 6-8 %: the pass already keeps both cores busy.

In motion (``render(moving=True)`` on a frame with FrameData.motion_paths: the window's and
engine bench's frames, LOD on, the view not the frame before's) a chord is first looked at: when
every second of its pixels, and its last, already holds the path colour, it is left out.  The
solar system's belts put each lit pixel on about 40 chords (4.1 M steps for 103 000 pixels), so
most of a belt's chords find their pixels drawn by the chunks before them, and the check costs
half a load per pixel where drawing costs a fetch and a store.  Measured (llvmpipe, 2 threads,
1024x768, interleaved runs): ``engine bench --orbit 0.5`` 23.7 -> 31.1 FPS, the dragged window
24.1-25.2 -> 28.1-39.5 FPS; the picture differs from every chord drawn by 15-30 pixels (MAE
0.004-0.008; 0.023-0.029 against full detail, as without it).  Reading every pixel instead of
every second one makes the check exact but gains only 15 %; every third pixel gains 5-10 % more
than every second, for three times the pixels missed.  The pixels read may be being written by
the other thread's chunks at that moment, so a moving frame can differ from run to run by a
pixel: still views (the cached target), renders (``progressive`` off) and full detail draw
every chord, and a view that stops is drawn in full on its next frame.

Every path of a set has one colour, so which fragment wins a pixel does not matter and the
colour needs no ordering or atomics; the frame's depth buffer does not get the paths' depth
(nothing later in a frame tests against it: the backend draws paths last).  :meth:`depth` gives
that depth when it is asked for (read_depth, a cached target): the same pass keeping the nearest
depth per pixel with an atomic.

Without compute shaders (OpenGL before 4.3) ``render`` answers False and the caller draws the
chunks' world segments as plain lines.
"""

from __future__ import annotations

import numpy as np

from engine.backends.gl.submit import cpu_driver_threads
from engine.core.errors import BackendError
from engine.core.frame import paths_clip_matrices
from engine.core.indices import distinct

PATH_COMPUTE = """
#version 430
#define REVERSED %(reversed)d
#define DEPTH_OUT %(depth_out)d
#define SKIP_LIT %(skip_lit)d   // in motion: leave out chords already lit (PathRaster.render)
#define SKIP_SAMPLE 2           // ... judged from every SKIP_SAMPLE-th pixel and the last
#define POINTS_WIDTH %(points_width)du
layout(local_size_x = 64) in;
uniform sampler2D points;  // xyz, loop-relative: a texel per vertex, POINTS_WIDTH to a row
layout(std430, binding = 1) readonly buffer Clip { mat4 clip[]; };       // per loop
layout(std430, binding = 2) readonly buffer Chunks { uvec4 chunks[]; };  // first, count, loop
uniform ivec2 size;
uniform uint chunk_count, chunk_offset;  // this dispatch's records: [offset, count)
#if DEPTH_OUT
layout(r32ui, binding = 0) uniform uimage2D path_depth;
#else
  #if SKIP_LIT
layout(r32ui, binding = 0) uniform uimage2D color_image;  // RGBA8 texels, whole; read as well
  #else
layout(r32ui, binding = 0) uniform writeonly uimage2D color_image;  // RGBA8 texels, whole
  #endif
uniform sampler2D scene_depth;
uniform uint color;  // the path colour's four bytes
#endif

vec3 to_screen(vec4 q) {  // x right, y down (the soft backend's rows), window depth
    float inv_w = 1.0 / max(q.w, 1e-30);
#if REVERSED
    float z = q.z * inv_w;
#else
    float z = 0.5 * q.z * inv_w + 0.5;
#endif
    return vec3((q.x * inv_w + 1.0) * 0.5 * float(size.x),
                (1.0 - q.y * inv_w) * 0.5 * float(size.y), z);
}

struct Steps {  // a clipped chord's pixels: one per column (x-major) or row
    bool x_major;
    int start, count, bound;
    float t_first, inv, an, dn, az, dz;
};

// the pixel of step i, and whether it is drawn at all (inside the view, depth in range)
bool pixel(Steps s, int i, out ivec2 p, out float z) {
    float t = clamp(s.t_first + float(i) * s.inv, 0.0, 1.0);
    float minor = s.an + t * s.dn;
    int m = s.x_major ? int(floor(minor)) : int(ceil(minor)) - 1;
    z = s.az + s.dz * t;
    p = s.x_major ? ivec2(s.start + i, m) : ivec2(m, s.start + i);
    p.y = size.y - 1 - p.y;  // GL's rows go up
    return m >= 0 && m < s.bound && z >= 0.0 && z <= 1.0;
}

void chord(vec4 p0, vec4 p1) {
    vec4 d = p1 - p0;
    float t0 = 0.0, t1 = 1.0;
    for (int axis = 0; axis < 3; ++axis) {  // Liang-Barsky: w +- x, w +- y, z's two planes
        for (int side = 0; side < 2; ++side) {
            float sign = side == 0 ? 1.0 : -1.0;
#if REVERSED
            bool with_w = axis < 2 || side == 1;  // z >= 0, w - z >= 0
#else
            bool with_w = true;                   // w + z >= 0, w - z >= 0
#endif
            float f0 = (with_w ? p0.w : 0.0) + sign * p0[axis];
            float df = (with_w ? d.w : 0.0) + sign * d[axis];
            if (df > 0.0) t0 = max(t0, -f0 / df);
            else if (df < 0.0) t1 = min(t1, -f0 / df);
            else if (f0 < 0.0) t1 = -1.0;  // parallel and outside
        }
    }
    if (!(t0 <= t1)) return;
    vec3 a = to_screen(p0 + t0 * d), b = to_screen(p0 + t1 * d);
    Steps s;
    s.x_major = abs(b.x - a.x) >= abs(b.y - a.y);
    float am = s.x_major ? a.x : a.y, bm = s.x_major ? b.x : b.y;
    s.an = s.x_major ? a.y : a.x;
    float span = bm - am;
    s.dn = (s.x_major ? b.y : b.x) - s.an;
    float first = max(ceil(min(am, bm) - 0.5), 0.0);  // centres k + 0.5 in [start, end)
    float last = min(ceil(max(am, bm) - 0.5) - 1.0, float(s.x_major ? size.x : size.y) - 1.0);
    s.inv = span != 0.0 ? 1.0 / span : 1.0;
    s.t_first = (first + 0.5 - am) * s.inv;
    s.az = a.z;
    s.dz = b.z - a.z;
    s.count = int(last - first) + 1;
    s.start = int(first);
    s.bound = s.x_major ? size.y : size.x;
    ivec2 p;
    float z;
#if SKIP_LIT
    bool lit = true;
    for (int i = 0; i < s.count + SKIP_SAMPLE - 1; i += SKIP_SAMPLE)
        if (pixel(s, min(i, s.count - 1), p, z) && imageLoad(color_image, p).r != color)
            lit = false;
    if (lit) return;
#endif
    for (int i = 0; i < s.count; ++i) {
        if (!pixel(s, i, p, z)) continue;
#if DEPTH_OUT
  #if REVERSED
        imageAtomicMax(path_depth, p, floatBitsToUint(z));
  #else
        imageAtomicMin(path_depth, p, floatBitsToUint(z));
  #endif
#else
  #if REVERSED
        if (z >= texelFetch(scene_depth, p, 0).r)
  #else
        if (z <= texelFetch(scene_depth, p, 0).r)
  #endif
            imageStore(color_image, p, uvec4(color));
#endif
    }
}

vec4 vertex(uint i) {  // one fetch of a texel, where a storage buffer took three loads
    return vec4(texelFetch(points, ivec2(int(i %% POINTS_WIDTH), int(i / POINTS_WIDTH)), 0).xyz,
                1.0);
}

void main() {
    uint i = chunk_offset + gl_GlobalInvocationID.x;
    if (i >= chunk_count) return;
    uvec4 c = chunks[i];
    mat4 m = clip[c.z];
    uint q = c.x;
    vec4 before = m * vertex(q);
    for (uint k = 1u; k < c.y; ++k) {
        vec4 after = m * vertex(++q);
        chord(before, after);
        before = after;
    }
}
"""

#: GL's enum for 32-bit unsigned one-channel texels, the view the colour texture is stored through
GL_R32UI = 0x8236


def packed_rgba8(color) -> int:
    """An opaque colour as the 32-bit word of its RGBA8 texel: each channel rounded to 8 bits
    as GL converts a float to unorm8, the bytes in memory order."""
    rgb = np.clip(np.asarray(color, np.float64)[:3], 0.0, 1.0)
    texel = np.append(np.rint(rgb * 255.0), 255).astype(np.uint8)
    return int(texel.view(np.uint32)[0])


#: invocations per work group (the shaders' local_size_x)
_GROUP = 64
#: work groups per dispatch at most (GL guarantees 65535 along x)
_DISPATCH_GROUPS = 65535
#: a level's points are a texture this wide (the GL minimum of a largest texture's side is
#: 16384, so a level may hold 67 M vertices); the texture unit the passes read it from
POINTS_WIDTH = 4096
POINTS_UNIT = 1


def interleave(order: np.ndarray, regions: int, group: int = _GROUP) -> np.ndarray:
    """``order`` (chunks that come near each other in space) cut into ``regions`` runs and
    dealt out a work group from each in turn.  A CPU driver runs consecutive work groups on
    its threads at once; chunks in space order put two threads on the same pixels, whose
    cache lines then bounce between the cores at every store (the belt of the solar system:
    every pixel lit 40 times).  Dealt out, the threads work in different runs, and a work
    group still holds neighbouring chunks.  (llvmpipe, 2 threads: the pass 31-33 -> 27-30 ms;
    a random order, 51 ms.)"""
    n = len(order)
    if regions <= 1 or n <= group:
        return order
    # np.array_split's runs: the first n % regions one longer; each element's place is the
    # size of the (block, run) pieces dealt before its own plus its offset in that piece
    lengths = np.full(regions, n // regions)
    lengths[:n % regions] += 1
    blocks = -(-int(lengths[0]) // group)
    sizes = np.clip(lengths[None, :] - group * np.arange(blocks)[:, None], 0, group).ravel()
    starts = np.cumsum(sizes) - sizes                     # (block, run) -> first place
    run = np.repeat(np.arange(regions), lengths)
    offset = np.arange(n) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    out = np.empty_like(order)
    out[starts[(offset // group) * regions + run] + offset % group] = order
    return out


class PathRaster:
    """The compute passes (colour, and depth on request) for one context and depth
    convention, and the buffers they keep: each level's points, the loops' matrices."""

    def __init__(self, ctx, depth):
        self.ctx, self.depth_convention = ctx, depth
        self.available = ctx.version_code >= 430
        self._programs: dict = {}
        self._paths = None       # the PathLevels uploaded
        self._levels: dict = {}  # level -> its points' texture (_level)
        self._matrices = None    # per-loop clip matrices, rewritten each draw
        self._tables: dict = {}  # level -> every chunk's record (_table)
        self._regions = cpu_driver_threads(ctx)  # work groups that run at once (interleave)
        self.skip_runs = 0       # draws that left out lit chords (a view in motion)

    @property
    def reversed(self) -> bool:
        return self.depth_convention.clear == 0.0

    def clear_depth(self, image) -> None:
        """Fill the r32ui path-depth ``image`` with 'no path here': depth 0 (reversed Z) or
        1.0's bits, the far end either way."""
        empty = 0 if self.reversed else int(np.float32(1.0).view(np.uint32))
        image.write(np.full(image.size[0] * image.size[1], empty, np.uint32).tobytes())

    def _program(self, depth_out: bool, skip_lit: bool = False):
        key = (depth_out, skip_lit)
        if key not in self._programs:
            self._programs[key] = self.ctx.compute_shader(
                PATH_COMPUTE % {"reversed": int(self.reversed), "depth_out": int(depth_out),
                                "skip_lit": int(skip_lit), "points_width": POINTS_WIDTH})
        return self._programs[key]

    def _use(self, paths) -> None:
        """Forget another set's buffers; make this one's matrix buffer."""
        if self._paths is paths:
            return
        self.release_buffers()
        self._paths = paths
        self._matrices = self.ctx.buffer(reserve=max(len(paths.loop_centre), 1) * 64)

    def _level(self, level: int):
        """The texture of ``level``'s points: RGBA32F texels (the fourth unused), POINTS_WIDTH
        to a row, the last row padded."""
        if level not in self._levels:
            import moderngl

            points = self._paths.points(level)
            rows = max(1, -(-len(points) // POINTS_WIDTH))
            largest = int(self.ctx.info.get("GL_MAX_TEXTURE_SIZE", 0) or 0)
            if largest and rows > largest:
                raise BackendError(f"{len(points)} path vertices at one level are more than "
                                   f"this OpenGL's largest texture holds; draw the paths with "
                                   f"the soft backend")
            texels = np.zeros((rows * POINTS_WIDTH, 4), np.float32)
            texels[:len(points), :3] = points
            texture = self.ctx.texture((POINTS_WIDTH, rows), 4, texels, dtype="f4")
            texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self._levels[level] = texture
        return self._levels[level]

    def _records(self, draws, frame, remap) -> dict:
        """Write the clip matrices of the loops ``draws`` (of one PathLevels) draw into the
        matrix buffer, draw after draw, and bind it; per level drawn, the chunk records (first,
        count, matrix, 0) of every draw, dealt out (interleave).  Per frame this is numpy over
        the chunks in view and the matrices of their loops only (a moving draw's comet: one of
        the 4014; 4 -> 2 ms a moving frame of the solar system, in a slow hour)."""
        self._use(draws[0].paths)
        clips, records, base = [], {}, 0
        for draw in draws:
            # the matrices of the loops drawn only (a moving draw's few of all the frames)
            used = np.bincount(draw.frame_of, minlength=len(draw.frames)) > 0
            slot = np.cumsum(used) - 1 + base                            # loop -> its matrix
            clip = paths_clip_matrices(frame, draw.frames[used], remap)  # (m, 4, 4) float32
            clips.append(clip.transpose(0, 2, 1))                        # column-major
            matrix = slot[draw.frame_of].astype(np.uint32)
            for level in distinct(draw.level).tolist():
                sel = np.flatnonzero(draw.level == level)
                part = np.take(self._table(level), draw.which[sel], axis=0)
                part[:, 2] = matrix[sel]
                records.setdefault(level, []).append(part)
            base += len(clip)
        data = np.ascontiguousarray(np.concatenate(clips))
        if data.nbytes > self._matrices.size:
            self._matrices.orphan(data.nbytes)
        self._matrices.write(data.tobytes())
        self._matrices.bind_to_storage_buffer(1)
        out = {}
        for level, parts in records.items():
            part = parts[0] if len(parts) == 1 else np.concatenate(parts)
            out[level] = part[interleave(np.arange(len(part)), self._regions)]
        return out

    def _table(self, level: int) -> np.ndarray:
        """(H, 4) uint32 every chunk's record at ``level``, its matrix left 0: (first, count,
        0, 0), made once per level (one row gather a frame instead of three)."""
        if level not in self._tables:
            paths = self._paths
            table = np.zeros((len(paths), 4), np.uint32)
            table[:, 0], table[:, 1] = paths.first[:, level], paths.count[:, level]
            self._tables[level] = table
        return self._tables[level]

    def _passes(self, draws, frame, remap, program, size) -> None:
        """Run ``program`` over ``draws``: their buffers bound, one dispatch per level."""
        drawn = [d for d in draws if len(d)]
        for paths in {id(d.paths): d.paths for d in drawn}.values():
            records = self._records([d for d in drawn if d.paths is paths], frame, remap)
            program["size"].value = size
            program["points"].value = POINTS_UNIT
            for level, part in records.items():
                buffer = self.ctx.buffer(part.tobytes())
                self._level(level).use(POINTS_UNIT)
                buffer.bind_to_storage_buffer(2)
                program["chunk_count"].value = len(part)
                step = _DISPATCH_GROUPS * _GROUP
                for offset in range(0, len(part), step):
                    program["chunk_offset"].value = offset
                    program.run(-(-min(step, len(part) - offset) // _GROUP))
                buffer.release()
        self.ctx.memory_barrier()

    def render(self, draws, frame, remap, color, depth, moving: bool = False) -> bool:
        """Draw ``draws``' pixels into the texture ``color`` where they pass the depth test
        against the depth texture ``depth``; False when this GL has no compute shaders (the
        caller draws world segments instead).  ``moving`` (a view in motion, when the frame
        allows it: FrameData.motion_paths): a chord whose sampled pixels all show the path
        colour already is left out (the module docstring)."""
        if not self.available:
            return False
        if any(len(d) for d in draws):
            skip = moving and frame.motion_paths
            self.skip_runs += skip
            program = self._program(False, skip)
            depth.compare_func = ""  # read as values
            depth.use(0)
            program["scene_depth"].value = 0
            program["color"].value = packed_rgba8(draws[0].paths.color)
            # the RGBA8 texture bound as 32-bit words (GL's compatibility by size): a plain
            # store per pixel, where an rgba8 image converts four floats each (a quarter of
            # the pass on llvmpipe)
            color.bind_to_image(0, read=skip, write=True, format=GL_R32UI)
            self._passes(draws, frame, remap, program, color.size)
        return True

    def depth(self, draws, frame, remap, image) -> None:
        """Keep in ``image`` (an r32ui texture holding float bits, :meth:`clear_depth` where
        no path was) the nearest depth of ``draws``' pixels: the depth GL lines would have left."""
        if any(len(d) for d in draws):
            image.bind_to_image(0, read=True, write=True)
            self._passes(draws, frame, remap, self._program(True), image.size)

    def release_buffers(self) -> None:
        for buffer in self._levels.values():
            buffer.release()
        self._levels.clear()
        self._tables.clear()
        if self._matrices is not None:
            self._matrices.release()
            self._matrices = None
        self._paths = None

    def release(self) -> None:
        self.release_buffers()
        for program in self._programs.values():
            program.release()
        self._programs.clear()
