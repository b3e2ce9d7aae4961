"""Reader of Bezier ``.patch`` files (the assignment's teapot format).

::

    P                       number of patches
    i0, i1, ..., i15        P lines: 16 control-point indices (0-based), row-major: the first
                            four are the row u = 0, v walking along them
    M                       number of control points
    x, y, z                 M lines
    (only blank lines may follow)

Whitespace around numbers and a trailing comma are tolerated; blank lines, ``#`` and ``//``
comments (whole lines, or after a line's values) are skipped; a declared count that disagrees
with the rows that follow is a warning (the rows there are used).  Unlike the original, indices are range-checked.  Every error is a
:class:`FormatError` with file:line.
"""

from __future__ import annotations

import logging
import os
import re
from dataclasses import dataclass

import numpy as np

from engine.core.errors import FormatError, SourcePos
from engine.io.inputs import open_input, read_at_most

log = logging.getLogger("engine.io")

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
    """Parse ``.patch`` text.  Raises FormatError.

    Tolerant where files written by hand are: a comment after the values of a line (``// ...``
    or ``# ...``) is dropped, and a declared patch or point count that disagrees with the rows
    that follow is a warning -- the rows there are used, as long as the indices stay within the
    points.  The rows are told apart by their shape: 16 indices, one count, 3 coordinates."""
    lines = []
    for n, line in enumerate(text.split("\n"), start=1):
        content = _COMMENT.split(line, 1)[0].strip()
        if content:
            lines.append((n, content))
    cursor = _Cursor(lines, name)
    n_patches = cursor.count("the number of patches", MAX_PATCHES)
    index_rows = []
    while cursor.position < len(lines) and (len(index_rows) < n_patches
                                             or cursor.fields_ahead() == 16):
        if len(index_rows) >= n_patches or cursor.fields_ahead() != 1:
            index_rows.append(cursor.row(16, int, "16 comma-separated control point indices"))
        else:
            break  # fewer index rows than declared: the point count is here
        if len(index_rows) > MAX_PATCHES:
            cursor.fail(f"more than {MAX_PATCHES} patches")
    patch_line = lines[0][0]
    n_points = cursor.count("the number of control points", MAX_POINTS)
    point_line = lines[cursor.position - 1][0]
    points, first_point = [], cursor.position
    while cursor.position < len(lines):
        if len(points) >= n_points and cursor.fields_ahead() != 3:
            line, content = lines[cursor.position]
            raise FormatError(f"unexpected content after the last control point: "
                              f"'{content[:40]}'", SourcePos(name, line))
        points.append(cursor.row(3, float, "a point 'x, y, z'"))
        if len(points) > MAX_POINTS:
            cursor.fail(f"more than {MAX_POINTS} control points")
    if len(points) < n_points:
        last = lines[-1][0] if lines else 0
        raise FormatError(f"file ends early: expected {n_points} control points, got "
                          f"{len(points)}", SourcePos(name, last))
    for declared, found, line, what in ((n_patches, len(index_rows), patch_line, "patches"),
                                        (n_points, len(points), point_line, "control points")):
        if declared != found:
            log.warning("%s: declares %d %s but %d follow; using the %d there", SourcePos(
                name, line), declared, what, found, found)
    points = np.array(points, dtype=np.float64).reshape(-1, 3)
    if not np.isfinite(points).all():
        bad = int(np.argmin(np.isfinite(points).all(axis=1)))
        raise FormatError("control point has a non-finite coordinate",
                          SourcePos(name, lines[first_point + bad][0]))
    n_points = len(points)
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


#: Where a trailing comment starts: ``//`` or ``#`` (no number contains either).
_COMMENT = re.compile(r"//|#")


class _Cursor:
    """Walks the non-blank lines, raising FormatError with the line number on bad content."""

    def __init__(self, lines, name):
        self.lines, self.name, self.position = lines, name, 0

    def fail(self, message: str):
        line = self.lines[min(self.position, len(self.lines) - 1)][0] if self.lines else 0
        raise FormatError(message, SourcePos(self.name, line))

    def fields_ahead(self) -> int:
        """How many comma-separated values the next line holds (0 at the end)."""
        if self.position >= len(self.lines):
            return 0
        fields = [f for f in self.lines[self.position][1].split(",")]
        if len(fields) > 1 and not fields[-1].strip():
            fields.pop()  # a trailing comma
        return len(fields)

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
        if len(fields) > 1 and fields[-1] == "":
            fields.pop()  # a trailing comma
        if len(fields) != width:
            raise FormatError(f"expected {expected}, got {len(fields)} value"
                              f"{'s' * (len(fields) != 1)}", SourcePos(self.name, line))
        values = []
        for number, field in enumerate(fields, start=1):
            try:
                values.append(kind(field))
            except ValueError:
                what = "an integer" if kind is int else "a number"
                raise FormatError(f"expected {expected}: value {number} is "
                                  f"'{field[:40]}', not {what}", SourcePos(self.name, line)) from None
        return values
