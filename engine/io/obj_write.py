"""Writer of ``.3d`` model files: the original generator's Wavefront OBJ subset.

Layout (what the original engine and any OBJ reader accept)::

    # <comment, usually the generator command line>
    v x y z        one per vertex
    vt u v         one per vertex, when the mesh has texcoords
    vn x y z       one per vertex, when the mesh has normals
    f a/a/a b/b/b c/c/c   1-based; ``f a b c`` when there are neither texcoords nor normals,
                          ``f a/a`` or ``f a//a`` when only one of them exists

Numbers use ``%g`` with 6 significant digits by default, as the original did.  The file is
written atomically (see :mod:`engine.io.atomic`).
"""

from __future__ import annotations

import os

import numpy as np

from engine.core.mesh import MeshData
from engine.io import _text
from engine.io.atomic import atomic_output

DEFAULT_DIGITS = 6


def _iter_faces(indices: np.ndarray, n: int, uv: bool, normals: bool):
    """All ``f`` lines of ``indices`` (F, 3) over ``n`` vertices, as byte blocks, each built as
    one byte matrix (no per-face Python loop).

    Vertex i's token ``i/i/i`` is a row of a NUL-padded digit matrix; a block of faces gathers
    three token rows per line into a reused buffer, and the padding is squeezed out.
    """
    digits = _text.digit_matrix(np.arange(1, n + 1))
    parts = [digits]
    if uv:
        parts += [_text.column(b"/", n), digits]
    if normals:
        parts += [_text.column(b"/" if uv else b"//", n), digits]
    token = np.hstack(parts)  # (n, W)
    del parts, digits
    width = token.shape[1]
    count = len(indices)
    block = min(_text.ROWS_PER_BLOCK, count)
    rows = np.empty((block, 2 + 3 * (width + 1)), dtype=np.uint8)
    rows[:, :2] = np.frombuffer(b"f ", np.uint8)
    for corner in range(3):  # after each token: " ", or "\n" after the last
        rows[:, 2 + corner * (width + 1) + width] = ord("\n") if corner == 2 else ord(" ")
    mask = np.empty(rows.size, dtype=bool)
    for start in range(0, count, block):
        faces = indices[start:start + block]
        view = rows[: len(faces)]
        for corner in range(3):
            first = 2 + corner * (width + 1)
            np.take(token, faces[:, corner], axis=0, out=view[:, first:first + width])
        yield _text.compact(view, mask)


def iter_3d(mesh: MeshData, comment: str = "", digits: int = DEFAULT_DIGITS):
    """The text of a ``.3d`` file for ``mesh`` as a sequence of byte blocks (to stream)."""
    yield from stream_3d(mesh_sections(mesh), comment, digits)


def mesh_sections(mesh: MeshData) -> dict:
    """What ``stream_3d`` writes of ``mesh``: its arrays by section, and its vertex count."""
    return {"n": mesh.vertex_count, "v": mesh.positions, "vt": mesh.texcoords,
            "vn": mesh.normals, "f": mesh.indices}


def stream_3d(sections: dict, comment: str = "", digits: int = DEFAULT_DIGITS):
    """The text of a ``.3d`` file of ``sections`` (``mesh_sections``), taking each array out
    of the dict once it is written: a caller that holds no other reference to them (the
    generator, which made the mesh only to write it) frees the vertex arrays before the faces'
    text is made, which is when the writer's memory peaks (issue 16, part 5)."""
    uv, normals = sections["vt"] is not None, sections["vn"] is not None
    yield ("# " + " ".join(comment.split()) + "\n").encode("utf-8", "replace")
    for kind in ("v", "vt", "vn"):
        rows = sections.pop(kind)
        if rows is not None:
            yield from _text.iter_float_rows(kind, rows, digits)
        del rows
    indices = sections.pop("f")
    if len(indices):
        yield from _iter_faces(indices, sections["n"], uv, normals)


def encode_3d(mesh: MeshData, comment: str = "", digits: int = DEFAULT_DIGITS) -> bytes:
    """The whole text of a ``.3d`` file for ``mesh``, as bytes."""
    return b"".join(iter_3d(mesh, comment, digits))


def write_3d(path: str | os.PathLike, mesh: MeshData, comment: str = "",
             digits: int = DEFAULT_DIGITS) -> int:
    """Write ``mesh`` to ``path`` atomically; returns the number of bytes written.

    Raises:
        UsageError: the path cannot be written (see :func:`engine.io.atomic.atomic_output`).
    """
    written = 0
    with atomic_output(path) as out:
        for block in iter_3d(mesh, comment, digits):
            written += out.write(block)
    return written
