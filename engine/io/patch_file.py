"""Reader of Bezier ``.patch`` files (the assignment's teapot format).

::

    P                       number of patches
    i0, i1, ..., i15        P lines: 16 control-point indices (0-based), row-major: the first
                            four are the row u = 0, v walking along them
    M                       number of control points
    x, y, z                 M lines
    (only blank lines may follow)

Whitespace around numbers and a trailing comma are tolerated; blank lines and ``#`` comments
between sections are skipped.  Unlike the original, indices are range-checked.  Every error is a
:class:`FormatError` with file:line.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from engine.core.errors import FormatError, SourcePos
from engine.io.inputs import open_input, read_at_most

#: Refuse absurd counts before allocating anything (the teapot has 32 patches, 290 points).
MAX_PATCHES = 1_000_000
MAX_POINTS = 16 * MAX_PATCHES
#: Largest patch file read (a million patches and their points fit in well under this).
MAX_PATCH_BYTES = 256 * 2**20


@dataclass(frozen=True, slots=True)
class PatchSet:
    """Bicubic Bezier patches: ``control[p, a, b]`` is point ``idx[4a + b]`` of patch ``p``.

    control : (P, 4, 4, 3) float64
    """

    control: np.ndarray

    @property
    def count(self) -> int:
        return len(self.control)


def read_patch(path: str | os.PathLike) -> PatchSet:
    """Read a ``.patch`` file.  Raises FormatError (unreadable file or bad line)."""
    name = os.fspath(path)
    try:
        handle, size = open_input(name)  # /dev/zero, a FIFO, a folder: refused, never waited on
        with handle:
            data = read_at_most(handle, size, MAX_PATCH_BYTES + 1)
    except OSError as exc:
        raise FormatError(f"cannot read patch file: {exc.strerror}", SourcePos(name)) from None
    if len(data) > MAX_PATCH_BYTES:
        raise FormatError(f"patch file is larger than {MAX_PATCH_BYTES // 2**20} MiB",
                          SourcePos(name))
    return parse_patch(data.decode("utf-8", "replace"), name)


def parse_patch(text: str, name: str = "<string>") -> PatchSet:
    """Parse ``.patch`` text.  Raises FormatError."""
    lines = [
        (n, line.strip())
        for n, line in enumerate(text.split("\n"), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    cursor = _Cursor(lines, name)
    n_patches = cursor.count("the number of patches", MAX_PATCHES)
    index_rows = [cursor.row(16, int, "16 comma-separated control point indices")
                  for _ in range(n_patches)]
    n_points = cursor.count("the number of control points", MAX_POINTS)
    points = np.array([cursor.row(3, float, "a point 'x, y, z'") for _ in range(n_points)],
                      dtype=np.float64).reshape(-1, 3)
    if not np.isfinite(points).all():
        bad = int(np.argmin(np.isfinite(points).all(axis=1)))
        raise FormatError("control point has a non-finite coordinate",
                          SourcePos(name, cursor.line_of_point(bad, n_patches)))
    if cursor.position < len(lines):
        line, content = lines[cursor.position]
        raise FormatError(f"unexpected content after the last control point: '{content[:40]}'",
                          SourcePos(name, line))
    try:
        idx = np.array(index_rows, dtype=np.int64).reshape(-1, 16)
        bad = (idx < 0) | (idx >= n_points)
    except OverflowError:                   # an index beyond int64: out of range too
        idx, bad = index_rows, np.array([[not 0 <= i < n_points for i in row]
                                         for row in index_rows])
    if bad.any():
        p, k = np.argwhere(bad)[0]
        raise FormatError(f"patch {p} refers to control point {idx[p][k]} but only {n_points} "
                          f"exist (0..{n_points - 1})", SourcePos(name, lines[1 + p][0]))
    return PatchSet(points[idx].reshape(-1, 4, 4, 3))


class _Cursor:
    """Walks the non-blank lines, raising FormatError with the line number on bad content."""

    def __init__(self, lines, name):
        self.lines, self.name, self.position = lines, name, 0

    def _next(self, expected: str):
        if self.position >= len(self.lines):
            last = self.lines[-1][0] if self.lines else 0
            raise FormatError(f"file ends early: expected {expected}", SourcePos(self.name, last))
        entry = self.lines[self.position]
        self.position += 1
        return entry

    def count(self, expected: str, limit: int) -> int:
        line, content = self._next(expected)
        try:
            value = int(content)
        except ValueError:
            raise FormatError(f"expected {expected} (an integer), got '{content[:40]}'",
                              SourcePos(self.name, line)) from None
        if not 0 <= value <= limit:
            raise FormatError(f"{expected} must be between 0 and {limit}, got {value}",
                              SourcePos(self.name, line))
        return value

    def row(self, width: int, kind, expected: str):
        line, content = self._next(expected)
        fields = [f.strip() for f in content.split(",")]
        if fields and fields[-1] == "":
            fields.pop()  # a trailing comma
        try:
            values = [kind(f) for f in fields]
        except ValueError:
            values = None
        if values is None or len(values) != width:
            raise FormatError(f"expected {expected}, got '{content[:60]}'",
                              SourcePos(self.name, line))
        return values

    def line_of_point(self, point: int, n_patches: int) -> int:
        return self.lines[n_patches + 2 + point][0]
