"""Triangle and line rasterization into fragments, vectorised over primitives and pixels.

Conventions (engine/backends/base.py): screen x to the right, y down, pixel (i, j) covers
[i, i+1) x [j, j+1) and is sampled at its centre (i + 0.5, j + 0.5); a triangle owns a sample on
its edge only for its top and left edges (the top-left fill rule), so triangles sharing an edge
never both draw it -- and, because coverage is decided on edge functions that both triangles
evaluate from the same numbers (``edge_canonical``), never both miss it either (watertight).
Depth is the reversed-Z z / w in [0, 1] (engine.core.depth), interpolated linearly in screen
space (it is affine there); attributes use perspective-correct barycentrics (lambda_i / w_i).

    xy : (T, 3, 2) float64 screen positions · z : (T, 3) depth · inv_w : (T, 3) 1 / clip w
"""

from __future__ import annotations

import numpy as np

#: Candidate pixels (bounding-box samples) handled per pass, bounding the memory of a pass.
MAX_CANDIDATES = 1 << 17


class Fragments:
    """Covered samples: pixel index (y * width + x), depth, triangle, perspective-correct
    barycentrics (F, 3), and ``q`` = sum(lambda_i / w_i) (F,), which texture derivatives need."""

    __slots__ = ("pix", "depth", "tri", "bary", "q")

    def __init__(self, pix, depth, tri, bary, q):
        self.pix, self.depth, self.tri, self.bary, self.q = pix, depth, tri, bary, q


def screen_area2(xy: np.ndarray) -> np.ndarray:
    """Twice the signed area in screen coordinates (y down): negative for triangles that are
    counter-clockwise on screen as seen by the viewer in y-up terms (front faces)."""
    a, b, c = xy[:, 0], xy[:, 1], xy[:, 2]
    return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])


def barycentric_coefficients(xy: np.ndarray, area2: np.ndarray) -> np.ndarray:
    """Coefficients (T, 3, 3) of lambda_i(x, y) = A x + B y + C, the barycentric weights as
    affine functions of the screen position (for the texcoords' screen derivatives; coverage
    is decided on edge_canonical instead).

    Edge i is opposite vertex i (v1->v2, v2->v0, v0->v1).  Triangles arrive with area2 < 0
    (front-facing order; back faces drawn two-sided are reordered by the caller)."""
    coeff = np.empty((len(xy), 3, 3))
    for i, (j, k) in enumerate([(1, 2), (2, 0), (0, 1)]):
        pa, pb = xy[:, j], xy[:, k]
        # lambda_i = edge(pa, pb, p) / area2, edge = (pb - pa) x (p - pa)
        coeff[:, i, 0] = -(pb[:, 1] - pa[:, 1]) / area2
        coeff[:, i, 1] = (pb[:, 0] - pa[:, 0]) / area2
        coeff[:, i, 2] = ((pb[:, 1] - pa[:, 1]) * pa[:, 0] - (pb[:, 0] - pa[:, 0]) * pa[:, 1]) / area2
    return coeff


def edge_canonical(xy: np.ndarray) -> np.ndarray:
    """(T, 3, 5) per edge i (v1->v2, v2->v0, v0->v1): ux, uy, dx, dy, sign, where u is the
    edge's lower end point in (y, x) order, (dx, dy) = v - u, and sign makes
    E_i(p) = sign * (dx (p.y - u.y) - dy (p.x - u.x)) >= 0 inside.

    Coverage is decided on E_i, not on the normalised coefficients (which divide by each
    triangle's area and expand around its own vertex): a shared edge is then evaluated from
    the same numbers in the same order by both triangles, E exactly negated, so with the
    top-left rule every pixel centre on or near it belongs to exactly one (watertight)."""
    out = np.empty((len(xy), 3, 5))
    for i, (j, k) in enumerate([(1, 2), (2, 0), (0, 1)]):
        pa, pb = xy[:, j], xy[:, k]
        a_first = (pa[:, 1] < pb[:, 1]) | ((pa[:, 1] == pb[:, 1]) & (pa[:, 0] <= pb[:, 0]))
        u = np.where(a_first[:, None], pa, pb)
        v = np.where(a_first[:, None], pb, pa)
        out[:, i, 0:2] = u
        out[:, i, 2:4] = v - u
        # inside: edge(pa, pb, p) / area2 >= 0 with area2 < 0, i.e. edge(pa, pb, p) <= 0, and
        # edge(pa, pb, p) = +-edge(u, v, p); E = -edge(pa, pb, p)
        out[:, i, 4] = np.where(a_first, -1.0, 1.0)
    return out


def top_left_edges(edges: np.ndarray) -> np.ndarray:
    """(T, 3) the top-left flags of the canonical edges.  The edge as the triangle runs it is
    (pb - pa) = -sign (dx, dy); with y down and the corners counter-clockwise as seen on screen,
    a left edge runs down the screen (dy > 0) and a top edge horizontally to the left (dy == 0,
    dx < 0)."""
    dx, dy = -edges[:, :, 4] * edges[:, :, 2], -edges[:, :, 4] * edges[:, :, 3]
    return (dy > 0) | ((dy == 0) & (dx < 0))


def rasterize(xy, z, inv_w, width: int, height: int):
    """Yield Fragments for triangles already clipped to w > 0 and ordered front-facing.

    Candidates are generated per (triangle, pixel row) span: on the row through pixel centres
    y + 0.5 each edge function is linear in x, so the covered columns are an interval computed
    in closed form, widened by one pixel each side against rounding and then tested exactly
    (with the top-left rule).  A big triangle thus costs about its area, not its bounding box's."""
    area2 = screen_area2(xy)
    keep = np.flatnonzero(np.isfinite(area2) & (area2 < 0))
    if not len(keep):
        return
    xy, z, inv_w, area2 = xy[keep], z[keep], inv_w[keep], area2[keep]
    lo = np.clip(np.ceil(xy.min(axis=1) - 0.5), 0, [width, height]).astype(np.int64)
    hi = np.clip(np.floor(xy.max(axis=1) - 0.5), -1, [width - 1, height - 1]).astype(np.int64)
    rows = np.maximum(hi[:, 1] - lo[:, 1] + 1, 0) * (hi[:, 0] >= lo[:, 0])
    edges = edge_canonical(xy)
    top_left = top_left_edges(edges)
    # one entry per (triangle, row): the row's candidate columns [x0, x1]
    r_tri = np.repeat(np.arange(len(xy)), rows)
    r_y = lo[r_tri, 1] + np.arange(int(rows.sum())) - np.repeat(np.cumsum(rows) - rows, rows)
    x0, x1 = _row_spans(edges[r_tri], r_y + 0.5, lo[r_tri, 0], hi[r_tri, 0])
    count = np.maximum(x1 - x0 + 1, 0)
    bounds = np.cumsum(count)
    start = 0
    while start < len(count):  # passes of at most MAX_CANDIDATES samples
        base = bounds[start - 1] if start else 0
        stop = max(int(np.searchsorted(bounds, base + MAX_CANDIDATES, side="right")), start + 1)
        sel = slice(start, stop)
        yield _pass(r_tri[sel], r_y[sel], x0[sel], count[sel], keep, edges, -area2, top_left, z,
                    inv_w, width)
        start = stop


def _row_spans(e: np.ndarray, y: np.ndarray, left: np.ndarray, right: np.ndarray):
    """Columns [x0, x1] (R,) whose centres may be inside on row centre y, from the canonical
    edges e (R, 3, 5) (edge_canonical): where each edge crosses the row, taken from its own end
    points (so no area division or expansion around another vertex can throw it off), with one
    pixel of margin each side, clamped to [left, right].  The exact test decides the rest."""
    ux, uy, dx, dy, sign = (e[:, :, k] for k in range(5))
    t = y[:, None] - uy
    with np.errstate(divide="ignore", invalid="ignore"):
        cross = ux + dx * t / dy                     # the edge's x on this row
    slope = -sign * dy                               # dE/dx: > 0, inside is x >= cross
    lower = np.where(slope > 0, cross, -np.inf).max(axis=1)
    upper = np.where(slope < 0, cross, np.inf).min(axis=1)
    # a horizontal edge (dy == 0) does not depend on x: the row is out when E < 0
    empty = ((dy == 0) & (sign * dx * t < 0)).any(axis=1)
    x0 = np.maximum(np.ceil(np.nan_to_num(lower, nan=np.inf, neginf=-1e18) - 0.5) - 1, left)
    x1 = np.minimum(np.floor(np.nan_to_num(upper, nan=-np.inf, posinf=1e18) - 0.5) + 1, right)
    x1 = np.where(empty, x0 - 1, x1)
    return x0.astype(np.int64), x1.astype(np.int64)


def _pass(tri_r, y_r, x0_r, count_r, keep, edges, area, top_left, z, inv_w,
          width) -> Fragments:
    row = np.repeat(np.arange(len(tri_r)), count_r)
    tri = tri_r[row]
    px = x0_r[row] + (np.arange(len(row)) - np.repeat(np.cumsum(count_r) - count_r, count_r))
    py = y_r[row]
    e = edges[tri_r]  # (R, 3, 5) per row: the watertight edge functions (edge_canonical)
    ry = e[:, :, 4] * e[:, :, 2] * ((y_r + 0.5)[:, None] - e[:, :, 1])  # sign dx (y - uy)
    sdy, ux = e[:, :, 4] * e[:, :, 3], e[:, :, 0]
    ef = ry[row] - sdy[row] * ((px + 0.5)[:, None] - ux[row])
    inside = ((ef > 0) | ((ef == 0) & top_left[tri])).all(axis=1)
    tri, px, py = tri[inside], px[inside], py[inside]
    lam = ef[inside] / area[tri][:, None]  # barycentrics: E_i / (2 x area)
    depth = (lam * z[tri]).sum(axis=1)
    pw = lam * inv_w[tri]
    q = pw.sum(axis=1)
    return Fragments(py * width + px, depth, keep[tri], pw / q[:, None], q)


def rasterize_lines(a: np.ndarray, b: np.ndarray, za: np.ndarray, zb: np.ndarray,
                    width: int, height: int):
    """Pixels of screen segments a -> b (K, 2), already clipped to the view volume.

    Like OpenGL's line rule: along the major axis, one fragment per pixel whose centre lies in
    the segment's span; on the minor axis, the pixel containing the line at that centre, with
    ties on a pixel boundary going to the left column / the lower-on-screen row... in GL window
    terms to pixel (ceil(x) - 1, ceil(y) - 1), which in this top-row-first layout is column
    ``ceil(x) - 1`` and row ``floor(y)``.  Returns (pix, depth, segment)."""
    d = b - a
    x_major = np.abs(d[:, 0]) >= np.abs(d[:, 1])
    major = np.where(x_major, 0, 1)
    rows = np.arange(len(a))
    start = np.minimum(a[rows, major], b[rows, major])
    end = np.maximum(a[rows, major], b[rows, major])
    first = np.ceil(start - 0.5).astype(np.int64)  # centres c + 0.5 in [start, end)
    last = np.ceil(end - 0.5).astype(np.int64) - 1
    steps = np.maximum(last - first + 1, 0)
    seg = np.repeat(rows, steps)
    k = first[seg] + (np.arange(int(steps.sum())) - np.repeat(np.cumsum(steps) - steps, steps))
    centre = k + 0.5
    span = d[seg, major[seg]]
    t = np.clip((centre - a[seg, major[seg]]) / np.where(span == 0, 1.0, span), 0.0, 1.0)
    minor = a[seg, 1 - major[seg]] + t * d[seg, 1 - major[seg]]
    xm = x_major[seg]
    px = np.where(xm, k, np.ceil(minor).astype(np.int64) - 1)
    py = np.where(xm, np.floor(minor).astype(np.int64), k)
    depth = za[seg] + (zb[seg] - za[seg]) * t
    ok = (px >= 0) & (px < width) & (py >= 0) & (py < height) & (depth >= 0) & (depth <= 1)
    return py[ok] * width + px[ok], depth[ok], seg[ok]
