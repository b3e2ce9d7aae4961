"""``patch FILE.patch TESSELLATION``: bicubic Bezier patches (the teapot) tessellated T x T.

Position (Bernstein form): P(u, v) = sum_a sum_b B_a(u) B_b(v) C[a, b], where C[a, b] is control
point ``idx[4a + b]`` -- v walks along each group of four indices, u across the groups, as in the
original.  Each patch is its own (T+1)^2 grid; u = i/T (rows), v = j/T.

Texcoords ("readable"): (1 - v, 1 - u) on every patch -- with the normal P_v x P_u that is the
orientation in which a texture reads unmirrored from outside, and the mapping the teacher's
screenshots show (docs/REFERENCES.md).  ``--uv original``: the original generator's (u, v), which
mirrors every patch.

Each cell is split along its diagonal from (u_i+1, v_j) to (u_i, v_j+1), as the original did.

Normal: the unit N = P_v x P_u (the original's orientation; the triangles wind to match).

Where that cross product vanishes -- an edge collapsed to a point (the teapot's lid and bottom
centres) or a corner with parallel derivatives -- the normal is the limit of N approaching from
inside the patch.  Along the ray (u, v) + s(du, dv) towards the patch centre, with A = P_u,
B = P_v and primes meaning d/ds (A' = du P_uu + dv P_uv, B' = du P_uv + dv P_vv, ...),

    N(s) = B x A  +  s (B' x A + B x A')  +  s^2 (B' x A' + (B'' x A + B x A'') / 2)  +  O(s^3)

so for s -> 0+ the direction of N is that of the first non-vanishing coefficient.  It is exact
(no small-offset evaluation) and needs derivatives up to third order, computed only at the few
degenerate samples.  A patch collapsed so far that all three terms vanish (a point or a line) gets
the mean normal of its regular samples, or +Y if it has none.
"""

from __future__ import annotations

import os

import numpy as np

from engine.core.errors import FormatError, SourcePos
from engine.core.mesh import MeshData
from generator.data import BUNDLED_PATCHES, find_patch
from generator.params import Int, Path
from generator.registry import primitive
from generator.surface import grid_triangles

# Power basis -> Bernstein: B(t) = [t^3, t^2, t, 1] @ BEZIER
BEZIER = np.array([[-1, 3, -3, 1], [3, -6, 3, 0], [-3, 3, 0, 0], [1, 0, 0, 0]], dtype=np.float64)

#: A normal coefficient counts as zero below this fraction of the patch size squared.
DEGENERATE = 1e-10
#: Samples per block of patches whose derivatives are held at once.
_BLOCK_SAMPLES = 1 << 16


def bernstein(t: np.ndarray, order: int = 0) -> np.ndarray:
    """The ``order``-th derivative (0..3) of the four cubic Bernstein polynomials: (n, 4)."""
    t = np.asarray(t, dtype=np.float64)
    one, zero = np.ones_like(t), np.zeros_like(t)
    powers = (  # derivatives of the power basis [t^3, t^2, t, 1]
        (t**3, t**2, t, one),
        (3 * t**2, 2 * t, one, zero),
        (6 * t, 2 * one, zero, zero),
        (6 * one, zero, zero, zero),
    )[order]
    return np.stack(powers, axis=1) @ BEZIER


def _derivative(control: np.ndarray, bu: np.ndarray, bv: np.ndarray) -> np.ndarray:
    """sum_ab bu[i, a] bv[j, b] C[p, a, b] for every patch p and sample (i, j): (P, nu, nv, 3)."""
    return np.einsum("jb,pibc->pijc", bv, np.einsum("ia,pabc->pibc", bu, control))


def _estimate(patch_file: str, tessellation: int):
    """Vertex and triangle counts from the patch count (the file's first line that is not
    blank or a comment, looked for in its first 64 KiB only: no parsing)."""
    patch_file = find_patch(patch_file)
    try:
        if not os.path.isfile(patch_file):
            return 0, 0  # the real read says what is wrong
        with open(patch_file, "rb") as handle:
            head = handle.read(1 << 16)
        first = next((line.strip() for line in head.split(b"\n")
                      if line.strip() and not line.lstrip().startswith(b"#")), b"0")
        patches = int(first)
    except (OSError, ValueError):
        return 0, 0  # the real read reports the problem with file:line
    return patches * (tessellation + 1) ** 2, patches * 2 * tessellation**2


def _unit(vectors: np.ndarray, size: np.ndarray):
    """Unit vectors where |v| > DEGENERATE * size^2 (size: the patch extent), and that mask."""
    length2 = np.einsum("ij,ij->i", vectors, vectors)
    ok = length2 > (DEGENERATE * size**2) ** 2
    unit = np.zeros_like(vectors)
    unit[ok] = vectors[ok] / np.sqrt(length2[ok])[:, None]
    return unit, ok


def _limit_normals(control, u, v, size):
    """Limit normals at degenerate samples; one row per sample, ``control`` (n, 4, 4, 3) its
    patch.  Returns (normals (n, 3), found (n,) bool)."""
    d = np.stack([0.5 - u, 0.5 - v], axis=1)
    d[~d.any(axis=1)] = (1.0, 0.0)
    du, dv = d[:, 0:1], d[:, 1:2]

    def partial(ku, kv):  # d^(ku+kv) P / du^ku dv^kv at each sample, on its own patch
        return np.einsum("na,nb,nabc->nc", bernstein(u, ku), bernstein(v, kv), control)

    pu, pv = partial(1, 0), partial(0, 1)
    puu, puv, pvv = partial(2, 0), partial(1, 1), partial(0, 2)
    a1, b1 = du * puu + dv * puv, du * puv + dv * pvv
    a2 = du * du * partial(3, 0) + 2 * du * dv * partial(2, 1) + dv * dv * partial(1, 2)
    b2 = du * du * partial(2, 1) + 2 * du * dv * partial(1, 2) + dv * dv * partial(0, 3)
    terms = (
        np.cross(pv, pu),
        np.cross(b1, pu) + np.cross(pv, a1),
        np.cross(b1, a1) + 0.5 * (np.cross(b2, pu) + np.cross(pv, a2)),
    )
    out = np.zeros_like(pu)
    found = np.zeros(len(u), dtype=bool)
    for term in terms:  # the first coefficient that does not vanish gives the direction
        unit, ok = _unit(term, size)
        take = ok & ~found
        out[take] = unit[take]
        found |= take
    return out, found


@primitive(
    "patch", "bicubic Bezier patches from a .patch file (e.g. the Utah teapot)",
    Path("patch-file", "the .patch file (patch count, 16 indices per patch, points), or "
                       "'teapot' for the bundled Newell teapot"),
    Int("tessellation", "divisions along u and v of every patch"),
    estimate=_estimate,
    original_uv=True,
)
def bezier_patches(patch_file: str, tessellation: int, uv: str = "readable") -> MeshData:
    patch_file = find_patch(patch_file)
    try:
        os.lstat(patch_file)
    except FileNotFoundError:  # not "Permission denied" or the like: the reader says those
        raise FormatError("cannot read patch file: no such file (bundled patch sets, found by "
                          f"name: {', '.join(sorted(BUNDLED_PATCHES))})",
                          SourcePos(patch_file)) from None
    except OSError:
        pass
    from engine.io.patch_file import read_patch  # the patch reader only when a patch is made

    patches = read_patch(patch_file)
    if patches.count == 0:
        raise FormatError("the file defines no patches", SourcePos(patch_file, 1))
    control = patches.control
    n = tessellation
    t = np.arange(n + 1) / n
    b0, b1 = bernstein(t, 0), bernstein(t, 1)
    per_patch = (n + 1) ** 2
    count = len(control)
    # every array written in place, a block of patches at a time: the generator's peak memory
    # stays near the mesh's own size (issue 16, part 5; the derivatives P_u, P_v and their
    # cross product exist for one block only)
    pos = np.empty((count * per_patch, 3))
    normals = np.empty((count * per_patch, 3))
    regular = np.empty(count * per_patch, bool)
    size = np.ptp(control.reshape(count, -1, 3), axis=1).max(axis=1)  # patch extents
    # Derivatives do not depend on where the patch is, but their rounding does: taken from
    # control points relative to the patch's first one, a collapsed edge's P_v is zero to within
    # the patch's size, not to within its distance from the origin (at 1e5 the lid's normals
    # were 100 degrees off).
    local = control - control[:, :1, :1]
    block = max(1, _BLOCK_SAMPLES // per_patch)
    for lo in range(0, count, block):
        hi = min(lo + block, count)
        rows = slice(lo * per_patch, hi * per_patch)
        pos[rows] = _derivative(control[lo:hi], b0, b0).reshape(-1, 3)
        pu = _derivative(local[lo:hi], b1, b0)
        pv = _derivative(local[lo:hi], b0, b1)
        normals[rows], regular[rows] = _unit(np.cross(pv, pu).reshape(-1, 3),
                                             np.repeat(size[lo:hi], per_patch))

    have = regular  # from here on: has its normal (regular, or given a limit below)
    bad = np.flatnonzero(~regular)
    if bad.size:
        patch, rest = np.divmod(bad, per_patch)
        i, j = np.divmod(rest, n + 1)
        limit, found = _limit_normals(local[patch], t[i], t[j], size[patch])
        normals[bad[found]] = limit[found]
        have[bad[found]] = True
    for k in np.unique(np.flatnonzero(~have) // per_patch):  # collapsed to a point or a line
        rows = slice(k * per_patch, (k + 1) * per_patch)
        mean, usable = _unit(normals[rows][have[rows]].sum(axis=0, keepdims=True), np.ones(1))
        normals[rows][~have[rows]] = mean[0] if usable[0] else (0.0, 1.0, 0.0)

    u, v = (x.ravel() for x in np.meshgrid(t, t, indexing="ij"))
    texcoords = np.empty((count * per_patch, 2))
    texcoords.reshape(count, per_patch, 2)[:] = (np.stack([u, v] if uv == "original"
                                                          else [1 - v, 1 - u], 1))
    # d/du x d/dv is -N: flip to face N = P_v x P_u.  Cells split from (i+1, j) to (i, j+1), as
    # the original generator and the teacher's teapot screenshots do.
    tris = grid_triangles(n, n, flip=True, anti=True)
    indices = np.empty((count * len(tris), 3), np.int64)
    np.add(tris[None], per_patch * np.arange(count)[:, None, None],
           out=indices.reshape(count, len(tris), 3))
    return MeshData(pos, indices, normals, texcoords)
