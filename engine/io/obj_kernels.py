"""The compiled passes of :mod:`engine.io.obj_scan` (numba, cached on disk).

Imported only when a big model is read and numba (the ``[fast]`` extra) is installed.  Module
level, so that ``cache=True`` keeps the machine code between runs.  Both passes walk the bytes
once; the buffer must end with a newline (a sentinel: no bounds test per byte).

Status codes: 0 fine; -1 something only the slow path can judge (it reads the file again and
names the line).

The passes return nothing but numbers: their tables are allocated by the caller and passed in.
Returning an array makes numba run a little Python on the way out (to rebuild its dtype), and a
Ctrl-C that arrived meanwhile -- on any thread, e.g. a BLAS worker's -- is raised inside it,
which numba does not expect: a SystemError or a crash instead of a KeyboardInterrupt.
"""

import numpy as np
from numba import njit, prange

#: 10^0 .. 10^22, every one exact in float64.
POWERS = np.array([10.0 ** k for k in range(23)])
#: Line kinds; SKIP: comments and the statements that carry nothing drawn (o g s usemtl
#: mtllib); UNKNOWN: anything else.
V, VT, VN, F, SKIP, UNKNOWN = 0, 1, 2, 3, 4, 5
#: Components kept per kind (v, vt, vn).
KEEP = (3, 2, 3)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _blank(c):
    """Space, tab, CR, vertical tab, form feed: whitespace within a line."""
    return c == 32 or c == 9 or c == 13 or c == 11 or c == 12


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _kind(data, i):
    """(kind, index after the keyword) of the statement starting at data[i] (not blank)."""
    c0, c1 = data[i], data[i + 1]
    if c0 == 35:  # '#'
        return SKIP, i
    if c0 == 118:  # 'v'
        if _blank(c1):
            return V, i + 1
        c2 = data[i + 2] if c1 != 10 else 10
        if c1 == 116 and _blank(c2):
            return VT, i + 2
        if c1 == 110 and _blank(c2):
            return VN, i + 2
        return UNKNOWN, i
    if c0 == 102 and _blank(c1):  # 'f'
        return F, i + 1
    if (c0 == 111 or c0 == 103 or c0 == 115) and (_blank(c1) or c1 == 10):  # o g s
        return SKIP, i
    if c0 == 117 or c0 == 109:  # usemtl, mtllib: the whole word, then a blank or the end
        word = (117, 115, 101, 109, 116, 108) if c0 == 117 else (109, 116, 108, 108, 105, 98)
        for k in range(6):
            if data[i + k] != word[k]:
                return UNKNOWN, i
        if _blank(data[i + 6]) or data[i + 6] == 10:
            return SKIP, i
    return UNKNOWN, i


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _count(data, i, stop, out, corners):
    """Statements of data[i:stop] (whole lines) into out: v vt vn f lines, face corners
    (counted with ``corners``, else 3 a face: triangles), lines; returns the status."""
    while i < stop:
        out[5] += 1
        while _blank(data[i]):
            i += 1
        if data[i] != 10:
            kind, k = _kind(data, i)
            if kind == UNKNOWN:
                return -1
            if kind < SKIP:
                out[kind] += 1
            if kind == F and not corners:
                out[4] += 3
                k = i
                while data[k] != 10:
                    k += 1
            elif kind == F:
                inside = False
                while data[k] != 10:
                    if _blank(data[k]):
                        inside = False
                    elif not inside:
                        inside = True
                        out[4] += 1
                    k += 1
            else:
                k = i
                while data[k] != 10:
                    k += 1
            i = k
        i += 1
    return 0


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def count_pass(data, starts, stops, corners, counts, status):
    """Per chunk (starts/stops: whole lines) into counts (C, 6): v vt vn f lines, face corners
    (with ``corners``; else 3 a face, which :func:`fill_pass` checks), lines; status (C,)."""
    for c in prange(len(starts)):
        counts[c, :] = 0
        status[c] = _count(data, starts[c], stops[c], counts[c], corners)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _digits(data, k, value, count):
    """The decimal digits at data[k] appended to ``value``: (index after them, value, count
    plus the digits read)."""
    while 48 <= data[k] <= 57:
        value = value * 10 + (data[k] - 48)
        count += 1
        k += 1
    return k, value, count


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _number(data, k, out, slot, redo, nredo):
    """The decimal number at data[k] into out[slot]: (index after it, nredo), or (-1, nredo).
    Not exact in one rounding (see obj_scan): 0 there and (slot, start, stop) in redo."""
    start = k
    negative = data[k] == 45
    if negative or data[k] == 43:
        k += 1
    k, mantissa, digits = _digits(data, k, 0, 0)
    exponent = 0
    if data[k] == 46:  # '.'
        whole = digits
        k, mantissa, digits = _digits(data, k + 1, mantissa, digits)
        exponent = whole - digits
    if digits == 0:
        return -1, nredo
    if data[k] == 101 or data[k] == 69:  # 'e', 'E'
        k += 1
        sign = 1
        if data[k] == 45 or data[k] == 43:
            sign = -1 if data[k] == 45 else 1
            k += 1
        if not 48 <= data[k] <= 57:
            return -1, nredo
        e = 0
        while 48 <= data[k] <= 57:
            if e < 100000:
                e = e * 10 + (data[k] - 48)
            k += 1
        exponent += sign * e
    if not (_blank(data[k]) or data[k] == 10):
        return -1, nredo
    # 18 digits cannot overflow int64; below 2^53 the mantissa is exact, and so is 10^|e|
    if digits <= 18 and mantissa < 9007199254740992 and -22 <= exponent <= 22:
        value = float(mantissa)
        if exponent > 0:
            value *= POWERS[exponent]
        elif exponent < 0:
            value /= POWERS[-exponent]
        out[slot] = -value if negative else value
    else:
        if nredo >= len(redo):  # no room left: fill_pass is run again with more
            return -2, nredo
        redo[nredo, 1], redo[nredo, 2], redo[nredo, 3] = slot, start, k
        nredo += 1
        out[slot] = 0.0
    return k, nredo


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _fill(data, i, size, line, float_at, row, line_at, corner, room, face_at, floats, lines,
          refs, per_face, redo):
    """The statements of data[i:size] (whole lines; the first is line ``line + 1``) into the
    tables at their offsets: ``float_at[kind] + row[kind] * keep`` (v vt vn), ``line_at[kind] +
    row[kind]``, ``corner`` (refs, ``room`` corners there), ``face_at + row[F]`` (per_face).
    Returns (status: 0, -1, or 1 when the corners do not fit -- polygons; the corners' form,
    -1: no face; tokens put in redo)."""
    last = corner + room
    nredo = 0
    scratch = np.zeros(8)
    layout = -1  # the corners' form, one for the whole file (else the slow path)
    while i < size:
        line += 1
        while _blank(data[i]):
            i += 1
        if data[i] == 10:
            i += 1
            continue
        kind, k = _kind(data, i)
        if kind == SKIP:
            while data[k] != 10:
                k += 1
            i = k + 1
            continue
        lines[line_at[kind] + row[kind]] = line
        if kind < F:
            got = 0
            line_redo = nredo
            while True:
                while _blank(data[k]):
                    k += 1
                if data[k] == 10:
                    break
                if got == 7:
                    return -1, layout, 0
                k, nredo = _number(data, k, scratch, got, redo, nredo)
                if k < 0:
                    return k, layout, 0  # -1 malformed, -2 no room to re-read it
                got += 1
            if kind == V:
                ok = got == 3 or got == 4 or got == 6 or got == 7
            elif kind == VT:
                ok = 1 <= got <= 3
            else:
                ok = got == 3
            if not ok:
                return -1, layout, 0
            keep = 2 if kind == VT else 3
            base = float_at[kind] + row[kind] * keep
            for c in range(keep):
                floats[base + c] = scratch[c] if c < got else 0.0
            for r in range(line_redo, nredo):  # tokens re-read later: where each goes
                slot = redo[r, 1]
                redo[r, 1] = base + slot if slot < keep else -1
        else:
            first = corner
            while True:
                while _blank(data[k]):
                    k += 1
                if data[k] == 10:
                    break
                fields = 0
                form = 0
                if corner == last:
                    return 1, layout, 0
                while True:  # one corner: fields separated by '/'
                    negative = data[k] == 45
                    if negative:
                        k += 1
                    k, value, digits = _digits(data, k, 0, 0)
                    if digits > 18:
                        return -1, layout, 0
                    if digits == 0:  # only the middle field may be empty (v//n)
                        if negative or fields != 1 or data[k] != 47:
                            return -1, layout, 0
                        form += 4
                    elif value == 0:
                        return -1, layout, 0
                    else:
                        refs[corner, fields] = -value if negative else value
                    fields += 1
                    if data[k] == 47:
                        if fields == 3:
                            return -1, layout, 0
                        k += 1
                        form += 1
                        continue
                    break
                if not (_blank(data[k]) or data[k] == 10):
                    return -1, layout, 0
                if layout < 0:
                    layout = form
                elif form != layout:
                    return -1, layout, 0
                corner += 1
            if corner - first < 3:
                return -1, layout, 0
            per_face[face_at + row[F]] = corner - first
        row[kind] += 1
        i = k + 1
    return 0, layout, nredo


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def fill_pass(data, starts, stops, counts, floats, lines, refs, per_face, redo, status, layouts,
              used, resolved):
    """Every statement into the tables sized by the counts (:func:`tables`), the chunks in
    parallel, each at the offsets its counts give it: floats (the v, vt and vn rows one after
    the other, flat), lines (1-based numbers of the v, vt, vn and f statements, one kind after
    the other), refs (corners, 3), corners per face, redo[c] the tokens to re-read (-, flat
    index into floats or -1, start, stop), used[c] how many; status and corner form per chunk.
    Then, when every chunk is fine and no reference is relative (negative), the references
    become 0-based indices (-1 absent) here: resolved[0] = 1, or -1 where one is out of range;
    0 leaves them to the caller (relative references count back from their face's line).
    One flat table per kind of value, with offsets per statement kind: indexing a tuple of
    arrays by a kind known only at run time costs more than the parsing."""
    chunks = len(starts)
    keep = np.array([3, 2, 3])
    # per chunk: where its rows of each kind begin, and its first line number
    float_at = np.zeros((chunks, 3), np.int64)
    line_at = np.zeros((chunks, 4), np.int64)
    corner_at = np.zeros(chunks, np.int64)
    line_base = np.zeros(chunks, np.int64)
    kind_float, kind_line = 0, 0
    for kind in range(4):
        run_float, run_line = kind_float, kind_line
        for c in range(chunks):
            if kind < 3:
                float_at[c, kind] = run_float
                run_float += counts[c, kind] * keep[kind]
            line_at[c, kind] = run_line
            run_line += counts[c, kind]
        kind_float, kind_line = run_float, run_line
    for c in range(1, chunks):
        corner_at[c] = corner_at[c - 1] + counts[c - 1, 4]
        line_base[c] = line_base[c - 1] + counts[c - 1, 5]
    for c in prange(chunks):
        row = np.zeros(4, np.int64)
        # float_at and line_at hold absolute offsets: rows count from 0 in each chunk
        status[c], layouts[c], used[c] = _fill(
            data, starts[c], stops[c], line_base[c], float_at[c], row, line_at[c],
            corner_at[c], counts[c, 4], line_at[c, F] - line_at[0, F], floats, lines, refs,
            per_face, redo[c])
    resolved[0] = 0
    for c in range(chunks):
        if status[c] != 0:
            return
    for i in range(refs.shape[0]):
        for k in range(3):
            if refs[i, k] < 0:
                return
    sizes = np.array([counts[:, V].sum(), counts[:, VT].sum(), counts[:, VN].sum()])
    resolved[0] = 1 if _to_indices(refs, sizes) else -1


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _to_indices(refs, sizes):
    """1-based references without negative ones -> 0-based, -1 absent, in place; False when
    one is out of range (the slow path names it) or a corner has no vertex."""
    for i in range(refs.shape[0]):
        for k in range(3):
            r = refs[i, k]
            if r == 0:
                if k == 0:
                    return False
                refs[i, k] = -1
            elif r > sizes[k]:
                return False
            else:
                refs[i, k] = r - 1
    return True


def tables(counts: np.ndarray, redo_room: int):
    """The tables :func:`fill_pass` fills, for ``counts`` (C, 6): floats, lines, refs,
    per_face, redo, status, layouts, used, resolved.  int32 lines and references: a model file
    is at most 1 GiB, so far fewer than 2^31 of either."""
    chunks, totals = len(counts), counts.sum(axis=0)
    return (np.zeros(totals[V] * 3 + totals[VT] * 2 + totals[VN] * 3),
            np.zeros(totals[V] + totals[VT] + totals[VN] + totals[F], np.int32),
            np.zeros((totals[4], 3), np.int32), np.zeros(totals[F], np.int64),
            np.zeros((chunks, redo_room, 4), np.int64), np.zeros(chunks, np.int64),
            np.zeros(chunks, np.int64), np.zeros(chunks, np.int64), np.zeros(1, np.int64))
