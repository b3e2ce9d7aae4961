"""Paths as geometry: every Catmull-Rom loop cut into chunks, each sampled at a ladder of levels
in its loop's own frame, and per frame the level each chunk's screen size needs.

A scene's paths are uploaded once (PathLevels: every chunk at every level, as open strips in the
frame its loop is defined in) and drawn with one matrix per chunk (PathDraw), so nothing of the
size of the segments crosses from Python to a GPU per frame: the frustum test, the level choice
and the clip matrices are O(chunks).  A chunk is CHUNK_SEGMENTS consecutive Catmull-Rom segments,
so the near side of an orbit around the camera gets fine chords and its far side few, and the
part behind the camera is culled.  Chunks meet at segment ends, which every level samples, so
neighbours at different levels join without a gap.

Level 0 is sampled to PATH_ERROR of the loop's size (the finest, what ``lod=False`` draws); each
next level allows LEVEL_STEP times the error, down to one chord per segment.  Errors (the chord
bound of :meth:`CurveSet.chord_error`) and bounding spheres (around the segments' Bezier hulls)
are known without sampling; a level is sampled the first time a chunk is drawn at it.

    chunk_loop : (H,) the loop of each chunk; first, count : (H, K) a chunk's strip in its
                 level's vertex array (count = chords + 1)
    error      : (H, K) float64 in loop units, non-decreasing with the level index
    centre, radius : (H, 3), (H,) each chunk's bounding sphere, in loop units
    loop_centre : (C, 3) the middle of each loop's control points: the strips are stored
                 relative to it, so float32 keeps them to their loop's own size, and one
                 matrix per loop (world-from-strip) serves all its chunks
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from engine.core.curves import CurveSet
from engine.core.frustum import frustum_planes
from engine.core.indices import distinct

#: Largest gap between the finest drawn path and the exact curve, relative to the path's size:
#: about 0.2 pixels for a path filling a 1000-pixel view.
PATH_ERROR = 2e-4
#: A coarser level is drawn while its chord error covers at most this many pixels.  A line moved
#: by a fraction of a pixel lights other pixels than the full-detail one: on a 320x240 view
#: filled with orbits 0.5 / 0.25 / 0.1 give MAE 1.0 / 0.46 / 0.15 against full detail; on the
#: solar system at 1024x768, 0.10 / 0.02 (tests/test_path_geometry.py).
PATH_PIXELS = 0.25
#: Each level allows this many times the error of the one before (half the chords; all levels
#: together hold about twice the finest's vertices).
LEVEL_STEP = 4.0
#: Catmull-Rom segments per chunk (the last chunk of a loop may have fewer).
CHUNK_SEGMENTS = 2
#: A chunk whose float32 vertex stage could be off by more than this many pixels (the camera is
#: close to it for its size and distance) is transformed on the CPU in float64 instead.
NEAR_PIXELS = 0.1
#: Relative error of the GPU's float32 vertex stage: a few roundings of 2**-24 (storage, matrix
#: entries, the multiply-adds).
FLOAT32_SLACK = 8.0 * 2.0**-24


@dataclass(eq=False)
class PathLevels:
    """Every chunk of every loop at every level (module docstring).  ``key`` names the set for a
    backend that keeps it uploaded; ``points(level)`` samples a level once, or takes it from
    ``stored(level)`` when that gives it (engine.io.path_cache: levels kept on disk)."""

    key: object
    curves: CurveSet | None
    pieces: list            # per level, (G,) chords per segment
    seg_chunk: np.ndarray   # (G,) chunk of each segment
    chunk_loop: np.ndarray
    first: np.ndarray
    count: np.ndarray
    error: np.ndarray
    centre: np.ndarray
    radius: np.ndarray
    loop_centre: np.ndarray
    color: tuple = (1.0, 1.0, 1.0)
    stored: object = None   # level -> its (V, 3) points, or None: sample it
    _points: dict = field(default_factory=dict)
    _wanted: set = field(default_factory=set)

    def __len__(self) -> int:
        return len(self.chunk_loop)

    @property
    def levels(self) -> int:
        return self.first.shape[1]

    def drawable(self, level: np.ndarray, now: bool = False) -> np.ndarray:
        """``level`` where sampled, else the nearest finer level that is (level 0 is sampled
        on first need): a chunk is never drawn coarser than asked.  The first frame thus
        samples the finest level only; :meth:`sample_one` adds the others later.  ``now``:
        sample every level asked for first, and return ``level`` itself."""
        if now:
            for k in distinct(level).tolist():
                self.points(k)
            return level
        self.points(0)
        ready = np.array([k in self._points for k in range(self.levels)])
        fallback = np.maximum.accumulate(np.where(ready, np.arange(self.levels), 0))
        wanted = distinct(level[~ready[level]]).tolist()
        self._wanted.update(wanted)
        return fallback[level]

    @property
    def waiting(self) -> bool:
        """Whether a level a frame asked for is still to be sampled."""
        return any(k not in self._points for k in self._wanted)

    def sample_one(self) -> bool:
        """Sample one level that a frame asked for and did not have (the coarsest); False
        when there was none.  Called between frames."""
        pending = sorted(k for k in self._wanted if k not in self._points)
        self._wanted.clear()
        if not pending:
            return False
        self.points(pending[-1])
        self._wanted.update(pending[:-1])
        return True

    def points(self, level: int) -> np.ndarray:
        """(V, 3) float64 the strips of every chunk at ``level``, relative to its loop's centre:
        the chunk's samples, then the first sample after it (the next chunk's first).  Each
        vertex is evaluated where the strips want it (segment, local phase), the loop's
        centre taken out of the segments' constant terms first: no samples are made and then
        gathered."""
        if level not in self._points:
            kept = self.stored(level) if self.stored is not None else None
            self._points[level] = kept if kept is not None else self._sample(level)
        return self._points[level]

    def _sample(self, level: int) -> np.ndarray:
        """The points of ``level`` evaluated from the curves (:meth:`points`)."""
        curves = self.curves
        seg_loop, seg, coeff = curves._bends()[:3]
        pieces = self.pieces[level]
        n = len(pieces)
        # the chunk's last segment adds the vertex after it: phase 0 of the next segment
        # of its loop (the loop's first after its last)
        closes = np.r_[self.seg_chunk[1:] != self.seg_chunk[:-1], True]
        index = np.arange(n)
        after = np.where(seg + 1 < curves.counts[seg_loop], index + 1,
                         curves.offsets[seg_loop])
        per = pieces + closes
        owner = np.repeat(index, per)
        k = np.arange(len(owner)) - np.repeat(np.cumsum(per) - per, per)
        own_pieces = pieces[owner]
        extra = k == own_pieces
        owner[extra] = after[owner[extra]]
        k[extra] = 0
        lt = k / own_pieces
        columns = [np.ascontiguousarray(coeff[:, j]) for j in range(3)]
        columns.append(coeff[:, 3] - self.loop_centre[seg_loop])
        return _horner(columns, owner, lt)


#: vertices evaluated at a time by _horner: its scratch stays in the cache
_BLOCK = 1 << 15


def _horner(columns: list[np.ndarray], owner: np.ndarray, lt: np.ndarray) -> np.ndarray:
    """(V, 3) float64 ((c0 t + c1) t + c2) t + c3 with c_j = columns[j][owner], t = lt, in
    blocks into the output itself: gathering whole (V, 3) coefficient arrays made fresh
    temporaries of the output's size, whose first touch (page faults) was most of the cost on
    a first frame: the solar system's sampling there 0.18-0.22 -> 0.08-0.09 s."""
    pts = np.empty((len(owner), 3))
    scratch = np.empty((min(_BLOCK, len(owner)), 3))
    for a in range(0, len(owner), _BLOCK):
        b = min(a + _BLOCK, len(owner))
        o, t, out, gathered = owner[a:b], lt[a:b, None], pts[a:b], scratch[:b - a]
        np.take(columns[0], o, axis=0, out=out)
        for column in columns[1:]:
            out *= t
            np.take(column, o, axis=0, out=gathered)
            out += gathered
    return pts


@dataclass(slots=True)
class PathDraw:
    """One frame's share of a PathLevels: the chunks ``which`` at ``level``, chunk i transformed
    by the world-from-strip matrix ``frames[frame_of[i]]`` (one per loop: :func:`strip_frames`).
    ``key`` not None promises that the same key brings the same frames (static paths): a
    backend may keep their pixels while the camera stays."""

    paths: PathLevels
    which: np.ndarray
    level: np.ndarray
    frames: np.ndarray
    frame_of: np.ndarray
    key: object = None

    def __len__(self) -> int:
        return len(self.which)

    def vertices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(strip-relative points (n, 3) float64 of every drawn strip, concatenated; the row of
        ``which`` each belongs to; where a chord starts: all but each strip's last vertex).
        The strips come level by level."""
        points, rows = [], []
        for level in distinct(self.level).tolist():
            sel = np.flatnonzero(self.level == level)
            first = self.paths.first[self.which[sel], level]
            count = self.paths.count[self.which[sel], level]
            row = np.repeat(sel, count)
            index = np.arange(len(row)) - np.repeat(np.cumsum(count) - count - first, count)
            points.append(self.paths.points(level)[index])
            rows.append(row)
        if not points:
            return np.zeros((0, 3)), np.zeros(0, np.int64), np.zeros(0, np.int64)
        rows = np.concatenate(rows)
        starts = np.ones(len(rows), bool)
        starts[np.flatnonzero(np.diff(rows) != 0)] = False
        starts[-1] = False
        return np.concatenate(points), rows, np.flatnonzero(starts)

    def world_segments(self) -> tuple[np.ndarray, np.ndarray]:
        """(start, end) world positions (n, 3) float64 of every drawn chord."""
        points, rows, starts = self.vertices()
        world = transform_rows(self.frames, self.frame_of[rows], points)
        return world[starts], world[starts + 1]


def transform_rows(matrices: np.ndarray, which: np.ndarray, points: np.ndarray,
                   rows: int = 3) -> np.ndarray:
    """The first ``rows`` rows of ``matrices[which[i]] @ (points[i], 1)``, computed row by row
    (gathers of (n,) columns instead of (n, 4, 4) matrices) in the points' dtype: float64 for
    world positions, float32 for a GPU's vertex stage (rows=4: clip coordinates)."""
    out = np.empty((len(points), rows), points.dtype)
    m = matrices.astype(points.dtype, copy=False)
    for i in range(rows):
        out[:, i] = m[which, i, 3]
        for j in range(3):
            out[:, i] += m[which, i, j] * points[:, j]
    return out


def build_levels(loops: list[np.ndarray], periods, key, color=(1.0, 1.0, 1.0),
                 finest: float = PATH_ERROR) -> PathLevels:
    """The chunks of ``loops`` (each (N, 3), N >= 4) and their ladder of levels, from
    ``finest`` relative error to one chord per segment; nothing sampled yet."""
    if not loops:
        z = np.zeros((0, 1), np.int64)
        return PathLevels(key, None, [], np.zeros(0, np.int64), np.zeros(0, np.int64), z, z,
                          np.zeros((0, 1)), np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3)),
                          tuple(color))
    curves = CurveSet(loops, periods)
    seg_loop, seg = curves._bends()[:2]
    per_loop = -(-curves.counts // CHUNK_SEGMENTS)                  # chunks of each loop
    seg_chunk = (np.repeat(np.cumsum(per_loop) - per_loop, curves.counts)
                 + seg // CHUNK_SEGMENTS)
    chunk_loop = np.repeat(np.arange(len(loops)), per_loop)
    chunk_start = np.flatnonzero(np.r_[True, seg_chunk[1:] != seg_chunk[:-1]])
    bend = curves._bends()[3]
    ladder, firsts, counts, errors = [], [], [], []
    rel = finest
    while True:
        pieces = curves.pieces(rel)
        chords = np.add.reduceat(pieces, chunk_start)
        ladder.append(pieces)
        firsts.append(np.cumsum(chords + 1) - (chords + 1))
        counts.append(chords + 1)
        errors.append(np.maximum.reduceat(bend / (8.0 * pieces.astype(np.float64) ** 2),
                                          chunk_start))
        if pieces.max() <= 1:
            break
        rel *= LEVEL_STEP
    hull = curves.bezier_hulls()                                     # (G, 4, 3)
    lo = np.minimum.reduceat(hull.min(axis=1), chunk_start)
    hi = np.maximum.reduceat(hull.max(axis=1), chunk_start)
    centre = 0.5 * (lo + hi)
    rel = hull - centre[seg_chunk][:, None]
    gap = np.sqrt(np.einsum("gpk,gpk->gp", rel, rel).max(axis=1))
    radius = np.maximum.reduceat(gap, chunk_start)
    loop_centre = 0.5 * (np.minimum.reduceat(curves.points, curves.offsets, axis=0)
                         + np.maximum.reduceat(curves.points, curves.offsets, axis=0))
    return PathLevels(key, curves, ladder, seg_chunk, chunk_loop, np.stack(firsts, 1),
                      np.stack(counts, 1), np.maximum.accumulate(np.stack(errors, 1), axis=1),
                      centre, radius, loop_centre, tuple(color))


def strip_frames(paths: PathLevels, loop_frames: np.ndarray, loops: np.ndarray) -> np.ndarray:
    """(k, 4, 4) world-from-strip matrices of ``loops``: their world-from-loop matrices
    ``loop_frames`` times the translation to each loop's centre."""
    out = np.array(loop_frames, np.float64)
    out[:, :3, 3] += np.einsum("cij,cj->ci", out[:, :3, :3], paths.loop_centre[loops])
    return out


def stretch(frames: np.ndarray) -> np.ndarray:
    """(k,) the largest factor by which each matrix's linear part stretches a length (its
    spectral norm): world units per loop unit, for the bounding spheres and the errors."""
    if not len(frames):
        return np.zeros(0)
    return np.linalg.svd(frames[:, :3, :3], compute_uv=False)[:, 0]


@dataclass(slots=True)
class ChunkSpheres:
    """World bounding spheres of some chunks (constant while their loops' frames are)."""

    chunks: np.ndarray   # (k,) chunk indices
    centre: np.ndarray   # (k, 3)
    radius: np.ndarray   # (k,)
    stretch: np.ndarray  # (k,) world units per loop unit
    extent: np.ndarray   # (k,) the chunk's reach from its loop's centre (float32's scale)
    origin: np.ndarray   # (k, 3) the loop's centre in the world
    error: np.ndarray    # (k, K) the chunks' errors per level (PathLevels.error rows)


def chunk_spheres(paths: PathLevels, chunks: np.ndarray, frames: np.ndarray,
                  frame_of: np.ndarray, scale: np.ndarray) -> ChunkSpheres:
    """The spheres of ``chunks`` whose loops have world-from-strip matrices
    ``frames[frame_of]`` and stretches ``scale[frame_of]`` (:func:`stretch`)."""
    local = paths.centre[chunks] - paths.loop_centre[paths.chunk_loop[chunks]]
    stretch_of = scale[frame_of]
    radius = paths.radius[chunks] * stretch_of
    # the centres' columns contiguous (Fortran order): choose_levels' frustum test runs on the
    # x, y and z columns of the solar system's 32 000 every moving frame (0.95 -> 0.81 ms, the
    # same answer; 2.1 -> 1.6 ms in a slow minute)
    centre = np.asfortranarray(transform_rows(frames, frame_of, local))
    return ChunkSpheres(chunks, centre, radius, stretch_of,
                        np.sqrt(np.einsum("ij,ij->i", local, local)) * stretch_of + radius,
                        frames[frame_of, :3, 3], paths.error[chunks])


def choose_levels(paths: PathLevels, spheres: ChunkSpheres, view: np.ndarray,
                  projection: np.ndarray, eye: np.ndarray, height: int, lod: bool = True):
    """Per frame, of the chunks of ``spheres``: which are in the frustum (chunk indices), the
    level each is drawn at, and which of them are near (NEAR_PIXELS: to transform on the
    CPU).  The perspective scale comes from ``projection[1, 1]`` (cot(fov / 2)), so nothing
    else about the camera is needed.  Every frame of a moving camera pays this for every
    static chunk (the solar system's 32 000), so the frustum test runs plane by plane on the
    coordinate columns, the rest only on the chunks inside, and the coarser levels' errors
    are looked at only where the first coarser level would do."""
    eye = np.asarray(eye, np.float64)
    x, y, z = spheres.centre[:, 0], spheres.centre[:, 1], spheres.centre[:, 2]
    radius = spheres.radius
    inside = radius >= 0  # spheres_in_frustum's test, without its (k, 6) temporaries
    for a, b, c, d in frustum_planes(projection @ view):
        inside &= x * a + y * b + z * c + d >= -radius
    sel = np.flatnonzero(inside)
    rel = spheres.centre[sel] - eye
    depth = np.sqrt(np.einsum("ij,ij->i", rel, rel))
    depth -= radius[sel]
    np.maximum(depth, 0.0, out=depth)  # the distance from the camera to the sphere
    focal = 0.5 * height * abs(projection[1, 1])  # pixels per unit of size at unit depth
    # float32 puts a vertex within FLOAT32_SLACK x (its loop's size + the loop's offset from the
    # camera) of its place: the float32 strips are relative to the loop's centre.  That span
    # is at most 2 extent + depth (the loop's centre lies within extent of the sphere's), so
    # only a chunk with depth < 2 k extent / (1 - k) can be near: the test runs on those
    # (a few, or none, of the solar system's 16 000 in view)
    k = FLOAT32_SLACK * focal / NEAR_PIXELS
    extent = spheres.extent[sel]
    near = np.zeros(len(sel), bool)
    maybe = (np.flatnonzero(depth * (1.0 - k) <= 2.0 * k * extent * (1.0 + 1e-9) + 1e-300)
             if k < 1.0 else np.arange(len(sel)))
    if len(maybe):
        rel = spheres.origin[sel[maybe]] - eye
        span = extent[maybe] + np.sqrt(np.einsum("ij,ij->i", rel, rel))
        near[maybe] = depth[maybe] < FLOAT32_SLACK * span * focal / NEAR_PIXELS
    which = spheres.chunks[sel]
    level = np.zeros(len(sel), np.int64)
    if not lod or spheres.error.shape[1] < 2:
        return which, level, near
    # the largest error allowed, in loop units; the levels' errors grow with the level index,
    # so a chunk whose level 1 is too coarse is drawn at level 0
    allowed = PATH_PIXELS / (spheres.stretch[sel] * focal) * depth
    coarser = np.flatnonzero(spheres.error[sel, 1] <= allowed)
    if len(coarser):
        level[coarser] = (spheres.error[sel[coarser]] <= allowed[coarser, None]).sum(axis=1) - 1
    return which, level, near
