"""The compiled scanner (engine.io.obj_scan, numba) reads exactly what the slow path reads --
the same mesh, array for array -- and leaves everything it does not accept to the slow path,
whose errors and warnings name the line.  Property-tested on generated OBJ text."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from engine.core.errors import FormatError
from engine.io import obj_scan
from engine.io.obj_read import parse_obj, read_obj

pytestmark = pytest.mark.skipif(not obj_scan.available(), reason="numba ([fast]) not installed")


@pytest.fixture(autouse=True)
def every_size(monkeypatch):
    monkeypatch.setattr(obj_scan, "MIN_BYTES", 0)  # the scanner reads small files too here


def _both(tmp_path, text: str):
    """(fast mesh or exception, slow mesh or exception, whether the scanner took it)."""
    path = tmp_path / "m.obj"
    path.write_bytes(text.encode())
    took = obj_scan.scan(text.encode()) is not None
    out = []
    for read in (lambda: read_obj(path), lambda: parse_obj(text, str(path))):
        try:
            out.append(read())
        except FormatError as exc:
            out.append(str(exc))
    return out[0], out[1], took


def _same(fast, slow):
    if isinstance(slow, str) or isinstance(fast, str):
        assert fast == slow
        return
    for name in ("positions", "indices", "normals", "texcoords"):
        a, b = getattr(fast, name), getattr(slow, name)
        assert (a is None) == (b is None), name
        if a is not None:
            assert a.dtype == b.dtype and np.array_equal(a, b), name


NUMBERS = st.one_of(
    st.integers(-10**6, 10**6).map(str),
    st.floats(-1e6, 1e6, allow_nan=False).map(lambda x: f"{x:g}"),
    st.floats(-1e30, 1e30, allow_nan=False).map(repr),               # 17-digit reprs
    st.floats(1e-300, 1e300).map(lambda x: f"{x:.6e}"),              # far exponents
    st.sampled_from(["0", "-0", "+1.5", ".5", "5.", "1E3", "-2.5e-3", "0.000001234",
                     "123456789012345678901", "9007199254740993", "1e-320"]),
)


@st.composite
def obj_files(draw):
    n = draw(st.integers(3, 12))
    lines = [draw(st.sampled_from(["# a comment", "", "o thing", "s off", "usemtl m"]))]
    for _ in range(n):
        width = draw(st.sampled_from([3, 4, 6]))
        lines.append("v " + " ".join(draw(NUMBERS) for _ in range(width)))
    textured, normals = draw(st.booleans()), draw(st.booleans())
    for _ in range(n if textured else 0):
        lines.append("vt " + " ".join(draw(NUMBERS) for _ in range(draw(st.integers(1, 3)))))
    for _ in range(n if normals else 0):
        lines.append("vn " + " ".join(draw(NUMBERS) for _ in range(3)))
    for _ in range(draw(st.integers(1, 10))):
        corners = draw(st.lists(st.integers(1, n), min_size=3, max_size=5))
        relative = draw(st.booleans())
        refs = [(-(n - c + 1) if relative else c) for c in corners]
        if textured and normals:
            lines.append("f " + " ".join(f"{r}/{r}/{r}" for r in refs))
        elif normals:
            lines.append("f " + " ".join(f"{r}//{r}" for r in refs))
        elif textured:
            lines.append("f " + " ".join(f"{r}/{r}" for r in refs))
        else:
            lines.append("f " + " ".join(str(r) for r in refs))
    ending = draw(st.sampled_from(["\n", "\r\n"]))
    return ending.join(lines) + draw(st.sampled_from(["", ending]))


@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=obj_files())
def test_the_scanner_reads_what_the_slow_path_reads(tmp_path, text):
    fast, slow, _ = _both(tmp_path, text)
    _same(fast, slow)


def test_a_generated_model_is_taken_by_the_scanner(tmp_path):
    from engine.io import write_3d
    from generator.registry import default_registry

    write_3d(tmp_path / "t.3d", default_registry().get("torus")(major_radius=1.0,
                                                                 minor_radius=0.3, slices=40,
                                                                 sides=20))
    text = (tmp_path / "t.3d").read_text()
    fast, slow, took = _both(tmp_path, text)
    assert took
    _same(fast, slow)


@pytest.mark.parametrize("text", [
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nl 1 2\n",            # an unsupported statement: warned
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nnonsense here\n",    # other lines: counted
    "v 0 0 0\nv 1 0 0\nv 0 1 x\nf 1 2 3\n",                   # a bad number
    "v 0 0 0\nv 1 0 0\nv 0 1\nf 1 2 3\n",                     # too few coordinates
    "v 0 0 0\nv 1 0 0\nv 0 1 nan\nf 1 2 3\n",                 # not finite
    "v 0 0 0\nv 1 0 0\nv 0 1 1e400\nf 1 2 3\n",               # overflows
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",                   # out of range
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n",                   # index 0
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 2 3\n",                  # relative, out of range
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n",                     # two corners
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2 3\n",         # mixed corner forms
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/ 2/ 3/\n",                # a trailing slash
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n",             # four fields
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1x 2 3\n",
    "  v 0 0 0\n\tv 1 0 0\nv 0 1 0\n  f 1 2 3\n",               # indented statements
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3",                     # no newline at the end
])
def test_what_the_scanner_refuses_the_slow_path_judges_the_same(tmp_path, text, caplog):
    fast, slow, _ = _both(tmp_path, text)
    _same(fast, slow)


def test_without_numba_the_slow_path_reads_everything(tmp_path, monkeypatch):
    monkeypatch.setattr(obj_scan, "available", lambda: False)
    assert obj_scan.scan(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n") is None
    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert read_obj(tmp_path / "m.obj").triangle_count == 1


def test_files_are_cut_into_chunks_at_line_ends(monkeypatch):
    monkeypatch.setattr(obj_scan, "CHUNK_BYTES", 64)
    import numba

    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    data = b"".join(b"v %d 0 0\n" % i for i in range(200)) + b"f 1 2 3\n" * 50
    starts, stops = obj_scan._chunks(data)
    assert starts[0] == 0 and stops[-1] == len(data)
    assert all(data[s - 1:s] == b"\n" for s in starts[1:])
    fast = obj_scan.scan(data)
    assert fast is not None and len(fast[0]["v"]) == 200 and len(fast[3]) == 50
