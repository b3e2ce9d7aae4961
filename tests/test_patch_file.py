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


def test_trailing_comments_after_the_values(caplog):
    text = (f"1 // one patch\n{IDX}  // the first patch\n16 # points\n"
            + "\n".join(f"{line}  // p{i}" for i, line in enumerate(POINTS.split("\n"))) + "\n")
    assert parse_patch(text, "p.patch").count == 1
    assert not caplog.records


@pytest.mark.parametrize("declared_patches, declared_points", [(3, 16), (1, 20), (0, 10)])
def test_a_count_that_disagrees_with_the_rows_is_a_warning_and_the_rows_are_used(
        caplog, declared_patches, declared_points):
    """Two patches and 16 points written; the counts above say otherwise."""
    second = ", ".join(str(15 - i) for i in range(16))
    text = f"{declared_patches}\n{IDX}\n{second}\n{declared_points}\n{POINTS}\n"
    if declared_points > 16:
        with pytest.raises(FormatError, match="file ends early: expected 20 control points, "
                                              "got 16"):
            parse_patch(text, "p.patch")
        return
    ps = parse_patch(text, "p.patch")
    assert ps.count == 2 and np.allclose(ps.control[1, 0, 0], [3, 3, 0])
    said = [r.getMessage() for r in caplog.records]
    assert said[0] == f"p.patch:1: declares {declared_patches} patches but 2 follow; using the 2 there"
    if declared_points != 16:
        assert said[1] == (f"p.patch:4: declares {declared_points} control points but 16 follow; "
                           "using the 16 there")


@pytest.mark.parametrize("line, message", [
    ("0, 1, 2, 3, 4, five, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15",
     "expected 16 comma-separated control point indices: value 6 is 'five', not an integer"),
    ("0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23",
     "expected 16 comma-separated control point indices, got 24 values"),
])
def test_an_error_shows_the_value_that_failed_not_a_cut_line(line, message):
    text = f"2\n{IDX}\n{line}\n16\n{POINTS}\n"
    assert _error(text) == f"p.patch:3: {message}"
    long_point = "1.5, 2.5, 3.5e0x" + "0" * 80
    assert _error(f"1\n{IDX}\n16\n{long_point}\n").endswith(
        "expected a point 'x, y, z': value 3 is '3.5e0x" + "0" * 34 + "', not a number")
