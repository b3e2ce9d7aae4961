"""Vectorised text formatting for large numeric tables (model files with millions of numbers).

Python-level loops cost ~0.2 µs per number; these helpers build whole blocks in a few numpy or
C-level string operations instead (see benchmarks/bench_generator.py for the figures).
"""

from __future__ import annotations

import numpy as np

from engine.core.tolerances import EPS_SNAP

_POW10 = 10 ** np.arange(19, dtype=np.int64)
#: Rows formatted per block: about 1 MB of text, small enough to stay in cache.
ROWS_PER_BLOCK = 16384


def digit_matrix(values: np.ndarray) -> np.ndarray:
    """Decimal digits of non-negative integers, right-aligned, left padding as NUL bytes.

    Parameters:
        values : (N,) int64, >= 0
    Returns:
        (N, D) uint8 ASCII digits; D is the width of the largest value.  Callers compact the
        padding away with :func:`compact`.
    """
    v = np.asarray(values, dtype=np.int64)
    top = int(v.max()) if v.size else 0
    width = max(1, len(str(top)))
    out = np.empty((len(v), width), dtype=np.uint8)
    for d in range(width):  # column d holds the digit of weight 10**(width-1-d)
        w = _POW10[width - 1 - d]
        digit = (v // w) % 10
        out[:, d] = np.where(v >= w, 48 + digit, 0)
    out[:, -1] = 48 + v % 10  # "0" keeps its one digit
    return out


def compact(matrix: np.ndarray, mask: np.ndarray | None = None) -> bytes:
    """Row-major bytes of a uint8 matrix with every NUL padding byte removed.

    ``mask`` is an optional bool buffer of ``matrix.size`` elements to reuse."""
    flat = matrix.ravel()
    keep = np.not_equal(flat, 0, out=None if mask is None else mask[: flat.size])
    return flat[keep].tobytes()


def column(byte: bytes, rows: int) -> np.ndarray:
    """A (rows, len(byte)) uint8 block repeating a literal (a prefix or separator)."""
    return np.broadcast_to(np.frombuffer(byte, dtype=np.uint8), (rows, len(byte)))


def iter_float_rows(prefix: str, values: np.ndarray, digits: int):
    """Lines ``prefix x y z`` with ``%.{digits}g`` numbers, one per row, as byte blocks.

    Values within ``EPS_SNAP`` (relative to the table's largest magnitude) of zero are written as
    ``0``, and negative zero as ``0``, so exact analytic zeros look exact in the file.
    """
    v = np.asarray(values, dtype=np.float64)
    if v.size == 0:
        return
    scale = float(np.abs(v).max())
    v = np.where(np.abs(v) <= EPS_SNAP * max(scale, 1.0), 0.0, v) + 0.0
    line = prefix + (f" %.{digits}g" * v.shape[1]) + "\n"
    # One C-level %-format per block of rows: ~5x faster than np.savetxt's per-row loop, and
    # blocks (streamed to the file) keep the memory touched small -- on this project's VMs
    # first-touching fresh memory costs ~3 ms per MB.
    for start in range(0, len(v), ROWS_PER_BLOCK):
        block = v[start:start + ROWS_PER_BLOCK]
        yield ((line * len(block)) % tuple(block.ravel().tolist())).encode("ascii")
