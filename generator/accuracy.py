"""How far each tessellated primitive is from the exact surface it approximates.

A tessellation is judged where it is worst: not at its vertices (which lie on the surface by
construction) but between them.  So positions are measured at triangle centroids and edge
midpoints (the chord error), normals at centroids (the barycentric interpolation a renderer does)
and at the vertices (which should be exact), and areas against the closed-form value.  These
numbers let tests assert convergence orders instead of eyeballed renders, and let the benchmark
show what each tessellation level buys.

Shapes (float64 throughout, no per-vertex Python loops):

    points : (N, 3); normals : (N, 3); part : (N,) int, which smooth piece of a surface
    mesh : engine.core.mesh.MeshData; areas : (F,); control : (P, 4, 4, 3) Bezier points

Axis conventions are the primitives' (see generator/primitives): sphere centred, cone base at
y = 0 and apex (0, h, 0), cylinder y in [0, h], torus in the XZ plane, plane and box centred.
Surfaces of revolution are measured in the (rho, y) half-plane, rho = hypot(x, z).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from engine.core.mesh import MeshData
from engine.io.patch_file import read_patch
from generator.registry import Primitive, default_registry

#: Vertices within this (times the model size) of a plane or the axis are on it.
ON_SURFACE = 1e-9
#: Degenerate patch samples are compared with the normal this far (in u, v) towards the patch
#: centre: the limit normal differs from it by O(step) radians (~6e-6 degrees).
LIMIT_STEP = 1e-7


# ---------------------------------------------------------------------------- mesh measurements

def triangle_areas(mesh: MeshData) -> np.ndarray:
    """Area of each triangle, from the edge cross product (exact for slivers): (F,)."""
    p = mesh.positions[mesh.indices]
    return 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)


def surface_area(mesh: MeshData) -> float:
    return float(triangle_areas(mesh).sum())


def sample_points(mesh: MeshData) -> tuple[np.ndarray, np.ndarray]:
    """Centroids (F, 3) and edge midpoints (3F, 3; shared edges appear twice)."""
    p = mesh.positions[mesh.indices]
    return p.mean(axis=1), (0.5 * (p + p[:, [1, 2, 0]])).reshape(-1, 3)


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between rows of ``a`` and ``b`` in degrees: (N,).  atan2 keeps tiny angles exact
    (arccos of a dot product bottoms out near 1e-6 degrees)."""
    cross = np.linalg.norm(np.cross(a, b), axis=1)
    return np.degrees(np.arctan2(cross, np.einsum("ij,ij->i", a, b)))


def _unit(v: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(v, axis=1, keepdims=True)
    return v / np.where(length > 0, length, 1.0)


def _max(values: np.ndarray) -> float:
    return float(values.max()) if values.size else 0.0


# ------------------------------------------------------------------ the (rho, y) half-plane

def _half_plane(p: np.ndarray) -> np.ndarray:
    return np.stack([np.hypot(p[:, 0], p[:, 2]), p[:, 1]], axis=1)


def _radial(p: np.ndarray) -> np.ndarray:
    """Unit horizontal direction (x, 0, z) / rho of each point; zero on the axis."""
    return _unit(p * [1.0, 0.0, 1.0])


def _polyline_distance(q: np.ndarray, corners) -> np.ndarray:
    """Distance from 2D points (N, 2) to the polyline through ``corners`` (the meridian of a
    surface of revolution, so this is the exact distance to that surface): (N,)."""
    best = np.full(len(q), np.inf)
    c = np.asarray(corners, dtype=np.float64)
    for a, b in zip(c[:-1], c[1:]):  # a handful of segments, each vectorised over the points
        ab = b - a
        t = np.clip((q - a) @ ab / (ab @ ab), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(q - (a + t[:, None] * ab), axis=1))
    return best


# --------------------------------------------------------------------- analytic references

@dataclass(frozen=True)
class Reference:
    """The exact surface of a primitive, as functions of its keyword arguments ``k``.

    area(k) -> float; distance(points, k) -> (N,); parts(mesh, k) -> (F,) piece of each
    triangle; normal(points, part, k) -> (N, 3) unit exact normal at the closest surface point.
    """

    area: Callable[[dict], float]
    distance: Callable[[np.ndarray, dict], np.ndarray]
    parts: Callable[[MeshData, dict], np.ndarray]
    normal: Callable[[np.ndarray, np.ndarray, dict], np.ndarray]


def sphere_area(radius): return 4 * math.pi * radius**2
def cone_area(radius, height): return math.pi * radius * (radius + math.hypot(radius, height))
def cylinder_area(radius, height): return 2 * math.pi * radius * (radius + height)
def torus_area(major_radius, minor_radius): return 4 * math.pi**2 * major_radius * minor_radius
def plane_area(length): return length**2
def box_area(length): return 6 * length**2


def _one_part(mesh, k):
    return np.zeros(mesh.triangle_count, dtype=np.int64)


def _flat_parts(mesh, k, scale, levels):
    """Piece of each triangle: ``1 + n`` when all its corners lie on the plane y = levels[n]
    (a cap), else 0 (the smooth side)."""
    y = mesh.positions[mesh.indices][:, :, 1]
    part = np.zeros(len(y), dtype=np.int64)
    for n, level in enumerate(levels):
        part[(np.abs(y - level) <= ON_SURFACE * scale).all(axis=1)] = 1 + n
    return part


def _cap_normals(side, part, caps):
    """``side`` where part == 0, else the cap normal +-Y given per cap in ``caps``."""
    out = side.copy()
    for n, sign in enumerate(caps):
        out[part == 1 + n] = (0.0, sign, 0.0)
    return out


def _torus_normal(p, part, k):
    d = _half_plane(p) - (k["major_radius"], 0.0)
    return _unit(d[:, :1] * _radial(p) + d[:, 1:] * [0.0, 1.0, 0.0])


def _cone_side_normal(p, k):
    r, h = k["radius"], k["height"]
    return _unit(h * _radial(p) + [0.0, r, 0.0])


def _box_distance(p, k):
    q = np.abs(p) - k["length"] / 2
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    return np.where(q.max(axis=1) > 0, outside, np.abs(q.max(axis=1)))


def _box_parts(mesh, k):
    """Face of each triangle: 2 * axis + (coordinate < 0), from the centroid (strictly inside a
    face, so its largest |coordinate| names the face)."""
    c = mesh.positions[mesh.indices].mean(axis=1)
    axis = np.abs(c).argmax(axis=1)
    return 2 * axis + (c[np.arange(len(c)), axis] < 0)


def _box_normal(p, part, k):
    out = np.zeros((len(part), 3))
    out[np.arange(len(part)), part // 2] = np.where(part % 2 == 1, -1.0, 1.0)
    return out


def _plane_distance(p, k):
    excess = np.maximum(np.abs(p[:, [0, 2]]) - k["length"] / 2, 0.0)
    return np.hypot(p[:, 1], np.hypot(excess[:, 0], excess[:, 1]))


def _axial_size(k): return max(k["radius"], k["height"])


REFERENCES: dict[str, Reference] = {
    "sphere": Reference(
        lambda k: sphere_area(k["radius"]),
        lambda p, k: np.abs(np.linalg.norm(p, axis=1) - k["radius"]),
        _one_part,
        lambda p, part, k: _unit(p)),
    "cone": Reference(
        lambda k: cone_area(k["radius"], k["height"]),
        lambda p, k: _polyline_distance(_half_plane(p), [(0, 0), (k["radius"], 0),
                                                         (0, k["height"])]),
        lambda m, k: _flat_parts(m, k, _axial_size(k), [0.0]),
        lambda p, part, k: _cap_normals(_cone_side_normal(p, k), part, [-1.0])),
    "cylinder": Reference(
        lambda k: cylinder_area(k["radius"], k["height"]),
        lambda p, k: _polyline_distance(_half_plane(p), [(0, 0), (k["radius"], 0),
                                                         (k["radius"], k["height"]),
                                                         (0, k["height"])]),
        lambda m, k: _flat_parts(m, k, _axial_size(k), [0.0, k["height"]]),
        lambda p, part, k: _cap_normals(_radial(p), part, [-1.0, 1.0])),
    "torus": Reference(
        lambda k: torus_area(k["major_radius"], k["minor_radius"]),
        lambda p, k: np.abs(np.linalg.norm(_half_plane(p) - (k["major_radius"], 0.0), axis=1)
                            - k["minor_radius"]),
        _one_part, _torus_normal),
    "plane": Reference(lambda k: plane_area(k["length"]), _plane_distance, _one_part,
                       lambda p, part, k: np.tile([0.0, 1.0, 0.0], (len(p), 1))),
    "box": Reference(lambda k: box_area(k["length"]), _box_distance, _box_parts, _box_normal),
}


def _vertex_parts(mesh: MeshData, face_part: np.ndarray):
    """Per vertex: the piece of (the last) triangle using it (-1 if unused), that triangle, and
    how many triangles use it.  The primitives never share a vertex between pieces."""
    n = mesh.vertex_count
    owner = np.full(n, -1)
    owner[mesh.indices.ravel()] = np.repeat(np.arange(mesh.triangle_count), 3)
    part = np.where(owner >= 0, face_part[owner], -1)
    return part, owner, np.bincount(mesh.indices.ravel(), minlength=n)


def analytic_errors(name: str, mesh: MeshData, params: dict) -> dict:
    """pos_err, normal_err_deg, vertex_normal_err_deg and area_rel_err of ``mesh`` against the
    exact surface REFERENCES[name] (all maxima; area signed: (mesh - exact) / exact).

    Normals are compared piece by piece (a cylinder's side, its caps), so creases count as no
    error; flat pieces give ~0.  Cone apex vertices have no exact normal: each is compared with
    the normal at the middle of its slice (the azimuth of its one triangle's centroid), and an
    apex vertex shared by several triangles is skipped.
    """
    ref = REFERENCES[name]
    centroids, midpoints = sample_points(mesh)
    pos_err = _max(ref.distance(np.concatenate([centroids, midpoints]), params))
    face_part = ref.parts(mesh, params)

    interpolated = mesh.normals[mesh.indices].mean(axis=1)  # barycentric at the centroid
    normal_err = _max(angle_deg(_unit(interpolated), ref.normal(centroids, face_part, params)))

    vpart, owner, uses = _vertex_parts(mesh, face_part)
    where = mesh.positions.copy()
    keep = vpart >= 0
    if name == "cone":
        size = _axial_size(params)
        apex = keep & (vpart == 0) & (_half_plane(where)[:, 0] <= ON_SURFACE * size)
        where[apex] = centroids[owner[apex]]
        keep &= ~(apex & (uses > 1))
    exact = ref.normal(where[keep], vpart[keep], params)
    vertex_err = _max(angle_deg(mesh.normals[keep], exact))

    area = ref.area(params)
    return {"pos_err": pos_err, "normal_err_deg": normal_err, "vertex_normal_err_deg": vertex_err,
            "area_rel_err": (surface_area(mesh) - area) / area}


# ------------------------------------------------------------- primitives without a closed form

def _face_units(mesh: MeshData) -> np.ndarray:
    p = mesh.positions[mesh.indices]
    return _unit(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]))


def flat_vertex_normal_error(mesh: MeshData, smooth: np.ndarray | None = None,
                             smooth_normal=None) -> float:
    """Max angle between each vertex normal and the geometric normal of a triangle using it
    (exact for flat pieces: ring, gear facets and caps).  Vertices of triangles flagged in
    ``smooth`` (F,) bool are compared with ``smooth_normal(points)`` instead."""
    face = _face_units(mesh)
    _, owner, _ = _vertex_parts(mesh, np.zeros(mesh.triangle_count, dtype=np.int64))
    used = owner >= 0
    exact = face[owner[used]]
    if smooth is not None:
        s = smooth[owner[used]]
        exact[s] = smooth_normal(mesh.positions[used][s])
    return _max(angle_deg(mesh.normals[used], exact))


def gear_vertex_normal_error(mesh: MeshData, params: dict) -> float:
    """Flat everywhere except the bore (triangles whose corners are all at rho = minor), whose
    exact normal points at the axis."""
    rho = _half_plane(mesh.positions)[mesh.indices][:, :, 0]
    bore = (np.abs(rho - params["minor"]) <= ON_SURFACE * params["major"]).all(axis=1)
    return flat_vertex_normal_error(mesh, bore, lambda p: -_radial(p))


# ------------------------------------------------------------------------------ Bezier patches

def _cubic(t):
    """Cubic Bernstein basis (n, 4), written out (independent of the primitive's power form)."""
    t = np.asarray(t, dtype=np.float64)[:, None]
    s = 1 - t
    return np.hstack([s**3, 3 * s * s * t, 3 * s * t * t, t**3])


def _quadratic(t):
    t = np.asarray(t, dtype=np.float64)[:, None]
    s = 1 - t
    return np.hstack([s * s, 2 * s * t, t * t])


def patch_points(control: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """P(u[i], v[j]) for every patch: (P, len(u), len(v), 3)."""
    return np.einsum("ia,jb,pabc->pijc", _cubic(u), _cubic(v), control)


def patch_normals(control: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Unnormalised P_v x P_u at (u[i], v[j]) from the derivative control nets 3 (C[a+1] - C[a]):
    (P, len(u), len(v), 3).  The primitive's orientation (generator/primitives/bezier.py)."""
    return _cross_partials(control, u, v, "ia,jb,pabc->pijc")


def _cross_partials(control, u, v, spec):
    """P_v x P_u with the basis rows of u and v contracted by the einsum ``spec``."""
    pu = np.einsum(spec, _quadratic(u), _cubic(v), 3 * np.diff(control, axis=1))
    pv = np.einsum(spec, _cubic(u), _quadratic(v), 3 * np.diff(control, axis=2))
    return np.cross(pv, pu)


def patch_midpoint_error(control: np.ndarray, tessellation: int,
                         positions: np.ndarray | None = None) -> float:
    """Max over all cells and patches of |P(u + h/2, v + h/2) - (P(i+1, j) + P(i, j+1)) / 2|.

    The cell's parameter midpoint lies on the diagonal each cell is split along (see
    generator.surface.grid_triangles), where the mesh is the average of its two ends; the gap is
    h^2/8 times a second derivative, so it falls as O(1/T^2).  ``positions`` (P (T+1)^2, 3), the
    generated mesh's, replace the evaluated grid so that the primitive's output is what is judged.
    """
    n = tessellation
    t = np.arange(n + 1) / n
    grid = patch_points(control, t, t) if positions is None else positions.reshape(
        len(control), n + 1, n + 1, 3)
    mid = (np.arange(n) + 0.5) / n
    chord = 0.5 * (grid[:, 1:, :-1] + grid[:, :-1, 1:])
    return float(np.linalg.norm(patch_points(control, mid, mid) - chord, axis=-1).max())


def patch_vertex_normal_error(control: np.ndarray, tessellation: int, normals: np.ndarray) -> float:
    """Max angle between the mesh normals (P (T+1)^2, 3) and unit P_v x P_u at each sample.

    Where P_v x P_u vanishes (collapsed edges, the teapot's lid and bottom centres) the exact
    normal is a limit; it is taken LIMIT_STEP along the ray towards the patch centre.
    """
    n = tessellation
    t = np.arange(n + 1) / n
    exact = patch_normals(control, t, t).reshape(len(control), -1, 3)
    size = np.ptp(control.reshape(len(control), -1, 3), axis=1).max(axis=1)
    length = np.linalg.norm(exact, axis=-1)
    bad_p, bad_k = np.nonzero(length <= 1e-8 * size[:, None] ** 2)
    if bad_p.size:
        i, j = np.divmod(bad_k, n + 1)
        u, v = t[i] + LIMIT_STEP * (0.5 - t[i]), t[j] + LIMIT_STEP * (0.5 - t[j])
        exact[bad_p, bad_k] = _cross_partials(control[bad_p], u, v, "na,nb,nabc->nc")
    return _max(angle_deg(normals, exact.reshape(-1, 3)))


# ------------------------------------------------------------------------------- the one entry

def timed(prim: Primitive, params: dict, budget_s: float = 0.3, runs: int = 5):
    """(mesh, best time in s): repeats up to ``runs`` times while the total stays under
    ``budget_s``, so small meshes are not timed by one noisy run and large ones run once."""
    best, total, count, mesh = math.inf, 0.0, 0, None
    while count == 0 or (count < runs and total + best < budget_s):
        start = time.perf_counter()
        mesh = prim.generate(**params)
        elapsed = time.perf_counter() - start
        best, total, count = min(best, elapsed), total + elapsed, count + 1
    return mesh, best


def measure(name: str | Primitive, **params) -> dict:
    """Generate one model and measure it.

    ``name`` is a registry name (or a Primitive, e.g. a plugin not installed); ``params`` its
    keyword arguments.  Returns time_s, vertices, triangles, pos_err, normal_err_deg,
    vertex_normal_err_deg, area_rel_err and unit_err (max | |n| - 1 |); a metric with no
    reference is None.  ``patch`` reports the midpoint error as pos_err.
    """
    prim = name if isinstance(name, Primitive) else default_registry().get(name)
    if prim.check is not None:
        prim.check(**params)
    mesh, seconds = timed(prim, params)
    out = {"primitive": prim.name, "time_s": seconds, "vertices": mesh.vertex_count,
           "triangles": mesh.triangle_count, "pos_err": None, "normal_err_deg": None,
           "vertex_normal_err_deg": None, "area_rel_err": None,
           "unit_err": float(np.abs(np.linalg.norm(mesh.normals, axis=1) - 1).max())}
    if prim.name in REFERENCES:
        out.update(analytic_errors(prim.name, mesh, params))
    elif prim.name == "patch":
        control, n = read_patch(params["patch_file"]).control, params["tessellation"]
        out["pos_err"] = patch_midpoint_error(control, n, mesh.positions)
        out["vertex_normal_err_deg"] = patch_vertex_normal_error(control, n, mesh.normals)
    elif prim.name == "ring":
        out["vertex_normal_err_deg"] = flat_vertex_normal_error(mesh)
    elif prim.name == "gear":
        out["vertex_normal_err_deg"] = gear_vertex_normal_error(mesh, params)
    return out
