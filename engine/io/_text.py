"""Vectorised text formatting for large numeric tables (model files with millions of numbers).

Python-level loops cost ~0.2 µs per number; these helpers build whole blocks in a few numpy or
C-level string operations instead (see benchmarks/bench_generator.py for the figures).
"""

from __future__ import annotations

import numpy as np

from engine.core.tolerances import EPS_SNAP

_POW10 = 10 ** np.arange(19, dtype=np.int64)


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


def compact(matrix: np.ndarray) -> bytes:
    """Row-major bytes of a uint8 matrix with every NUL padding byte removed."""
    flat = matrix.ravel()
    return flat[flat != 0].tobytes()


def column(byte: bytes, rows: int) -> np.ndarray:
    """A (rows, len(byte)) uint8 block repeating a literal (a prefix or separator)."""
    return np.broadcast_to(np.frombuffer(byte, dtype=np.uint8), (rows, len(byte)))


def format_float_rows(prefix: str, values: np.ndarray, digits: int) -> bytes:
    """Lines ``prefix x y z`` with ``%.{digits}g`` numbers, one per row of ``values``.

    Values within ``EPS_SNAP`` (relative to the table's largest magnitude) of zero are written as
    ``0``, and negative zero as ``0``, so exact analytic zeros look exact in the file.
    """
    v = np.asarray(values, dtype=np.float64)
    if v.size == 0:
        return b""
    scale = float(np.abs(v).max())
    v = np.where(np.abs(v) <= EPS_SNAP * max(scale, 1.0), 0.0, v) + 0.0
    line = prefix + (f" %.{digits}g" * v.shape[1]) + "\n"
    # One C-level %-format over the whole block: ~5x faster than np.savetxt's per-row loop.
    return ((line * len(v)) % tuple(v.ravel().tolist())).encode("ascii")
