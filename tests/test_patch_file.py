"""The .patch reader: the teapot, tolerated variants, and errors with file:line."""

from __future__ import annotations

import numpy as np
import pytest

from engine.core.errors import FormatError
from engine.io import parse_patch, read_patch

IDX = ", ".join(str(i) for i in range(16))
POINTS = "\n".join(f"{i % 4}, {i // 4}, 0" for i in range(16))


def _error(text: str) -> str:
    with pytest.raises(FormatError) as info:
        parse_patch(text, "p.patch")
    return str(info.value)


def test_teapot(teapot):
    ps = read_patch(teapot)
    assert ps.control.shape == (32, 4, 4, 3)
    assert np.allclose(ps.control[0, 0, 0], [1.4, 0, 2.4])  # first index of the first patch


def test_row_major_control_layout():
    ps = parse_patch(f"1\n{IDX}\n16\n{POINTS}\n")
    # control[p, a, b] is point idx[4a + b]
    assert np.allclose(ps.control[0, 1, 2], [2, 1, 0])


def test_tolerates_whitespace_blank_lines_comments_and_trailing_commas():
    text = f"  1  \r\n\n# the indices\n{IDX},\n\n16\n" + POINTS.replace(", ", " ,  ") + "\n\n\n"
    assert parse_patch(text).count == 1


@pytest.mark.parametrize(
    "text, where, what",
    [
        ("x\n", "p.patch:1:", "number of patches"),
        (f"2\n{IDX}\n", "p.patch:2:", "file ends early"),
        ("1\n1, 2, 3\n", "p.patch:2:", "16 comma-separated"),
        (f"1\n{IDX}\n16\n0, 0\n", "p.patch:4:", "'x, y, z'"),
        (f"1\n{IDX}\n3\n0,0,0\n1,1,1\n2,2,2\n", "p.patch:2:", "control point 3 but only 3"),
        (f"1\n{IDX}\n16\n{POINTS}\nextra\n", "p.patch:20:", "unexpected content"),
        (f"1\n{IDX}\n16\n{POINTS.replace('0, 0, 0', 'nan, 0, 0', 1)}\n", "p.patch:4:", "non-finite"),
        ("-1\n", "p.patch:1:", "between 0 and"),
    ],
)
def test_errors_name_the_line(text, where, what):
    message = _error(text)
    assert message.startswith(where) and what in message, message


def test_missing_file(tmp_path):
    with pytest.raises(FormatError, match="cannot read patch file"):
        read_patch(tmp_path / "none.patch")
