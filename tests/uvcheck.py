"""Texture-orientation checks shared by the layout tests (plain functions, not fixtures).

A triangle is wound counter-clockwise seen from the side its normals point to (the outside).  Its
texture reads unmirrored from there when its corners are counter-clockwise in (s, t) too, with
t = 1 the top of the image: the signed texture area is positive.
"""

from __future__ import annotations

import numpy as np

from engine.core.mesh import MeshData


def texture_areas(mesh: MeshData) -> np.ndarray:
    """Signed (s, t) area of every triangle: (F,)."""
    uv = mesh.texcoords[mesh.indices]
    a, b = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    return 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])


def geometric_areas(mesh: MeshData) -> np.ndarray:
    p = mesh.positions[mesh.indices]
    return 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)


def mirrored_count(mesh: MeshData, rel: float = 1e-9) -> tuple[int, int]:
    """(mirrored, counted): triangles whose texture reads mirrored from outside, among those with
    a non-zero area both in space and in texture space (poles and apexes collapse one of them)."""
    uv_area, area = texture_areas(mesh), geometric_areas(mesh)
    counted = (np.abs(uv_area) > rel * np.abs(uv_area).max()) & (area > rel * area.max())
    return int(np.count_nonzero(uv_area[counted] < 0)), int(np.count_nonzero(counted))


def texture_axes(mesh: MeshData) -> tuple[np.ndarray, np.ndarray]:
    """Per triangle, the unit directions in space along which s and t grow (dP/ds, dP/dt): (F, 3)
    each; rows of zeros where the texture triangle is degenerate."""
    p, uv = mesh.positions[mesh.indices], mesh.texcoords[mesh.indices]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    d1, d2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    det = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    ok = np.abs(det) > 1e-15
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)[:, None]
    dps = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * inv
    dpt = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * inv

    def unit(v):
        n = np.linalg.norm(v, axis=1, keepdims=True)
        return np.where(n > 0, v / np.where(n > 0, n, 1.0), 0.0)

    return unit(dps), unit(dpt)


def face_directions(mesh: MeshData) -> np.ndarray:
    """Per triangle, the mean of its corners' normals, unit: (F, 3)."""
    n = mesh.normals[mesh.indices].sum(axis=1)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
