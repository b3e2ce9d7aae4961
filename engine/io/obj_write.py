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
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from engine.core.mesh import MeshData
from engine.io import _text
from engine.io.atomic import atomic_output

DEFAULT_DIGITS = 6


def _face_block(mesh: MeshData) -> bytes:
    """All ``f`` lines, built as one byte matrix (no per-face Python loop)."""
    n = mesh.vertex_count
    digits = _text.digit_matrix(np.arange(1, n + 1))
    parts = [digits]
    if mesh.texcoords is not None:
        parts += [_text.column(b"/", n), digits]
    if mesh.normals is not None:
        parts += [_text.column(b"/" if mesh.texcoords is not None else b"//", n), digits]
    token = np.hstack(parts)  # (n, W): "i/i/i" for vertex i, NUL-padded
    width = token.shape[1]
    rows = np.empty((mesh.triangle_count, 2 + 3 * (width + 1)), dtype=np.uint8)
    rows[:, :2] = np.frombuffer(b"f ", np.uint8)
    for corner in range(3):  # token, then " " (or "\n" after the last corner)
        start = 2 + corner * (width + 1)
        np.take(token, mesh.indices[:, corner], axis=0, out=rows[:, start:start + width])
        rows[:, start + width] = ord("\n") if corner == 2 else ord(" ")
    return _text.compact(rows)


def iter_3d(mesh: MeshData, comment: str = "", digits: int = DEFAULT_DIGITS):
    """The text of a ``.3d`` file for ``mesh``, as a sequence of byte blocks.

    The face block (numpy, which releases the GIL) is built on a second thread while this one
    formats the numbers (Python's C-level %-format, which holds it): on two cores the two overlap.
    """
    faces = None
    pool = None
    if mesh.triangle_count:
        pool = ThreadPoolExecutor(max_workers=1)
        faces = pool.submit(_face_block, mesh)
    try:
        yield ("# " + " ".join(comment.split()) + "\n").encode("utf-8", "replace")
        yield _text.format_float_rows("v", mesh.positions, digits)
        if mesh.texcoords is not None:
            yield _text.format_float_rows("vt", mesh.texcoords, digits)
        if mesh.normals is not None:
            yield _text.format_float_rows("vn", mesh.normals, digits)
        if faces is not None:
            yield faces.result()
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)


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
