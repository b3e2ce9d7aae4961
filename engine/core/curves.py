"""Closed Catmull-Rom loops, many at once, and their time-independent aligned frames.

A loop through N points takes ``period`` seconds; at phase ``p = (t mod period) / period`` the
position is on segment ``seg = floor(p N)`` at local ``lt = p N - seg``, between control points
P[seg] and P[seg+1] (indices mod N), so t = 0 is P[0] (SEED_FEATURES.md section 3.4):

    pos(lt)   = [lt^3, lt^2, lt, 1] @ CATMULL_ROM @ [P[seg-1], P[seg], P[seg+1], P[seg+2]]
    deriv(lt) = [3 lt^2, 2 lt, 1, 0] @ CATMULL_ROM @ (same)

Time is reduced modulo each period in float64 before anything else, exactly for long times
(:func:`phases`), so t = 1e7 s animates as finely as t = 10 s.

Aligned frames ("align"): the model's +X follows the tangent.  The original kept the previous
frame's up vector, so the same t gave different frames at different frame rates.  Here the up
vector comes from a rotation-minimising frame (double reflection, Wang et al. 2008) precomputed
once along each loop, starting from world +Y at t = 0 and with the loop's closing twist spread
evenly along it, so the frame is a pure, smooth, periodic function of t.  For a loop in a
horizontal plane it is exactly the original's frame (up stays +Y).

    points : (P, 3) float64 all loops concatenated; offsets, counts, periods : (C,)
"""

from __future__ import annotations

import numpy as np

from engine.core.normals import cross, normalize

CATMULL_ROM = np.array([
    [-0.5, 1.5, -1.5, 0.5],
    [1.0, -2.5, 2.0, -0.5],
    [-0.5, 0.0, 0.5, 0.0],
    [0.0, 1.0, 0.0, 0.0],
])

#: Samples per segment of the precomputed frames (the up vector is interpolated between them).
FRAME_SAMPLES_PER_SEGMENT = 8


#: Veltkamp's splitting constant 2**27 + 1: splits a float64 into two halves of 26 bits.
_SPLIT = 134217729.0
#: Above this many turns, ``x - floor(x)`` of a rounded ``x = t / period`` loses more than 1e-10
#: of a turn, and phases switch to the exact remainder.
_EXACT_TURNS = 2.0**20


def phases(t: float, periods: np.ndarray) -> np.ndarray:
    """(t mod period) / period in [0, 1), float64, within 1e-10 of a turn.

    Up to 2**20 turns, ``x - floor(x)`` of ``x = t / period`` (np.mod is ~5x slower).  Rounding x
    costs ``x * 1e-16`` of a turn, though: at t = 1e7 s, 2e-7 turn for a 3 ms period; 1e-5 at
    t = 1e9.  With more turns the remainder ``t - n period`` is taken exactly instead: ``n period``
    as an unevaluated sum hi + lo (Dekker's product by Veltkamp splitting); t - hi is exact, hi
    being within a factor 2 of t.  The phase is then good to a rounding of itself (1e-16), up
    to 2**53 turns (t = 9e14 s for a 0.1 s period)."""
    t = float(t)
    p = np.asarray(periods, dtype=np.float64)
    if not len(p) or abs(t) / _EXACT_TURNS < p.min():
        x = t / p
        ph = x - np.floor(x)
        return np.where(ph >= 1.0, 0.0, ph)
    with np.errstate(over="ignore", invalid="ignore"):  # beyond ~1e290 turns: phase 0
        n = np.floor(t / p)
        hi = n * p
        a, b = _SPLIT * n, _SPLIT * p
        n_hi, p_hi = a - (a - n), b - (b - p)
        n_lo, p_lo = n - n_hi, p - p_hi
        lo = ((n_hi * p_hi - hi) + n_hi * p_lo + n_lo * p_hi) + n_lo * p_lo  # n p - hi, exactly
        ph = ((t - hi) - lo) / p  # n may be off by one where x rounded across a whole turn
        ph -= np.floor(ph)        # (by more beyond 2**53 turns)
        return np.where(ph < 1.0, ph, 0.0)  # also where not finite


class CurveSet:
    """Many closed Catmull-Rom loops evaluated together (one numpy pass for all)."""

    def __init__(self, loops: list[np.ndarray], periods):
        self.counts = np.array([len(p) for p in loops], dtype=np.int64)
        if (self.counts < 4).any():
            raise ValueError("a Catmull-Rom loop needs at least 4 points")
        self.offsets = np.concatenate([[0], np.cumsum(self.counts)[:-1]]).astype(np.int64)
        self.points = (np.concatenate([np.asarray(p, np.float64).reshape(-1, 3) for p in loops])
                       if loops else np.zeros((0, 3)))
        self.periods = np.asarray(periods, dtype=np.float64).reshape(-1)
        self.frames: _Frames | None = None
        # Each loop stored again with wrap-around padding, P[N-1], P[0..N-1], P[0], P[1], so the
        # four control points of segment s are the 4 consecutive rows from padded_start + s:
        # one gather of (4, 3) windows, no modulo.
        if loops:  # gathered in one pass (a loop at a time was 4000 small concatenations)
            width = self.counts + 3
            self._padded_start = np.concatenate([[0], np.cumsum(width)[:-1]])
            place = np.arange(int(width.sum())) - np.repeat(self._padded_start, width)
            size = np.repeat(self.counts, width)
            self._padded = self.points[np.repeat(self.offsets, width) + (place - 1) % size]
            self._windows = np.lib.stride_tricks.sliding_window_view(self._padded, (4, 3))[:, 0]
        else:
            self._padded_start = np.zeros(0, np.int64)

    def __len__(self) -> int:
        return len(self.counts)

    def _segments(self, curve: np.ndarray, phase: np.ndarray):
        """(control points (M, 4, 3): P[seg-1], P[seg], P[seg+1], P[seg+2]; local lt (M,))."""
        n = self.counts[curve]
        tn = phase * n
        seg = np.minimum(tn.astype(np.int64), n - 1)  # phase >= 0, so truncation is floor
        return self._windows[self._padded_start[curve] + seg], tn - seg

    def control_points(self, curve: np.ndarray, phase: np.ndarray) -> np.ndarray:
        """The four control points of the segment each loop is on: (M, 4, 3)."""
        return self._segments(curve, phase)[0]

    def evaluate_at(self, curve: np.ndarray, phase: np.ndarray):
        """Positions and derivatives (d/d lt) of loops ``curve`` (M,) at ``phase`` (M,): (M, 3) x 2."""
        ctrl, lt = self._segments(curve, phase)
        # Blend weights [lt^3, lt^2, lt, 1] @ CATMULL_ROM written out per column (Horner form):
        # for a few thousand loops the cost is per numpy call, so fewer, simpler calls win.
        w = np.stack([((-0.5 * lt + 1.0) * lt - 0.5) * lt, (1.5 * lt - 2.5) * lt * lt + 1.0,
                      ((-1.5 * lt + 2.0) * lt + 0.5) * lt, (0.5 * lt - 0.5) * lt * lt], axis=1)
        dw = np.stack([(-1.5 * lt + 2.0) * lt - 0.5, (4.5 * lt - 5.0) * lt,
                       (-4.5 * lt + 4.0) * lt + 0.5, (1.5 * lt - 1.0) * lt], axis=1)
        return np.einsum("mj,mjk->mk", w, ctrl), np.einsum("mj,mjk->mk", dw, ctrl)

    def evaluate(self, t: float):
        """Every loop at time t: positions (C, 3) and derivatives (C, 3)."""
        every = np.arange(len(self))
        return self.evaluate_at(every, phases(t, self.periods))

    def _bends(self):
        """Per segment of every loop (G = all segments): owning loop (G,), index in its loop (G,),
        cubic coefficients (G, 4, 3), the largest norm of the second derivative (G,) and the
        loop's size (C,).  A segment's P'' = 6 a0 lt + 2 a1 is linear in lt, so its largest
        norm is at an end.  Computed once."""
        if not hasattr(self, "_bend_cache"):
            seg_curve = np.repeat(np.arange(len(self)), self.counts)
            seg = np.arange(len(seg_curve)) - np.repeat(self.offsets, self.counts)
            windows = self._windows[self._padded_start[seg_curve] + seg]  # (G, 4, 3)
            coeff = np.matmul(CATMULL_ROM, windows)  # (4, 4) @ each (4, 3)
            end0, end1 = 2 * coeff[:, 1], 6 * coeff[:, 0] + 2 * coeff[:, 1]
            bend = np.sqrt(np.maximum(np.einsum("gk,gk->g", end0, end0),
                                      np.einsum("gk,gk->g", end1, end1)))
            size = (np.maximum.reduceat(self.points, self.offsets, axis=0)
                    - np.minimum.reduceat(self.points, self.offsets, axis=0)).max(axis=1)
            self._bend_cache = seg_curve, seg, coeff, bend, size
        return self._bend_cache

    def bezier_hulls(self) -> np.ndarray:
        """(G, 4, 3) each segment's Bezier control points P1, P1 + (P2 - P0)/6, P2 - (P3 - P1)/6,
        P2: the segment, and every chord between points of it, lies in their convex hull."""
        seg_curve, seg = self._bends()[:2]
        w = self._windows[self._padded_start[seg_curve] + seg]
        return np.stack([w[:, 1], w[:, 1] + (w[:, 2] - w[:, 0]) / 6.0,
                         w[:, 2] - (w[:, 3] - w[:, 1]) / 6.0, w[:, 2]], axis=1)

    def pieces(self, rel_error: float = 2e-4, max_per_segment: int = 1024) -> np.ndarray:
        """(G,) chords per segment for a polyline within ``rel_error`` times each loop's size of
        the curve: n uniform pieces deviate at most m / (8 n^2) (m: the segment's largest
        second derivative), so n = ceil(sqrt(m / (8 rel_error size))), 1 for a straight one."""
        seg_curve, _, _, bend, size = self._bends()
        tol = rel_error * np.maximum(size, 1e-300)[seg_curve]
        return np.clip(np.ceil(np.sqrt(bend / (8 * tol))), 1, max_per_segment).astype(np.int64)

    def chord_error(self, pieces: np.ndarray) -> np.ndarray:
        """(C,) the largest gap, per loop, between the curve and its polyline of ``pieces``
        chords per segment: the bound m / (8 n^2) above, in the loops' own units."""
        bend = self._bends()[3]
        return np.maximum.reduceat(bend / (8.0 * pieces.astype(np.float64) ** 2), self.offsets)

    def polyline(self, rel_error: float = 2e-4, max_per_segment: int = 1024, pieces=None):
        """Sample phases for drawing every loop as a closed polyline whose chords stay within
        ``rel_error`` times the loop's size of the curve (or with ``pieces`` chords per
        segment, as :meth:`pieces` gives).

        Returns (curve (S,), phase (S,), count per loop (C,), points (S, 3)) with each loop's
        samples in order; the points are evaluated from the segments' coefficients directly.
        """
        if not len(self):
            return np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64), np.zeros((0, 3))
        seg_curve, seg, coeff, _, _ = self._bends()
        if pieces is None:
            pieces = self.pieces(rel_error, max_per_segment)
        k = np.arange(int(pieces.sum())) - np.repeat(np.cumsum(pieces) - pieces, pieces)
        curve = np.repeat(seg_curve, pieces)
        lt = k / np.repeat(pieces, pieces)
        phase = (np.repeat(seg, pieces) + lt) / self.counts[curve]
        counts = np.bincount(curve, minlength=len(self))
        owner = np.repeat(np.arange(len(seg_curve)), pieces)
        lt = lt[:, None]
        points = coeff[:, 0][owner] * lt  # Horner, one coefficient gathered at a time
        for j in (1, 2):
            points += coeff[:, j][owner]
            points *= lt
        points += coeff[:, 3][owner]
        return curve, phase, counts, points

    def prepare_frames(self, aligned: np.ndarray) -> None:
        """Precompute rotation-minimising up vectors for the loops ``aligned`` (indices)."""
        self.frames = _Frames(self, np.asarray(aligned, dtype=np.int64))

    def aligned_rotations(self, t: float, deriv: np.ndarray) -> np.ndarray:
        """(A, 3, 3) rotations [X | Y | Z] of the aligned loops at t; deriv is evaluate(t)[1]."""
        return self.frames.rotations(self, t, deriv)


class _Frames:
    """Up vectors of the aligned loops.  A loop in a horizontal plane keeps up = +Y exactly
    (there is no twist to transport); the others ("bent") get rotation-minimising up vectors
    sampled along the loop: ups (B, S + 1, 3)."""

    def __init__(self, curves: CurveSet, aligned: np.ndarray):
        self.aligned = aligned
        y = curves.points[:, 1]  # every loop's height range at once (loops are contiguous)
        rises = (np.maximum.reduceat(y, curves.offsets) - np.minimum.reduceat(y, curves.offsets)
                 if len(curves) else np.zeros(0))
        self.bent = np.flatnonzero(rises[aligned] > 0)
        curve = aligned[self.bent]
        self.samples = curves.counts[curve] * FRAME_SAMPLES_PER_SEGMENT
        b, s_max = len(curve), int(self.samples.max(initial=0))
        k = np.minimum(np.arange(s_max + 1)[None, :], self.samples[:, None])  # (B, S+1)
        frac = k / np.maximum(self.samples[:, None], 1)
        if b:
            pos, der = curves.evaluate_at(np.repeat(curve, s_max + 1),
                                          np.where(frac >= 1, 0, frac).ravel())
            pos, der = pos.reshape(b, s_max + 1, 3), der.reshape(b, s_max + 1, 3)
            self.ups = _transport(pos, _carry_tangents(der), self.samples, frac)
        else:
            self.ups = np.zeros((0, 1, 3))

    def rotations(self, curves: CurveSet, t: float, deriv: np.ndarray) -> np.ndarray:
        x, ok = normalize(deriv if len(deriv) == len(self.aligned) else deriv[self.aligned])
        if not ok.all():  # the loop stops here (repeated points): head along the chord
            bad = np.flatnonzero(~ok)
            curve = self.aligned[bad]
            ctrl = curves.control_points(curve, phases(t, curves.periods[curve]))
            alt, _ = normalize(ctrl[:, 3] - ctrl[:, 0], fallback=(1.0, 0.0, 0.0))
            x[bad], _ = normalize(ctrl[:, 2] - ctrl[:, 1], fallback=alt)
        up = np.zeros_like(x)
        up[:, 1] = 1.0
        if len(self.bent):
            ph = phases(t, curves.periods[self.aligned[self.bent]])
            s = ph * self.samples
            k0 = np.minimum(s.astype(np.int64), self.samples - 1)
            w = (s - k0)[:, None]
            rows = np.arange(len(self.bent))
            up[self.bent] = (1 - w) * self.ups[rows, k0] + w * self.ups[rows, k0 + 1]
        y = _perpendicular(x, up)
        out = np.empty((len(x), 3, 3))
        out[:, :, 0], out[:, :, 1], out[:, :, 2] = x, y, cross(x, y)
        return out


def _transport(pos, tangents, samples, frac) -> np.ndarray:
    """Rotation-minimising up vectors along sampled loops (B, S + 1, 3), starting from +Y made
    perpendicular to the first tangent, with the closing twist spread evenly along the loop."""
    b, s1 = tangents.shape[:2]
    ups = np.empty_like(tangents)
    ups[:, 0] = _perpendicular(tangents[:, 0], np.array([0.0, 1.0, 0.0]))
    for i in range(1, s1):  # double reflection, vectorised over the loops
        ups[:, i] = _reflect_frame(pos[:, i - 1], pos[:, i], tangents[:, i - 1], tangents[:, i],
                                   ups[:, i - 1])
    last = ups[np.arange(b), samples]
    t0 = tangents[:, 0]
    twist = np.arctan2(np.einsum("ij,ij->i", np.cross(last, ups[:, 0]), t0),
                       np.einsum("ij,ij->i", last, ups[:, 0]))
    return _rotate_about(ups, tangents, twist[:, None] * frac)


def _carry_tangents(deriv: np.ndarray) -> np.ndarray:
    """Unit tangents (B, S, 3); where the derivative vanishes (repeated points) the previous
    usable sample's tangent is kept (leading ones take the first usable one; none: +X)."""
    unit, ok = normalize(deriv.reshape(-1, 3), fallback=(1.0, 0.0, 0.0))
    unit, ok = unit.reshape(deriv.shape), ok.reshape(deriv.shape[:2])
    if ok.all():
        return unit
    index = np.where(ok, np.arange(ok.shape[1]), -1)
    last_ok = np.maximum.accumulate(index, axis=1)
    first_ok = np.where(ok.any(axis=1), np.argmax(ok, axis=1), 0)
    source = np.where(last_ok >= 0, last_ok, first_ok[:, None])
    return np.take_along_axis(unit, source[..., None], axis=1)


def _perpendicular(x: np.ndarray, up: np.ndarray) -> np.ndarray:
    """The unit component of ``up`` perpendicular to unit ``x``; if up is parallel to x, the world
    axis least parallel to x is used instead."""
    x = np.atleast_2d(x)
    up = np.broadcast_to(up, x.shape)
    y, ok = normalize(up - np.einsum("ij,ij->i", up, x)[:, None] * x)
    if not ok.all():
        bad = ~ok
        axis = np.eye(3)[np.argmin(np.abs(x[bad]), axis=1)]
        y[bad] = normalize(axis - np.einsum("ij,ij->i", axis, x[bad])[:, None] * x[bad])[0]
    return y


def _reflect_frame(p0, p1, t0, t1, r0):
    """Double-reflection step of a rotation-minimising frame (Wang et al. 2008), (A, 3) each."""
    v1 = p1 - p0
    c1 = np.einsum("ij,ij->i", v1, v1)[:, None]
    safe1 = np.where(c1 > 1e-30, c1, 1.0)
    r_l = np.where(c1 > 1e-30, r0 - (2 / safe1) * np.einsum("ij,ij->i", v1, r0)[:, None] * v1, r0)
    t_l = np.where(c1 > 1e-30, t0 - (2 / safe1) * np.einsum("ij,ij->i", v1, t0)[:, None] * v1, t0)
    v2 = t1 - t_l
    c2 = np.einsum("ij,ij->i", v2, v2)[:, None]
    safe2 = np.where(c2 > 1e-30, c2, 1.0)
    r1 = np.where(c2 > 1e-30, r_l - (2 / safe2) * np.einsum("ij,ij->i", v2, r_l)[:, None] * v2, r_l)
    return _perpendicular(t1, r1)


def _rotate_about(v: np.ndarray, axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) about unit axes (..., 3) by angle (...) (Rodrigues)."""
    c, s = np.cos(angle)[..., None], np.sin(angle)[..., None]
    dot = np.einsum("...i,...i->...", axis, v)[..., None]
    return v * c + np.cross(axis, v) * s + axis * dot * (1 - c)
