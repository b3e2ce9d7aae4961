"""Animated local matrices for many rows at once.

A row's local matrix is its steps multiplied in document order; static runs are pre-multiplied
at build time, so a row with k timed steps is ``S0 @ T1(t) @ S1 @ ... @ Tk(t) @ Sk``.  Every timed
step of a kind is evaluated for all rows in one call (all rotation angles, all Catmull-Rom loops).

Most rows have exactly one timed step, ``S0 @ T(t) @ S1``, and get closed forms with the static
parts folded in at build time (A, b: the 3x3 and translation of an affine matrix):

* timed rotation, R = I + sin(a) K + (1 - cos(a)) K^2 (Rodrigues, K the axis' cross matrix), so
  ``local = P0 + sin(a) P1 + (1 - cos(a)) P2`` with three precomputed 3x4 matrices;
* Catmull-Rom translation by p: ``local = [A0 A1 | A0 (b1 + p) + b0]`` -- only the translation
  moves; with ``align`` the rotation R(t) enters as ``A0 R A1`` and ``A0 R b1``.

Rows with several timed steps (or a timed or growing scale) take the general path: one batched 4x4 product
per factor.  No per-row Python per frame.
"""

from __future__ import annotations

import numpy as np

from engine.core.curves import CurveSet, phases
from engine.core.normals import directions
from engine.core.steps import CurveTranslate, GrowScale, TimedRotate, TimedScale, is_timed
from engine.core.transforms import (
    identities, rotations, scalings, static_step_matrices, static_step_matrix, translations,
)

_KINDS = (TimedRotate, CurveTranslate, TimedScale, GrowScale)


class _Tables:
    """Every timed step of the program, per kind, with its index in its kind's table."""

    def __init__(self):
        self.rot_period, self.rot_axis, self.rot_sign = [], [], []
        self.curve_pts, self.curve_period, self.curve_align = [], [], []
        self.scale_pts, self.scale_period = [], []
        self.grow_target, self.grow_period = [], []

    def add(self, step) -> int:
        if isinstance(step, TimedRotate):
            self.rot_period.append(step.period)
            self.rot_axis.append(directions(step.axis)[0][0])  # 1e200 long: no overflow
            self.rot_sign.append(-1.0 if step.clockwise else 1.0)
            return len(self.rot_period) - 1
        if isinstance(step, CurveTranslate):
            self.curve_pts.append(step.points)
            self.curve_period.append(step.period)
            self.curve_align.append("outward" if step.outward else step.align)
            return len(self.curve_pts) - 1
        if isinstance(step, GrowScale):
            self.grow_target.append(step.target)
            self.grow_period.append(step.period)
            return len(self.grow_target) - 1
        self.scale_pts.append(step.points)
        self.scale_period.append(step.period)
        return len(self.scale_pts) - 1

    def freeze(self) -> None:
        self.rot_period = np.array(self.rot_period, dtype=np.float64)
        self.rot_axis = np.array(self.rot_axis, dtype=np.float64).reshape(-1, 3)
        self.rot_sign = np.array(self.rot_sign, dtype=np.float64)
        self.curves = CurveSet(self.curve_pts, self.curve_period)
        self.is_aligned = np.array([bool(a) for a in self.curve_align], dtype=bool)
        self.aligned = np.flatnonzero(self.is_aligned)
        #: among the aligned loops, those whose +X points away from the origin, not along
        self.outward = np.array([a == "outward" for a in self.curve_align], dtype=bool)[
            self.aligned]
        if self.aligned.size:
            self.curves.prepare_frames(self.aligned)
        self.scales = CurveSet(self.scale_pts, self.scale_period)
        self.grow_target = np.array(self.grow_target, dtype=np.float64).reshape(-1, 3)
        self.grow_period = np.array(self.grow_period, dtype=np.float64)


class _Frame:
    """The timed values of one time t, computed once and shared by all paths."""

    def __init__(self, tables: _Tables, t: float):
        self.angle = tables.rot_sign * 2 * np.pi * phases(t, tables.rot_period)
        self.pos = self.deriv = self.rot = None
        if len(tables.curves):
            self.pos, self.deriv = tables.curves.evaluate(t)
            heading = self.deriv
            if tables.outward.any():  # +X from the origin to the point (up as for the tangent)
                heading = self.deriv[tables.aligned]
                heading[tables.outward] = self.pos[tables.aligned[tables.outward]]
            if tables.aligned.size == len(tables.curves):
                self.rot = tables.curves.aligned_rotations(t, heading)
            elif tables.aligned.size:
                self.rot = np.zeros((len(tables.curves), 3, 3))
                self.rot[tables.aligned] = tables.curves.aligned_rotations(t, heading)
        self.scale = tables.scales.evaluate(t)[0] if len(tables.scales) else None
        self.grow = tables.grow_target * np.clip(t / tables.grow_period, 0.0, 1.0)[:, None]

    def matrices(self, kind, src: np.ndarray, tables: _Tables) -> np.ndarray:
        """(n, 4, 4) matrices of the timed steps ``src`` of ``kind``."""
        if kind is TimedRotate:
            return rotations(self.angle[src], tables.rot_axis[src])
        if kind is CurveTranslate:
            mats = translations(self.pos[src])
            if self.rot is not None:
                aligned = tables.is_aligned[src]
                mats[aligned, :3, :3] = self.rot[src[aligned]]
            return mats
        if kind is GrowScale:
            return scalings(self.grow[src])
        return scalings(self.scale[src])


def _cross_matrix(axis: np.ndarray) -> np.ndarray:
    """(n, 3, 3) K with K v = axis x v."""
    k = np.zeros((len(axis), 3, 3))
    k[:, 0, 1], k[:, 0, 2] = -axis[:, 2], axis[:, 1]
    k[:, 1, 0], k[:, 1, 2] = axis[:, 2], -axis[:, 0]
    k[:, 2, 0], k[:, 2, 1] = -axis[:, 1], axis[:, 0]
    return k


class AnimationProgram:
    """Compiled timed transforms of the animated rows; ``write(local, t)`` fills their rows."""

    def __init__(self, rows: np.ndarray, step_lists: list[tuple]):
        rows = np.asarray(rows, dtype=np.int64)
        tables = self.tables = _Tables()
        factors = all_factors(step_lists)
        ids = [[tables.add(f[j]) for j in range(1, len(f), 2)] for f in factors]
        tables.freeze()
        single = [i for i, f in enumerate(factors)
                  if len(f) == 3 and isinstance(f[1], (TimedRotate, CurveTranslate))]
        general = sorted(set(range(len(factors))) - set(single))
        rot = [i for i in single if isinstance(factors[i][1], TimedRotate)]
        cur = [i for i in single if isinstance(factors[i][1], CurveTranslate)]
        self._rotation_path(rows, factors, ids, rot)
        self._curve_path(rows, factors, ids, cur)
        self._general_path(rows, factors, ids, general)
        self.rows = rows

    # ------------------------------------------------------------------ build

    def _rotation_path(self, rows, factors, ids, members) -> None:
        self.rot_rows = rows[members]
        self.rot_src = np.array([ids[i][0] for i in members], dtype=np.int64)
        s0 = np.array([factors[i][0] for i in members]).reshape(-1, 4, 4)
        s1 = np.array([factors[i][2] for i in members]).reshape(-1, 4, 4)
        k = np.zeros((len(members), 4, 4))
        k[:, :3, :3] = _cross_matrix(self.tables.rot_axis[self.rot_src])
        # local = S0 (I + s K + (1 - c) K^2) S1, K padded with zeros to 4x4
        self.rot_p = [(s0 @ s1)[:, :3], (s0 @ k @ s1)[:, :3], (s0 @ k @ k @ s1)[:, :3]]

    def _curve_path(self, rows, factors, ids, members) -> None:
        """Two sub-paths built once, so no mask is applied per frame: plain and aligned."""
        src = np.array([ids[i][0] for i in members], dtype=np.int64)
        aligned = self.tables.is_aligned[src] if len(members) else np.zeros(0, bool)
        self.curve_paths = []
        for keep, is_aligned in ((~aligned, False), (aligned, True)):
            chosen = [m for m, k in zip(members, keep) if k]
            if not chosen:
                continue
            s0 = np.array([factors[i][0] for i in chosen]).reshape(-1, 4, 4)
            s1 = np.array([factors[i][2] for i in chosen]).reshape(-1, 4, 4)
            a0 = s0[:, :3, :3]
            self.curve_paths.append(dict(
                rows=rows[chosen], src=src[keep], aligned=is_aligned,
                a0=None if np.array_equal(a0, np.broadcast_to(np.eye(3), a0.shape)) else a0,
                a1=s1[:, :3, :3], b1=s1[:, :3, 3], b0=s0[:, :3, 3],
                fixed=(s0 @ s1)[:, :3]))  # the 3x3 part when not aligned

    def _general_path(self, rows, factors, ids, members) -> None:
        """Rows sorted by timed-step count (most first), so step j's rows are a prefix."""
        k = np.array([len(factors[i]) // 2 for i in members], dtype=np.int64)
        order = [members[i] for i in np.argsort(-k, kind="stable")]
        k = np.sort(k)[::-1]
        self.gen_rows = rows[order]
        s0 = np.array([factors[i][0] for i in order]).reshape(-1, 4, 4)
        self.gen_s0 = None if _all_identity(s0) else s0
        self.gen_steps = []
        for j in range(1, int(k.max(initial=0)) + 1):
            n = int((k >= j).sum())
            parts = {}
            for kind in _KINDS:
                dest = [i for i in range(n) if isinstance(factors[order[i]][2 * j - 1], kind)]
                if dest:
                    src = [ids[order[i]][j - 1] for i in dest]
                    parts[kind] = (np.array(dest, np.int64), np.array(src, np.int64))
            after = np.array([factors[order[i]][2 * j] for i in range(n)]).reshape(-1, 4, 4)
            self.gen_steps.append((n, parts, None if _all_identity(after) else after))

    # ------------------------------------------------------------------ per frame

    def write(self, local: np.ndarray, t: float) -> None:
        """Fill the animated rows of ``local`` (R, 4, 4) for time t."""
        frame = _Frame(self.tables, t)
        if len(self.rot_rows):
            a = frame.angle[self.rot_src][:, None, None]
            p0, p1, p2 = self.rot_p
            local[self.rot_rows, :3] = p0 + np.sin(a) * p1 + (1.0 - np.cos(a)) * p2
        for path in self.curve_paths:
            self._write_curves(local, frame, path)
        if len(self.gen_rows):
            local[self.gen_rows] = self._general(frame)

    @staticmethod
    def _write_curves(local, frame, path) -> None:
        """local = S0 [R p] S1: 3x3 part A0 R A1 (fixed when not aligned), translation
        A0 (R b1 + p) + b0."""
        p = frame.pos[path["src"]]
        a0 = path["a0"]
        if path["aligned"]:
            r = frame.rot[path["src"]]
            if a0 is not None:
                r = np.matmul(a0, r)  # (einsum is ~8x slower for batched 3x3)
            block = np.empty((len(p), 3, 4))
            block[:, :, :3] = np.matmul(r, path["a1"])
            shift = np.einsum("nij,nj->ni", r, path["b1"])
            shift += p if a0 is None else np.einsum("nij,nj->ni", a0, p)
        else:
            block = path["fixed"].copy()
            moved = path["b1"] + p
            shift = moved if a0 is None else np.einsum("nij,nj->ni", a0, moved)
        block[:, :, 3] = shift + path["b0"]
        local[path["rows"], :3] = block

    def _general(self, frame) -> np.ndarray:
        acc = None if self.gen_s0 is None else self.gen_s0.copy()
        for n, parts, after in self.gen_steps:
            if len(parts) == 1:
                kind, (dest, src) = next(iter(parts.items()))
                factor = frame.matrices(kind, src, self.tables)  # dest is 0..n-1 in order
            else:
                factor = np.empty((n, 4, 4))
                for kind, (dest, src) in parts.items():
                    factor[dest] = frame.matrices(kind, src, self.tables)
            if acc is None:  # the first step covers every row
                acc = factor
            else:
                np.matmul(acc[:n], factor, out=acc[:n])
            if after is not None:
                np.matmul(acc[:n], after, out=acc[:n])
        return identities(len(self.gen_rows)) if acc is None else acc


def _all_identity(mats: np.ndarray) -> bool:
    return bool(np.array_equal(mats, np.broadcast_to(np.eye(4), mats.shape)))


def all_factors(step_lists: list) -> list[list]:
    """Per step list [S0, T1, S1, ..., Tk, Sk]: its static runs as (4, 4) matrices, its timed
    steps as themselves.  The static steps' matrices are made in one batch per kind and per
    position in their run (a scene of 4000 animated groups made 8000 identities and 4000
    single matrices one call at a time); each run is the product of its steps in order, its
    first step's matrix itself, then each next one multiplied on the right."""
    runs: list[list] = []   # the static steps of every run, all lists' runs in a row
    shapes: list[list] = []  # per list: run numbers (int) and timed steps, in order
    for steps in step_lists:
        shape, run = [], []
        for step in steps:
            if is_timed(step):
                shape += [len(runs), step]
                runs.append(run)
                run = []
            else:
                run.append(step)
        shape.append(len(runs))
        runs.append(run)
        shapes.append(shape)
    matrices = identities(len(runs))
    for k in range(max((len(run) for run in runs), default=0)):
        rows = [r for r, run in enumerate(runs) if len(run) > k]
        made = static_step_matrices([runs[r][k] for r in rows])
        matrices[rows] = made if k == 0 else matrices[rows] @ made
    return [[matrices[x] if type(x) is int else x for x in shape] for shape in shapes]


def static_local(steps: tuple) -> np.ndarray:
    """The (4, 4) local matrix of a step list without timed steps."""
    acc = np.eye(4)
    for step in steps:
        acc = acc @ static_step_matrix(step)
    return acc
