"""Clipping in homogeneous clip space, before the perspective divide.

Clip space is the reversed-Z one (engine.core.depth): 0 <= z <= w inside, z = w the near plane.
Triangles are clipped against the near plane only (z <= w): that is what makes geometry behind
the camera, or a camera inside a skybox, come out right.  The other planes need no clipping: the
rasterizer clamps to the screen and drops samples beyond the far plane.  Interpolating attributes
linearly in clip space before the divide keeps them perspective-correct.

Line segments are clipped against all six planes (Liang-Barsky), so a 200 000-unit axis becomes a
segment of screen size before it is stepped pixel by pixel.

    clip : (T, 3, 4) float64 triangle corners · attrs : (T, 3, K) varyings
"""

from __future__ import annotations

import numpy as np

#: Minimum clip w kept by the near clip (guards the divide).
EPS_W = 1e-9


def clip_near(clip: np.ndarray, attrs: np.ndarray):
    """Triangles and varyings after clipping to z <= w: (T', 3, 4), (T', 3, K), and the index of
    the source triangle of each output triangle (T',).  A triangle with one corner outside
    becomes two, with two outside one, with three outside none."""
    d = clip[:, :, 3] - clip[:, :, 2]  # signed distance to the near plane (>= 0 inside)
    out = d < 0
    n_out = out.sum(axis=1)
    whole = np.flatnonzero(n_out == 0)
    res_c, res_a, res_src = [clip[whole]], [attrs[whole]], [whole]
    for n_bad in (1, 2):
        idx = np.flatnonzero(n_out == n_bad)
        if not len(idx):
            continue
        c, a, dd, o = clip[idx], attrs[idx], d[idx], out[idx]
        # rotate corners so that the odd one (the single outside, or the single inside) is first
        odd = np.argmax(o if n_bad == 1 else ~o, axis=1)
        roll = (odd[:, None] + np.arange(3)) % 3
        rows = np.arange(len(idx))[:, None]
        c, a, dd = c[rows, roll], a[rows, roll], dd[rows, roll]
        # intersections on edges 0-1 and 0-2
        t1 = (dd[:, 0] / (dd[:, 0] - dd[:, 1]))[:, None]
        t2 = (dd[:, 0] / (dd[:, 0] - dd[:, 2]))[:, None]
        c01, c02 = c[:, 0] + t1 * (c[:, 1] - c[:, 0]), c[:, 0] + t2 * (c[:, 2] - c[:, 0])
        a01, a02 = a[:, 0] + t1 * (a[:, 1] - a[:, 0]), a[:, 0] + t2 * (a[:, 2] - a[:, 0])
        if n_bad == 1:  # quad (c01, c1, c2, c02) -> two triangles, same winding
            res_c += [np.stack([c01, c[:, 1], c[:, 2]], 1), np.stack([c01, c[:, 2], c02], 1)]
            res_a += [np.stack([a01, a[:, 1], a[:, 2]], 1), np.stack([a01, a[:, 2], a02], 1)]
            res_src += [idx, idx]
        else:  # only corner 0 is inside: triangle (c0, c01, c02)
            res_c.append(np.stack([c[:, 0], c01, c02], 1))
            res_a.append(np.stack([a[:, 0], a01, a02], 1))
            res_src.append(idx)
    return np.concatenate(res_c), np.concatenate(res_a), np.concatenate(res_src)


def clip_segments(p0: np.ndarray, p1: np.ndarray):
    """Liang-Barsky against the six clip planes: (kept indices, p0', p1') for (K, 4) ends."""
    d = p1 - p0
    t0, t1 = np.zeros(len(p0)), np.ones(len(p0))
    for axis in range(3):
        for sign in (1.0, -1.0):
            # inside: w + sign * coord >= 0 (x, y); z >= 0 and w - z >= 0 (reversed Z)
            w0, wd = (p0[:, 3], d[:, 3]) if axis < 2 or sign < 0 else (0.0, 0.0)
            f0 = w0 + sign * p0[:, axis]
            df = wd + sign * d[:, axis]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = -f0 / df
            entering = df > 0
            leaving = df < 0
            t0 = np.where(entering, np.maximum(t0, t), t0)
            t1 = np.where(leaving, np.minimum(t1, t), t1)
            t1 = np.where((df == 0) & (f0 < 0), -1.0, t1)  # parallel and outside
    keep = np.flatnonzero(t0 <= t1)
    q0 = p0[keep] + t0[keep, None] * d[keep]
    q1 = p0[keep] + t1[keep, None] * d[keep]
    return keep, q0, q1
