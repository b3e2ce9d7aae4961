"""Geometric checks shared by the primitive tests (plain functions, not fixtures)."""

from __future__ import annotations

import numpy as np

from engine.core.mesh import MeshData


def face_normals(mesh: MeshData) -> np.ndarray:
    """Unnormalised geometric normals (p1 - p0) x (p2 - p0): (F, 3)."""
    p = mesh.positions[mesh.indices]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


def signed_volume(mesh: MeshData) -> float:
    """Volume enclosed by a closed mesh; positive when every face winds outwards."""
    p = mesh.positions[mesh.indices]
    return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6)


def winding_agrees(mesh: MeshData, min_area: float = 1e-12) -> np.ndarray:
    """Per non-degenerate face: do its corners' normals point to the side it winds towards?"""
    fn = face_normals(mesh)
    area = np.linalg.norm(fn, axis=1)
    keep = area > min_area
    corner_normals = mesh.normals[mesh.indices].sum(axis=1)
    return np.einsum("ij,ij->i", fn[keep], corner_normals[keep]) > 0


def degenerate_count(mesh: MeshData, min_area: float = 1e-14) -> int:
    return int((np.linalg.norm(face_normals(mesh), axis=1) <= min_area).sum())
