"""Animated local matrices for many rows at once.

Each animated row's local matrix is its steps multiplied in document order.  Static runs are
pre-multiplied at build time, so a row with k timed steps is ``S0 @ T1(t) @ S1 @ ... @ Tk(t) @ Sk``.
All rows are padded to the same number of factors and evaluated slot by slot: one batched
product per slot, with the timed matrices of every row computed together per kind (all timed
rotations in one call, all Catmull-Rom loops in one call, ...).  No per-row Python per frame.

    rows    : (A,) int64 row indices of the animated rows
    returns : (A, 4, 4) float64 local matrices
"""

from __future__ import annotations

import numpy as np

from engine.core.curves import CurveSet, phases
from engine.core.steps import CurveTranslate, TimedRotate, TimedScale, is_timed
from engine.core.transforms import identities, rotations, scalings, static_step_matrix, translations

_KINDS = (TimedRotate, CurveTranslate, TimedScale)


class AnimationProgram:
    """Compiled timed transforms of the animated rows.

    Rows are kept in their own order, most timed steps first, so that the rows having a j-th
    timed step are always a prefix ``[:n_j]``: step j is one batched product on that prefix.
    ``rows`` gives the row index of each program entry.
    """

    def __init__(self, rows: np.ndarray, step_lists: list[tuple]):
        factors = [_factors(steps) for steps in step_lists]
        k = np.array([len(f) // 2 for f in factors], dtype=np.int64)  # timed steps per row
        perm = np.argsort(-k, kind="stable")
        self.rows = np.asarray(rows, dtype=np.int64)[perm]
        factors = [factors[i] for i in perm]
        k = k[perm]
        self.rot_period, self.rot_axis, self.rot_sign = [], [], []
        curve_pts, curve_periods, curve_align = [], [], []
        scale_pts, scale_periods = [], []
        s0 = np.array([f[0] for f in factors]).reshape(-1, 4, 4)
        self.s0 = None if _all_identity(s0) else s0
        self.steps = []  # per timed step j: (n_j, {kind: (dest, src)}, S_j or None)
        for j in range(1, int(k.max(initial=0)) + 1):
            n_j = int((k >= j).sum())
            dest = {kind: [] for kind in _KINDS}
            src = {kind: [] for kind in _KINDS}
            for i in range(n_j):
                step = factors[i][2 * j - 1]
                dest[type(step)].append(i)
                if isinstance(step, TimedRotate):
                    src[TimedRotate].append(len(self.rot_period))
                    self.rot_period.append(step.period)
                    self.rot_axis.append(step.axis)
                    self.rot_sign.append(-1.0 if step.clockwise else 1.0)
                elif isinstance(step, CurveTranslate):
                    src[CurveTranslate].append(len(curve_pts))
                    curve_pts.append(step.points)
                    curve_periods.append(step.period)
                    curve_align.append(step.align)
                else:
                    src[TimedScale].append(len(scale_pts))
                    scale_pts.append(step.points)
                    scale_periods.append(step.period)
            parts = {kind: (np.array(dest[kind], np.int64), np.array(src[kind], np.int64))
                     for kind in _KINDS if dest[kind]}
            after = np.array([factors[i][2 * j] for i in range(n_j)]).reshape(-1, 4, 4)
            self.steps.append((n_j, parts, None if _all_identity(after) else after))
        self.rot_period = np.array(self.rot_period, dtype=np.float64)
        self.rot_axis = np.array(self.rot_axis, dtype=np.float64).reshape(-1, 3)
        self.rot_sign = np.array(self.rot_sign, dtype=np.float64)
        self.curves = CurveSet(curve_pts, curve_periods)
        self.aligned = np.flatnonzero(np.array(curve_align, dtype=bool))
        if self.aligned.size:
            self.curves.prepare_frames(self.aligned)
        self.scales = CurveSet(scale_pts, scale_periods)

    def timed_matrices(self, t: float) -> dict:
        """Every timed step's matrix at time t, per kind: {kind: (n_kind, 4, 4)}."""
        out = {}
        if len(self.rot_period):
            angles = self.rot_sign * 2 * np.pi * phases(t, self.rot_period)
            out[TimedRotate] = rotations(angles, self.rot_axis)
        if len(self.curves):
            pos, deriv = self.curves.evaluate(t)
            mats = translations(pos)
            if self.aligned.size == len(self.curves):  # all aligned (the solar system's belt)
                mats[:, :3, :3] = self.curves.aligned_rotations(t, deriv)
            elif self.aligned.size:
                mats[self.aligned, :3, :3] = self.curves.aligned_rotations(t, deriv)
            out[CurveTranslate] = mats
        if len(self.scales):
            out[TimedScale] = scalings(self.scales.evaluate(t)[0])
        return out

    def evaluate(self, t: float) -> np.ndarray:
        """Local matrices at time t, (A, 4, 4), in the order of ``rows``."""
        timed = self.timed_matrices(t)
        acc = None if self.s0 is None else self.s0.copy()
        for j, (n, parts, after) in enumerate(self.steps):
            if len(parts) == 1:
                kind, (dest, src) = next(iter(parts.items()))
                factor = timed[kind][src]  # a fresh array; dest is 0..n-1 in order
            else:
                factor = np.empty((n, 4, 4))
                for kind, (dest, src) in parts.items():
                    factor[dest] = timed[kind][src]
            if acc is None:  # j == 0 covers every row: the first factor is the start
                acc = factor
            else:
                np.matmul(acc[:n], factor, out=acc[:n])
            if after is not None:
                np.matmul(acc[:n], after, out=acc[:n])
        return identities(len(self.rows)) if acc is None else acc


def _all_identity(mats: np.ndarray) -> bool:
    return bool(np.array_equal(mats, np.broadcast_to(np.eye(4), mats.shape)))


def _factors(steps: tuple) -> list:
    """[S0, T1, S1, ..., Tk, Sk]: static runs as (4, 4) matrices, timed steps as themselves."""
    out, acc = [], np.eye(4)
    for step in steps:
        if is_timed(step):
            out += [acc, step]
            acc = np.eye(4)
        else:
            acc = acc @ static_step_matrix(step)
    out.append(acc)
    return out


def static_local(steps: tuple) -> np.ndarray:
    """The (4, 4) local matrix of a step list without timed steps."""
    acc = np.eye(4)
    for step in steps:
        acc = acc @ static_step_matrix(step)
    return acc
