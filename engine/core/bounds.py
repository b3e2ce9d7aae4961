"""Bounding spheres: tight spheres of point sets, their transforms, and spheres of spheres.

    centers : (N, 3) float64; radii : (N,) float64 (a negative radius marks "empty")
"""

from __future__ import annotations

import numpy as np

from engine.core.indices import distinct
from engine.core.transforms import max_axis_scale, transform_points

#: Iterations of the Badoiu-Clarkson refinement (error of the radius ~ r / sqrt(iterations)
#: at worst; in practice within 1 % of the minimum after a few dozen).
REFINE_ITERATIONS = 64
#: Above this many points the refinement steers by a sample (see bounding_sphere).
REFINE_SAMPLE = 16384


def _radius(points: np.ndarray, center: np.ndarray) -> float:
    return float(np.sqrt(((points - center) ** 2).sum(axis=1).max()))


def bounding_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """A tight sphere around ``points`` (N, 3): never larger than the original engine's sphere
    (centroid + farthest point), usually close to the minimum enclosing sphere.

    Candidates: the centroid, the box centre, and a Badoiu-Clarkson iteration (step towards the
    farthest point with a shrinking step) started from the box centre; the smallest wins.  The
    radius is always the exact maximum distance from the chosen centre, so the sphere encloses
    every point.  An empty set gives centre 0 and radius -1 ("empty").

    Past REFINE_SAMPLE points the iteration steers by an evenly strided sample plus the points
    farthest from the box centre and the extremes along each axis (what the farthest point
    usually is): 64 passes over a million points took 2 s.  Only where the centre lands can
    change; the radius is still measured over every point.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(p) == 0:
        return np.zeros(3), -1.0
    lo, hi = p.min(axis=0), p.max(axis=0)
    candidates = [p.mean(axis=0), (lo + hi) / 2]
    c = candidates[1].copy()
    steer = p
    if len(p) > REFINE_SAMPLE:
        d2 = ((p - c) ** 2).sum(axis=1)
        far = np.argpartition(d2, len(p) - REFINE_SAMPLE // 4)[len(p) - REFINE_SAMPLE // 4:]
        extremes = np.concatenate([p.argmin(axis=0), p.argmax(axis=0)])
        stride = np.arange(0, len(p), len(p) // (REFINE_SAMPLE // 2) + 1)
        steer = p[distinct(np.concatenate([far, extremes, stride]))]
    for i in range(1, REFINE_ITERATIONS + 1):
        far = steer[np.argmax(((steer - c) ** 2).sum(axis=1))]
        c += (far - c) / (i + 1)
    candidates.append(c)
    radii = [_radius(p, c) for c in candidates]
    best = int(np.argmin(radii))
    return candidates[best], radii[best]


def centroid_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """The original engine's sphere: the centroid and the farthest point (for comparison)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    c = p.mean(axis=0)
    return c, _radius(p, c)


def transform_spheres(matrices: np.ndarray, centers: np.ndarray, radii: np.ndarray):
    """World spheres: centre' = M c, radius' = r * largest axis scale of M (covers any shear)."""
    return transform_points(matrices, centers), radii * max_axis_scale(matrices)


class MergePlan:
    """Which sphere rows enclose which, with the index work done once.

    A parent with a single child simply takes its sphere (``copy_parents`` <- ``copy_children``,
    the common case of a group holding one model); the others are runs of ``children`` sorted
    by parent, starting at ``starts``, enclosed by ``parents``.
    """

    __slots__ = ("copy_children", "copy_parents", "children", "starts", "parents", "run")

    def __init__(self, children: np.ndarray, starts: np.ndarray, parents: np.ndarray):
        sizes = np.diff(np.append(starts, len(children)))
        single = sizes == 1
        self.copy_children, self.copy_parents = children[starts[single]], parents[single]
        keep = np.repeat(~single, sizes)
        self.children, self.parents = children[keep], parents[~single]
        self.starts = np.concatenate([[0], np.cumsum(sizes[~single])[:-1]]).astype(np.int64) \
            if (~single).any() else np.zeros(0, np.int64)
        self.run = np.repeat(np.arange(len(self.parents)), sizes[~single])

    def apply(self, spheres: np.ndarray) -> None:
        """Update the parents' rows of ``spheres`` (S, 4) from their children's rows."""
        if len(self.copy_parents):
            spheres[self.copy_parents] = spheres[self.copy_children]
        if len(self.parents):
            kids = spheres[self.children]
            c, r = merge_spheres(kids[:, :3], kids[:, 3], self.starts, self.run)
            spheres[self.parents, :3], spheres[self.parents, 3] = c, r


def merge_spheres(centers: np.ndarray, radii: np.ndarray, starts: np.ndarray, run=None):
    """One sphere enclosing each contiguous run of spheres; runs begin at ``starts`` (G,).

    The centre is the middle of the run's bounding box and the radius the largest
    ``|c_i - C| + r_i``.  Empty members (radius < 0) are ignored; an all-empty run is empty.
    ``run`` (K,) -- the run of each member -- may be passed in when it is known.
    """
    c = np.asarray(centers, dtype=np.float64)
    r = np.asarray(radii, dtype=np.float64)
    if len(starts) == 0:
        return np.zeros((0, 3)), np.zeros(0)
    if run is None:
        run = np.repeat(np.arange(len(starts)), np.diff(np.append(starts, len(c))))
    empty = r < 0
    if empty.any():
        lo = np.where(empty[:, None], np.inf, c - r[:, None])
        hi = np.where(empty[:, None], -np.inf, c + r[:, None])
    else:
        lo, hi = c - r[:, None], c + r[:, None]
    box_lo = np.minimum.reduceat(lo, starts, axis=0)
    box_hi = np.maximum.reduceat(hi, starts, axis=0)
    ok = np.isfinite(box_lo[:, 0])  # an all-empty run has an inverted infinite box
    if not ok.all():
        box_lo[~ok], box_hi[~ok] = 0.0, 0.0
    mid = (box_lo + box_hi) * 0.5
    d = c - mid[run]
    reach = np.sqrt(np.einsum("ij,ij->i", d, d)) + r
    if empty.any():
        reach[empty] = -np.inf
        return mid, np.where(ok, np.maximum.reduceat(reach, starts), -1.0)
    return mid, np.maximum.reduceat(reach, starts)
