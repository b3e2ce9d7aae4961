"""Reader of ``.3d`` and Wavefront OBJ models into one indexed :class:`MeshData`.

Accepted (a superset of what the original engine read, so real-world OBJ files load):

* ``v x y z [w]`` (also ``v x y z r g b`` vertex colours; ``w`` and colours are ignored),
  ``vt u [v [w]]``, ``vn x y z`` (normalised on load);
* ``f`` with 3 or more vertices (polygons are fan-triangulated), each ``v``, ``v/t``, ``v//n`` or
  ``v/t/n``, 1-based, negative = relative to the vertices defined so far;
* comments, blank lines, leading whitespace, CRLF, and ``o g s usemtl mtllib`` (ignored); OBJ's
  other statements (``vp``, ``l``, curves...) are ignored with one warning naming them, and other
  lines with one warning counting them, never quoting them.  A file none of whose lines is an
  OBJ statement is not a model ("not a model file"): a scene cannot turn ``/etc/passwd`` into
  an empty model whose lines come back as warnings.

OBJ indexes positions, texcoords and normals separately; GPUs want one index per vertex.  So each
distinct (position, texcoord, normal) triple becomes one vertex, ordered by position index (a file
written by :mod:`engine.io.obj_write` comes back in its own order).  Vertices without a normal get
an area-weighted smooth normal from the faces sharing their position -- every vertex of a file
with no normals at all (the original did the same, so such models are lit); a file with no
texcoords gives ``texcoords`` = None.

Every error is a :class:`FormatError` naming ``file:line`` and what was expected.

The common case is vectorised: each statement kind is converted in one numpy call and checked with
array operations; only when a block fails to convert is it walked line by line to name the line.
"""

from __future__ import annotations

import logging
import os
from contextlib import nullcontext
from itertools import chain

import numpy as np

from engine.core.errors import FormatError, SourcePos
from engine.core.indices import distinct
from engine.core.mesh import MeshData
from engine.core.normals import normalize, vertex_normals
from engine.io import mesh_cache
from engine.io.inputs import open_input, read_at_most
from engine.io.obj_scan import scan

log = logging.getLogger("engine.io")

#: Largest face index magnitude held (beyond it no file can define that many vertices).
_MAX_INDEX = 2**62
_IGNORED = frozenset({"o", "g", "s", "usemtl", "mtllib"})
#: OBJ's other statements (free-form geometry, lines, points, display attributes): ignored with a
#: warning that names them
_UNSUPPORTED = frozenset("vp cstype deg bmat step curv curv2 surf parm trim hole scrv sp end "
                         "con l p mg bevel c_interp d_interp lod shadow_obj trace_obj ctech "
                         "stech maplib usemap".split())
# keyword -> (accepted component counts, components kept, what to say when wrong)
_FLOAT_STATEMENTS = {
    "v": ((3, 4, 6, 7), 3, "3 coordinates 'v x y z' (optionally w or r g b)"),
    "vt": ((1, 2, 3), 2, "1 to 3 texture coordinates 'vt u v [w]'"),
    "vn": ((3,), 3, "3 components 'vn x y z'"),
}

#: Model files larger than this are refused before they are read (a 1000 x 1000 sphere is
#: 195 MiB; parsing takes several times the file in memory).
MAX_MODEL_BYTES = 1024 * 2**20


class _Block:
    """The lines of one statement kind: 1-based line numbers and the text after the keyword."""

    __slots__ = ("lines", "rests")

    def __init__(self):
        self.lines: list[int] = []
        self.rests: list[str] = []


def read_obj(path: str | os.PathLike) -> MeshData:
    """Read a ``.3d``/OBJ file.

    Raises:
        FormatError: unreadable file, or a line that breaks the format (with file:line).
    """
    name = os.fspath(path)
    try:
        handle, size = open_input(name)  # a FIFO or a device is refused, never waited on
        with handle:
            if size > MAX_MODEL_BYTES:
                raise FormatError(f"model file is too large ({size / 2**20:,.0f} MiB; the limit "
                                  f"is {MAX_MODEL_BYTES // 2**20} MiB)", SourcePos(name))
            data = read_at_most(handle, size, MAX_MODEL_BYTES + 1)
    except OSError as exc:
        raise FormatError(f"cannot read model: {exc.strerror}", SourcePos(name)) from None
    key = mesh_cache.key_of(name, data)  # None: a small file, or the cache off
    if key is not None:
        mesh = mesh_cache.lookup(key)
        if mesh is not None:
            return mesh
    with mesh_cache.warnings_said() if key is not None else nullcontext([]) as said:
        fast = scan(data)  # None: not installed, or something only the slow path can judge
        if fast is None:
            mesh = parse_obj(data.decode("utf-8", "replace"), name)
        else:
            del data  # the file's bytes are not needed to assemble the mesh: memory for them
            arrays, lines, refs, counts, resolved = fast
            if not resolved:
                refs = _resolve(refs.astype(np.int64), counts, lines["f"].astype(np.int64),
                                {kw: lines[kw].astype(np.int64) for kw in lines}, arrays, name)
            mesh = _assemble(refs, counts, arrays)
    if key is not None:
        mesh_cache.keep(key, mesh, said)
    return mesh


def parse_obj(text: str, name: str = "<string>") -> MeshData:
    """Parse OBJ text; ``name`` is used in error messages.  Raises FormatError."""
    blocks = _split_statements(text, name)
    arrays = {
        kw: _float_rows(blocks.get(kw), kw, name) for kw in _FLOAT_STATEMENTS
    }
    faces = blocks.get("f")
    if faces is None or not faces.lines:
        return MeshData(np.zeros((0, 3)), np.zeros((0, 3), np.int64))
    refs, counts = _face_refs(faces, name)
    lines = {kw: np.asarray(blocks[kw].lines if kw in blocks else [], dtype=np.int64)
             for kw in ("v", "vt", "vn")}
    resolved = _resolve(refs, counts, np.asarray(faces.lines, dtype=np.int64), lines, arrays,
                        name)
    return _assemble(resolved, counts, arrays)


# --------------------------------------------------------------------------- statements


def _split_statements(text: str, name: str) -> dict[str, _Block]:
    """The statements by keyword.  A file none of whose lines is an OBJ statement is not a
    model (a scene naming /etc/passwd must not load it as an empty model); warnings name only
    OBJ's own keywords, never the file's other text."""
    blocks: dict[str, _Block] = {}
    unsupported: dict[str, int] = {}  # OBJ keywords this reader ignores -> first line
    others, first_other, any_obj = 0, 0, False
    for lineno, line in enumerate(text.split("\n"), start=1):
        parts = line.split(None, 1)
        if not parts or parts[0][0] == "#":
            continue
        kw = parts[0]
        block = blocks.get(kw)
        if block is None:
            if kw in _IGNORED or kw in _UNSUPPORTED:
                any_obj = True
                if kw in _UNSUPPORTED:
                    unsupported.setdefault(kw, lineno)
                continue
            if kw not in _FLOAT_STATEMENTS and kw != "f":
                others += 1
                first_other = first_other or lineno
                continue
            block = blocks[kw] = _Block()
        block.lines.append(lineno)
        block.rests.append(parts[1] if len(parts) > 1 else "")
    if others and not blocks and not any_obj:
        raise FormatError("not a model file (no line is an OBJ statement such as 'v' or 'f')",
                          SourcePos(name, first_other))
    if unsupported:
        log.warning("%s:%d: ignored unsupported OBJ statements: %s", name,
                    min(unsupported.values()), ", ".join(sorted(unsupported)))
    if others:
        what = "lines that are not OBJ statements" if others > 1 else \
            "line that is not an OBJ statement"
        log.warning("%s:%d: ignored %d %s", name, first_other, others, what)
    return blocks


def _float_rows(block: _Block | None, kw: str, name: str) -> np.ndarray:
    allowed, keep, expected = _FLOAT_STATEMENTS[kw]
    if block is None:
        return np.zeros((0, keep))
    tokens = [r.split() for r in block.rests]
    counts = np.fromiter(map(len, tokens), dtype=np.int64, count=len(tokens))
    bad = ~np.isin(counts, allowed)
    if bad.any():
        i = int(np.argmax(bad))
        raise FormatError(f"'{kw}' needs {expected}, got {counts[i]} values",
                          SourcePos(name, block.lines[i]))
    out = np.zeros((len(tokens), keep))
    for c in distinct(counts):
        rows = np.flatnonzero(counts == c)
        flat = list(chain.from_iterable(tokens[i] for i in rows)) if len(rows) < len(tokens) \
            else list(chain.from_iterable(tokens))
        try:
            values = np.array(flat, dtype=np.float64).reshape(len(rows), c)
        except ValueError:
            _raise_first_bad_number(block, rows, kw, name)
        take = min(c, keep)
        out[rows, :take] = values[:, :take]
    finite = np.isfinite(out).all(axis=1)
    if not finite.all():
        i = int(np.argmin(finite))
        raise FormatError(f"'{kw}' has a non-finite number", SourcePos(name, block.lines[i]))
    return out


def _raise_first_bad_number(block: _Block, rows, kw: str, name: str):
    for i in rows:
        for tok in block.rests[i].split():
            try:
                float(tok)
            except ValueError:
                raise FormatError(f"'{kw}' expects numbers, got '{tok[:40]}'",
                                  SourcePos(name, block.lines[i])) from None
    raise AssertionError("a block failed to convert but every number parses")


# --------------------------------------------------------------------------- faces


def _face_refs(faces: _Block, name: str):
    """Raw (v, t, n) references per face corner, 0 = absent, and the corner count per face."""
    tokens = [r.split() for r in faces.rests]
    counts = np.fromiter(map(len, tokens), dtype=np.int64, count=len(tokens))
    if (counts < 3).any():
        i = int(np.argmax(counts < 3))
        raise FormatError(f"a face needs at least 3 vertices, got {counts[i]}",
                          SourcePos(name, faces.lines[i]))
    flat = list(chain.from_iterable(tokens))
    refs = _uniform_refs(flat)
    if refs is None:
        refs = _mixed_refs(tokens, faces, name)
    return refs, counts


def _uniform_refs(flat: list[str]) -> np.ndarray | None:
    """Fast path: every corner in one of the four forms.  None when the forms are mixed."""
    s = len(flat)
    joined = " ".join(flat)
    slashes, doubles = joined.count("/"), joined.count("//")
    layouts = {  # (slashes, doubles) -> (slashes per corner, which of v/t/n the fields are)
        (0, 0): (0, (0,)),
        (s, 0): (1, (0, 1)),
        (2 * s, s): (2, (0, 2)),
        (2 * s, 0): (2, (0, 1, 2)),
    }
    layout = layouts.get((slashes, doubles))
    if layout is None:
        return None
    per_corner, fields = layout
    width = len(fields)
    if slashes:  # every corner must hold exactly its share of the slashes
        raw = np.frombuffer(joined.encode("ascii", "replace"), dtype=np.uint8)
        corner = np.cumsum(raw == 32)[raw == 47]  # corner index of every '/'
        if not (np.bincount(corner, minlength=s) == per_corner).all():
            return None
    try:
        values = np.array(joined.replace("/", " ").split(), dtype=np.int64)
    except (ValueError, OverflowError):
        return None
    if values.size != width * s:
        return None
    refs = np.zeros((s, 3), dtype=np.int64)
    refs[:, list(fields)] = values.reshape(s, width)
    return refs


def _mixed_refs(tokens: list[list[str]], faces: _Block, name: str) -> np.ndarray:
    """Slow path, corner by corner, which also finds the line of any malformed corner."""
    out = []
    for line, corners in zip(faces.lines, tokens):
        for tok in corners:
            fields = tok.split("/")
            if len(fields) > 3 or fields[0] == "":
                raise FormatError(f"bad face vertex '{tok[:40]}' (expected v, v/t, v//n or v/t/n)",
                                  SourcePos(name, line))
            try:
                ref = [int(f) if f else 0 for f in fields] + [0] * (3 - len(fields))
            except ValueError:
                raise FormatError(f"bad face vertex '{tok[:40]}' (indices must be integers)",
                                  SourcePos(name, line)) from None
            if not all(-_MAX_INDEX <= r <= _MAX_INDEX for r in ref):  # not even an int64
                raise FormatError(f"bad face vertex '{tok[:40]}' (index out of range)",
                                  SourcePos(name, line))
            out.append(ref)
    return np.array(out, dtype=np.int64).reshape(-1, 3)


def _resolve(refs, counts, face_lines, defined: dict, arrays, name: str) -> np.ndarray:
    """0-based indices (-1 = absent); negative references count back from the face's line.
    ``face_lines`` and ``defined[kw]``: the 1-based line numbers of the faces and of the
    ``v``/``vt``/``vn`` statements."""
    out = np.full(refs.shape, -1, dtype=np.int64)
    corner_lines = None
    for k, kw in enumerate(("v", "vt", "vn")):
        r = refs[:, k]
        total = len(arrays[kw])
        if (r < 0).any():  # relative references: how many were defined before each face
            if corner_lines is None:
                corner_lines = np.repeat(face_lines, counts)
            before = np.searchsorted(defined[kw], corner_lines)
            idx = np.where(r > 0, r - 1, before + r)
        else:
            idx = r - 1
        present = r != 0
        bad = present & ((idx < 0) | (idx >= total))
        if k == 0:
            bad |= ~present
        if bad.any():
            i = int(np.argmax(bad))
            what = {"v": "vertex", "vt": "texture coordinate", "vn": "normal"}[kw]
            line = int(np.repeat(face_lines, counts)[i])
            raise FormatError(f"face refers to {what} {r[i]} but {total} are defined",
                              SourcePos(name, line))
        out[:, k] = np.where(present, idx, -1)
    return out


# --------------------------------------------------------------------------- assembly


def _assemble(corners: np.ndarray, counts: np.ndarray, arrays) -> MeshData:
    # One vertex per distinct (v, vt, vn) triple, ordered by the triple.
    same = _same_index_everywhere(corners, len(arrays["v"]))
    if same is not None:
        first, inverse = same
        triples = corners[first]
        triangles = _fan(inverse, counts)
        return _attributes(triples, triangles, arrays)
    sizes = [len(arrays[kw]) + 1 for kw in ("v", "vt", "vn")]
    shifted = corners.astype(np.int64) + 1
    if sizes[0] * sizes[1] * sizes[2] < 2**62:
        keys = (shifted[:, 0] * sizes[1] + shifted[:, 1]) * sizes[2] + shifted[:, 2]
        _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    else:
        _, first, inverse = np.unique(shifted, axis=0, return_index=True, return_inverse=True)
    triples = corners[first]
    triangles = _fan(inverse.reshape(-1), counts)
    return _attributes(triples, triangles, arrays)


def _same_index_everywhere(corners: np.ndarray, n_positions: int):
    """(first corner of each vertex, vertex of each corner) without sorting, for the common file
    (the generator's) where every corner's v, vt and vn indices are equal (or absent throughout)
    and every position is used: then the triples are exactly the positions, in order.  None
    otherwise (the general path sorts)."""
    v = corners[:, 0]
    for k in (1, 2):
        col = corners[:, k]
        if not (np.array_equal(col, v) or (col[:1] < 0).all() and (col < 0).all()):
            return None
    first = np.full(n_positions, -1, dtype=np.int64)
    first[v[::-1]] = np.arange(len(v) - 1, -1, -1)  # the first corner using each position
    if (first < 0).any():
        return None
    return first, v


def _attributes(triples: np.ndarray, triangles: np.ndarray, arrays) -> MeshData:
    """The mesh of the distinct (v, vt, vn) ``triples`` (one vertex each) and its triangles."""
    positions = arrays["v"][triples[:, 0]]
    t, n = triples[:, 1], triples[:, 2]
    texcoords = None
    if (t >= 0).any():
        texcoords = np.where((t >= 0)[:, None], arrays["vt"][np.maximum(t, 0)], 0.0)
    if (n >= 0).any():
        normals, ok = normalize(arrays["vn"][np.maximum(n, 0)])
        ok &= n >= 0
    else:  # no normals at all: smooth ones, as the original did (SEED_FEATURES E21), so it is lit
        normals, ok = np.zeros((len(triples), 3)), np.zeros(len(triples), dtype=bool)
    if not ok.all():  # missing or zero-length normals: smooth normals by position index
        smooth = vertex_normals(arrays["v"], triples[:, 0][triangles])
        normals[~ok] = smooth[triples[~ok, 0]]
    return MeshData(positions, triangles, normals=normals, texcoords=texcoords)


def _fan(corner_vertex: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Triangles (first, i, i+1) of each polygon, as (T, 3) indices into corner_vertex."""
    if (counts == 3).all():  # triangles already: their corners are the rows
        return corner_vertex.reshape(-1, 3).astype(np.int64)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    per_face = counts - 2
    face_of = np.repeat(np.arange(len(counts)), per_face)
    local = np.arange(per_face.sum()) - np.repeat(np.cumsum(per_face) - per_face, per_face) + 1
    first = starts[face_of]
    tri = np.stack([first, first + local, first + local + 1], axis=1)
    return corner_vertex[tri]
