"""Indexed triangle meshes as plain numpy arrays.

Canonical arrays (one row per vertex; a vertex is one distinct position/texcoord/normal triple):

    positions : (N, 3) float64
    normals   : (N, 3) float64, unit length, or None when a file carries none
    texcoords : (N, 2) float64, or None
    indices   : (F, 3) int64, counter-clockwise seen from the front side

float64 on the CPU; conversion to float32 happens only when a backend fills GPU or raster buffers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _rows(name: str, array, width: int, dtype) -> np.ndarray:
    out = np.ascontiguousarray(array, dtype=dtype)
    if out.ndim != 2 or out.shape[1] != width:
        raise ValueError(f"{name} must have shape (N, {width}), got {out.shape}")
    return out


@dataclass(slots=True, eq=False)
class MeshData:
    """An indexed triangle mesh; the constructor coerces dtypes and checks shapes and ranges.

    Raises:
        ValueError: wrong shapes, attribute arrays of different lengths, indices out of range or
            non-finite values.  These are programming errors, not user errors.
    """

    positions: np.ndarray
    indices: np.ndarray
    normals: np.ndarray | None = None
    texcoords: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.positions = _rows("positions", self.positions, 3, np.float64)
        self.indices = _rows("indices", np.asarray(self.indices).reshape(-1, 3), 3, np.int64)
        n = len(self.positions)
        if self.normals is not None:
            self.normals = _rows("normals", self.normals, 3, np.float64)
        if self.texcoords is not None:
            self.texcoords = _rows("texcoords", self.texcoords, 2, np.float64)
        for name in ("normals", "texcoords"):
            arr = getattr(self, name)
            if arr is not None and len(arr) != n:
                raise ValueError(f"{name} has {len(arr)} rows for {n} positions")
        for name in ("positions", "normals", "texcoords"):
            arr = getattr(self, name)
            if arr is not None and not np.isfinite(arr).all():
                raise ValueError(f"{name} contains NaN or infinity")
        if self.indices.size and (self.indices.min() < 0 or self.indices.max() >= n):
            raise ValueError(f"indices out of range 0..{n - 1}")

    @property
    def vertex_count(self) -> int:
        return len(self.positions)

    @property
    def triangle_count(self) -> int:
        return len(self.indices)

    @staticmethod
    def concatenate(parts: list[MeshData]) -> MeshData:
        """Join meshes into one, offsetting indices; attributes must be present in all or none."""
        offsets = np.cumsum([0] + [p.vertex_count for p in parts[:-1]])

        def joined(name):
            arrays = [getattr(p, name) for p in parts]
            if any(a is None for a in arrays):
                return None
            return np.concatenate(arrays)

        return MeshData(
            positions=np.concatenate([p.positions for p in parts]),
            indices=np.concatenate([p.indices + o for p, o in zip(parts, offsets)]),
            normals=joined("normals"),
            texcoords=joined("texcoords"),
        )


def is_two_sided(mesh: MeshData) -> bool:
    """Whether the mesh is both layers of a two-sided surface: every (non-degenerate) triangle
    has a twin over the same positions with the opposite winding, as the generator writes the
    Möbius strip, the Klein bottle and the ring (and as modellers write leaves and sheets).

    Such a mesh must be drawn with back faces culled even when culling is off: each layer
    faces its own side, and drawing both at the same depth z-fights into stripes."""
    if mesh.triangle_count == 0 or mesh.triangle_count % 2:
        return False
    tri = position_ids(mesh.positions)[mesh.indices]
    for probe in (0, len(tri) // 2):  # most meshes fail here, before any filtering or sorting
        a, b, c = tri[probe]  # its twin runs (a, c, b), starting at any corner
        if a == b or b == c or a == c:
            continue
        twin = ((tri[:, 0] == a) & (tri[:, 1] == c) & (tri[:, 2] == b)) | \
               ((tri[:, 0] == c) & (tri[:, 1] == b) & (tri[:, 2] == a)) | \
               ((tri[:, 0] == b) & (tri[:, 1] == a) & (tri[:, 2] == c))
        if not twin.any():
            return False
    tri = tri[(tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])]
    if len(tri) == 0 or len(tri) % 2:
        return False

    def canonical(t):  # the same triangle, whichever corner it starts at
        turn = np.argmin(t, axis=1)
        rows = np.arange(len(t))[:, None]
        return t[rows, (turn[:, None] + np.arange(3)) % 3]

    ahead = canonical(tri)
    if tri.max() < 2**21:  # one int64 key per triangle: a plain sort instead of a lexsort
        pack = lambda k: (k[:, 0] << 42) | (k[:, 1] << 21) | k[:, 2]  # noqa: E731
        return bool(np.array_equal(np.sort(pack(ahead)), np.sort(pack(canonical(tri[:, ::-1])))))
    behind = canonical(tri[:, ::-1])
    order = lambda k: k[np.lexsort(k.T[::-1])]  # noqa: E731
    return bool(np.array_equal(order(ahead), order(behind)))


#: A fixed direction with unrelated components: equal positions have equal keys along it.
_KEY_DIRECTION = np.array([0.5772156649015329, 0.6931471805599453, 0.3010299956639812])


def position_ids(positions: np.ndarray) -> np.ndarray:
    """An id per row of ``positions`` (N, 3), equal exactly for equal positions (-0 = 0).

    Sorting one float key per row (its dot product with a fixed direction) is many times faster
    than ``np.unique(axis=0)``; rows whose keys collide without being equal (possible, never
    seen) are found by comparing each row with its key's representative, and then the exact
    row-wise unique decides."""
    p = np.asarray(positions, dtype=np.float64).reshape(-1, 3) + 0.0  # -0 -> 0
    with np.errstate(invalid="ignore", over="ignore"):
        key = p @ _KEY_DIRECTION
    if np.isfinite(key).all():
        _, first, ids = np.unique(key, return_index=True, return_inverse=True)
        if np.array_equal(p[first[ids]], p):
            return ids.reshape(-1)
    return np.unique(p, axis=0, return_inverse=True)[1].reshape(-1)


def draw_order(mesh: MeshData) -> tuple[np.ndarray, np.ndarray] | None:
    """(vertex order (V,), triangles (T, 3) in the new vertex numbering), or None where the
    mesh's own order is already local: the same surface with its triangles and its vertices
    in Z-order.  A GPU shades each vertex once per stay in its post-transform cache, so a
    file's triangles in scanner order (the Stanford bunny's: every corner a miss, 1.96
    shadings per triangle in a 256-entry cache) cost about three times the vertex work of this
    order (0.59); the gl backend's bunny frame 23.5 -> 13 ms on llvmpipe.  Meshes made in
    strips (every generated primitive: consecutive triangles share corners) keep their order:
    sorting a million triangles costs about 0.3 s of the first frame.  Triangles keep their
    corners' turn, so their facing."""
    from engine.core.zorder import spatial_order

    indices = mesh.indices
    if len(indices) < 2 or np.median(np.abs(np.diff(indices[:, 0]))) <= LOCAL_INDEX_STEP:
        return None
    p = mesh.positions
    centroids = p[indices[:, 0]] + p[indices[:, 1]] + p[indices[:, 2]]  # 3x: same Z-order
    order = spatial_order(p)
    number = np.empty(len(order), np.int64)
    number[order] = np.arange(len(order))
    return order, number[indices[spatial_order(centroids)]]


#: the median step between consecutive triangles' first corners at or under which a mesh's
#: own order is kept (a strip's: 0-2; a scanner's random order: a third of its vertices)
LOCAL_INDEX_STEP = 64
