"""The .3d/OBJ reader and writer: round trips, real-world syntax, errors with file:line."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.core.errors import FormatError
from engine.core.mesh import MeshData
from engine.io import encode_3d, parse_obj, read_obj, write_3d
from generator.registry import default_registry

REGISTRY = default_registry()


def _error(text: str) -> str:
    with pytest.raises(FormatError) as info:
        parse_obj(text, "m.obj")
    return str(info.value)


# --------------------------------------------------------------------------- writer


def test_writer_layout_matches_the_original_subset():
    mesh = REGISTRY.get("plane")(length=2.0, divisions=1)
    text = encode_3d(mesh, "plane 2 1").decode()
    lines = text.splitlines()
    assert lines[0] == "# plane 2 1"
    kinds = [line.split()[0] for line in lines[1:]]
    assert kinds == ["v"] * 4 + ["vt"] * 4 + ["vn"] * 4 + ["f"] * 2  # v, vt, vn, then f
    assert lines[1] == "v -1 0 -1"
    assert lines[-1].startswith("f ") and all(len(t.split("/")) == 3 for t in lines[-1].split()[1:])


def test_writer_position_only_and_partial_forms():
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    assert encode_3d(MeshData(p, [[0, 1, 2]])).decode().splitlines()[-1] == "f 1 2 3"
    n = np.tile([0, 0, 1.0], (3, 1))
    assert encode_3d(MeshData(p, [[0, 1, 2]], normals=n)).decode().splitlines()[-1] == "f 1//1 2//2 3//3"
    t = np.zeros((3, 2))
    assert encode_3d(MeshData(p, [[0, 1, 2]], texcoords=t)).decode().splitlines()[-1] == "f 1/1 2/2 3/3"


def test_writer_snaps_rounding_noise_to_zero():
    p = np.array([[1e-17, -0.0, 1.0], [1.0, 6.123e-17, 0.0], [0.0, 1.0, 0.0]])
    assert encode_3d(MeshData(p, [[0, 1, 2]])).decode().splitlines()[1] == "v 0 0 1"


@pytest.mark.parametrize("name", ["sphere", "box", "cylinder", "torus", "kleinBottle"])
def test_round_trip_gives_back_the_same_arrays(tmp_path, name):
    params = {
        "sphere": dict(radius=2.0, slices=9, stacks=5),
        "box": dict(length=1.0, divisions=2, multi_textured=True),
        "cylinder": dict(radius=1.0, height=2.0, slices=7, stacks=2, multi_textured=False),
        "torus": dict(major_radius=1.0, minor_radius=0.25, slices=6, sides=5),
        "kleinBottle": dict(radius=1.0, slices=6, stacks=4),
    }[name]
    mesh = REGISTRY.get(name)(**params)
    path = tmp_path / "m.3d"
    write_3d(path, mesh, name, digits=9)
    back = read_obj(path)
    assert np.array_equal(back.indices, mesh.indices)
    assert np.abs(back.positions - mesh.positions).max() <= 5e-9 * np.abs(mesh.positions).max()
    assert np.abs(back.texcoords - mesh.texcoords).max() <= 5e-9
    assert np.abs(back.normals - mesh.normals).max() <= 5e-9


def test_default_precision_is_six_significant_digits(tmp_path):
    mesh = REGISTRY.get("sphere")(radius=1.0, slices=32, stacks=16)
    write_3d(tmp_path / "s.3d", mesh)
    back = read_obj(tmp_path / "s.3d")
    assert np.abs(back.positions - mesh.positions).max() <= 5e-6


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(*[st.floats(-1e6, 1e6, allow_nan=False)] * 3), min_size=3, max_size=40),
       st.integers(1, 17))
def test_round_trip_precision_property(points, digits):
    p = np.array(points)
    mesh = MeshData(p, np.arange(3 * (len(p) // 3)).reshape(-1, 3))
    back = parse_obj(encode_3d(mesh, digits=digits).decode())
    scale = np.abs(p).max()
    tol = max(scale * 10.0 ** (1 - digits), 1e-300) + 1e-12 * max(scale, 1.0)
    # Positions only round-trip through faces that use them.
    used = np.unique(mesh.indices)
    assert np.abs(back.positions - p[used]).max() <= tol


# --------------------------------------------------------------------------- reader syntax


def test_reads_every_face_form_negative_indices_and_polygons():
    text = "\n".join([
        "# a comment", "", "o thing", "g group", "s 1", "mtllib x.mtl", "usemtl red",
        "v 0 0 0", "v 1 0 0", "v 1 1 0", "v 0 1 0",
        "vt 0 0", "vt 1 0 0", "vt 1 1", "vt 0 1",
        "vn 0 0 2",  # normalised on load
        "f 1/1/1 2/2/1 3/3/1 4/4/1",  # a quad: two triangles
        "f -4//-1 -3//-1 -2//-1",
        "f 1/1 3/3 4/4",
        "f 1 2 3",
    ])
    m = parse_obj(text, "t.obj")
    assert m.triangle_count == 5
    assert np.allclose(np.linalg.norm(m.normals, axis=1), 1.0)
    assert m.texcoords is not None and m.normals is not None
    # distinct (v, vt, vn) triples: 4 from the quad, 3 (v//n), 3 (v/t), 3 (v) = 13
    assert m.vertex_count == 13


def test_crlf_leading_whitespace_tabs_and_vt_with_w():
    text = "v 0 0 0\r\n  v\t1 0 0\r\nv 0 1 0 1.0\r\n# comment\r\nvt 0.5 0.5 0\r\nf 1/1 2/1 3/1\r\n"
    m = parse_obj(text)
    assert m.triangle_count == 1 and np.allclose(m.texcoords, 0.5)


def test_vertices_without_normals_get_smooth_ones_and_no_nan():
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nvn 0 0 1\nf 1//1 2//1 3//1\nf 1 2 3\nf 4 4 4\n"
    m = parse_obj(text)
    assert np.isfinite(m.normals).all()
    assert np.allclose(np.linalg.norm(m.normals, axis=1), 1.0)


def test_a_model_without_normals_gets_smooth_area_weighted_ones():
    """No vn at all (the original's bunny, cow, homer): every vertex gets the area-weighted mean
    of its faces' normals (SEED_FEATURES E21), so the model is lit; still no texcoords."""
    m = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\n"
                  "f 2 3 4\nv 9 9 9\n")
    assert m.texcoords is None and np.isfinite(m.normals).all()
    by_position = {tuple(p): n for p, n in zip(m.positions, m.normals)}
    # The origin touches three unit right triangles facing -X, -Y, -Z: their mean direction.
    assert np.allclose(by_position[(0.0, 0.0, 0.0)], -np.ones(3) / np.sqrt(3))
    # (1, 0, 0): the -Y and -Z faces (area 1/2 each) and the slanted face (area sqrt(3)/2).
    expected = np.array([0.0, -0.5, -0.5]) + np.sqrt(3) / 2 * np.ones(3) / np.sqrt(3)
    assert np.allclose(by_position[(1.0, 0.0, 0.0)], expected / np.linalg.norm(expected))
    flat = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 1 1\n")
    assert np.allclose(flat.normals, [0, 0, 1])


def test_unknown_statements_warn_once(caplog):
    m = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\nf 1 2 3\n", "w.obj")
    assert m.triangle_count == 1
    warnings = [r.getMessage() for r in caplog.records]
    assert warnings == ["w.obj:4: ignored unsupported OBJ statements: l"]


def test_a_text_with_no_obj_statement_is_not_a_model():
    with pytest.raises(FormatError, match=r"^x.obj:2: not a model file"):
        parse_obj("# a comment\nroot:x:0:0:root:/root:/bin/bash\n", "x.obj")
    assert parse_obj("# only comments\n\n").triangle_count == 0  # empty, not foreign
    assert parse_obj("o named\nusemtl m\n").triangle_count == 0


def test_empty_file_is_an_empty_mesh():
    m = parse_obj("")
    assert m.vertex_count == 0 and m.triangle_count == 0


# --------------------------------------------------------------------------- reader errors


@pytest.mark.parametrize(
    "text, where, what",
    [
        ("v 0 0\n", "m.obj:1:", "3 coordinates"),
        ("v 0 0 0\nv 1 x 0\n", "m.obj:2:", "got 'x'"),
        ("v 0 0 nan\n", "m.obj:1:", "non-finite"),
        ("vn 0 1\n", "m.obj:1:", "'vn x y z'"),
        ("v 0 0 0\nf 1 1\n", "m.obj:2:", "at least 3"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 4\n", "m.obj:5:", "vertex 4 but 3 are defined"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", "m.obj:4:", "vertex -4"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n", "m.obj:4:", "texture coordinate 1 but 0"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2.5 3\n", "m.obj:5:", "'2.5'"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/2/3/4 1 2\n", "m.obj:4:", "expected v, v/t, v//n or v/t/n"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "m.obj:4:", "vertex 0"),
    ],
)
def test_errors_name_the_line_and_what_was_expected(text, where, what):
    message = _error(text)
    assert message.startswith(where) and what in message, message
    assert "\n" not in message


def test_forward_reference_with_negative_index_is_relative_to_the_line():
    # -1 on line 4 means the third vertex, whatever comes after.
    m = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 9 9 9\n")
    assert np.allclose(m.positions, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])


def test_missing_file_is_a_format_error(tmp_path):
    with pytest.raises(FormatError, match="cannot read model"):
        read_obj(tmp_path / "nope.obj")


# --------------------------------------------------------------------------- real files


@pytest.mark.parametrize("name", ["bunny.obj", "cow.obj", "homer.obj"])
def test_real_world_obj_files_load(shared, name):
    m = read_obj(shared / "seed-project" / "models" / name)
    assert m.triangle_count > 1000
    assert np.isfinite(m.positions).all()
    if m.normals is not None:
        assert np.allclose(np.linalg.norm(m.normals, axis=1), 1.0)


def test_original_models_load(shared):
    folders = [shared / "seed-tests" / "models", shared / "seed-project" / "models",
               shared / "seed-project" / "solar-system"]
    files = [f for d in folders for f in sorted(d.glob("*.3d"))]
    assert len(files) > 15
    for f in files:
        m = read_obj(f)
        assert np.isfinite(m.positions).all(), f
