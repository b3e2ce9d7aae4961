"""The fast reader of ``.3d``/OBJ text: two compiled passes over the bytes (numba), for big models.

``engine.io.obj_read`` parses with Python's ``str.split`` and numpy conversions: exact, with
file:line errors, but about 12 s and 2.2 GB for a 95 MiB model.  Here the same statements are
scanned in two passes of a numba-compiled loop over the raw bytes -- count, then fill -- into
exactly sized arrays, with no Python object per line or token.  The result feeds the same
resolution and assembly as the slow path, so both give identical meshes.

The scanner accepts only what it can read exactly: ``v``/``vt``/``vn`` lines of plain decimal
numbers, ``f`` lines of ``v``, ``v/t``, ``v//n`` or ``v/t/n`` corners (negative indices too),
comments, blank lines, ``o g s usemtl mtllib``.  Anything else -- an unsupported statement, a
malformed number, a wrong count, ``nan`` -- makes :func:`scan` return None, and the slow path
reads the file again to name the line and what was wrong (or to warn).

Numbers: a mantissa m of up to 19 digits and a decimal exponent e give m * 10^e with a single
rounding when m < 2^53 and |e| <= 22 (both factors exact), which is Python's ``float()``; other
tokens (17-digit reprs, large exponents) are marked and re-read with ``float()`` afterwards, so
every value is the correctly rounded one.

numba is the optional ``[fast]`` extra; without it :func:`available` is False and models are read
by the slow path (the same result, slower).  Compiled code is cached on disk (``cache=True``), so
only the first run on a machine pays the compile.
"""

from __future__ import annotations

import numpy as np

#: Smaller files are read by the slow path: fast enough there (about 0.1 s a MiB), and they
#: need not import numba and its compiled code (a few tenths of a second).
MIN_BYTES = 2 * 2**20
#: Components kept of a ``v``, ``vt``, ``vn`` line (the kernels' order).
_KEEP = (3, 2, 3)
_F = 3


def available() -> bool:
    """Whether numba (the ``[fast]`` extra) is installed."""
    from engine.core.compiled import available as numba_installed

    return numba_installed()


#: Bytes per chunk parsed by one thread at least (smaller files are one chunk).
CHUNK_BYTES = 4 * 2**20


def _chunks(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """(starts, stops) of about one chunk per thread, each whole lines."""
    import numba

    count = max(1, min(numba.get_num_threads(), len(data) // CHUNK_BYTES))
    bounds = [0]
    for c in range(1, count):
        cut = data.find(b"\n", len(data) * c // count)
        if cut < 0 or cut + 1 <= bounds[-1] or cut + 1 >= len(data):
            break
        bounds.append(cut + 1)
    bounds.append(len(data))
    return (np.array(bounds[:-1], dtype=np.int64), np.array(bounds[1:], dtype=np.int64))


def _say_if_compiling() -> None:
    """One line on the engine's log when numba has no cached code for the scanner yet: the
    first big model on a machine waits for a compile (about half a minute), once."""
    global _CHECKED
    if _CHECKED:
        return
    _CHECKED = True
    from pathlib import Path

    cache = Path(__file__).with_name("__pycache__")
    if not any(cache.glob("obj_kernels.*.nbi")):
        import logging

        logging.getLogger("engine.io").info(
            "compiling the fast model reader (once per machine; numba caches it)")


_CHECKED = False


def scan(data: bytes, min_bytes: int | None = None):
    """The statements of ``data``: (arrays {"v", "vt", "vn"}, lines {kind: (n,) 1-based line
    numbers, "f" too}, refs (corners, 3), corner counts per face, resolved), or None when the
    slow path must read it (something the scanner does not accept).  ``resolved``: refs are
    0-based with -1 absent; else they are the raw 1-based references, 0 absent, some negative."""
    if len(data) < (MIN_BYTES if min_bytes is None else min_bytes) or not available():
        return None
    _say_if_compiling()
    from engine.core.compiled import import_kernels

    kernels = import_kernels("engine.io.obj_kernels")
    if kernels is None:
        return None
    count_pass, fill_pass, tables = kernels.count_pass, kernels.fill_pass, kernels.tables

    if not data.endswith(b"\n"):  # the kernels' sentinel
        data += b"\n"
    raw = np.frombuffer(data, dtype=np.uint8)
    starts, stops = _chunks(data)
    corners = False  # room for triangles first; polygons: count the corners and fill again
    counts, status = np.zeros((len(starts), 6), np.int64), np.zeros(len(starts), np.int64)
    while True:
        count_pass(raw, starts, stops, corners, counts, status)
        totals = counts.sum(axis=0)
        if (status < 0).any() or totals[_F] == 0:
            return None
        numbers = counts[:, :3].sum(axis=1) * 7  # at most 7 numbers a line
        # numbers re-read by float() (not exact in one rounding): rare, else a second fill
        for room in (16 + int(numbers.max()) // 64, 16 + int(numbers.max())):
            out = tables(counts, room)
            fill_pass(raw, starts, stops, counts, *out)
            floats, lines, refs, per_face, redo, status, layouts, used, resolved = out
            if not (status == -2).any():
                break
        if (status == 1).any() and not corners:
            corners = True
            continue
        break
    forms = set(layouts[layouts >= 0].tolist())
    if (status < 0).any() or len(forms) > 1:  # mixed corner forms across chunks: slow path
        return None
    for chunk, n in enumerate(used.tolist()):
        for slot, start, stop in redo[chunk, :n, 1:].tolist():
            value = float(data[start:stop])
            if not np.isfinite(value):
                return None
            if slot >= 0:  # -1: a component not kept (w, colours)
                floats[slot] = value
    counts = totals
    float_at = np.cumsum([0] + [counts[k] * _KEEP[k] for k in range(3)])
    line_at = np.cumsum([0, *counts[:4]])
    arrays = {kw: floats[float_at[k]:float_at[k + 1]].reshape(-1, _KEEP[k])
              for k, kw in enumerate(("v", "vt", "vn"))}
    if not np.isfinite(floats).all():
        return None
    kinds = {kw: lines[line_at[k]:line_at[k + 1]] for k, kw in enumerate(("v", "vt", "vn", "f"))}
    if resolved[0] < 0:  # a reference out of range: the slow path names it
        return None
    return arrays, kinds, refs, per_face, bool(resolved[0])
