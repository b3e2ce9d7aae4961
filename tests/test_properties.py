"""Property tests: the parsers end in a result or the project's own error, nothing else."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.core.errors import EngineError, UsageError
from engine.core.normals import normalize, vertex_normals
from engine.io import parse_obj, parse_patch
from generator.params import Flag, Float, Int, parse_arguments

PARAMS = (Float("size", "s"), Int("count", "n", minimum=2), Flag("multi-textured", "m"))


@given(st.lists(st.text(max_size=12), max_size=5))
def test_argument_parser_accepts_or_raises_usage_error(words):
    try:
        values = parse_arguments("p", PARAMS, words)
    except UsageError as exc:
        assert "\n" not in str(exc)
        return
    assert values["size"] > 0 and math.isfinite(values["size"])
    assert isinstance(values["count"], int) and values["count"] >= 2
    assert values["multi_textured"] == ("multi-textured" in words)


@given(st.floats(allow_nan=False, allow_infinity=False, min_value=1e-300), st.integers(2, 10**9))
def test_valid_numbers_round_trip_through_the_parser(size, count):
    values = parse_arguments("p", PARAMS, [repr(size), str(count)])
    assert values == {"size": size, "count": count, "multi_textured": False}


_OBJ_LINES = st.sampled_from([
    "v 0 0 0", "v 1 0 0", "v 0 1 0", "v 1 1 1 1", "vt 0.5 0.5", "vn 0 0 1", "f 1 2 3",
    "f 1/1/1 2/1/1 3/1/1", "f -1 -2 -3", "f 1//1 2//1 3//1 4//1", "f 1/1 2/1 3/1", "# c", "",
    "o x", "f 1 2", "v 1 e 3", "f 9 9 9", "vt", "f 1/2/3/4 1 1", "v nan 0 0", "l 1 2",
    "f 0 1 2", "v 1e308 1e308 1e308", "\r", "\t v 2 2 2",
])


@settings(max_examples=300, deadline=None)
@given(st.lists(_OBJ_LINES, max_size=20) | st.text(max_size=200))
def test_obj_parser_never_fails_otherwise(lines):
    text = lines if isinstance(lines, str) else "\n".join(lines)
    try:
        mesh = parse_obj(text, "fuzz.obj")
    except EngineError as exc:
        assert str(exc).startswith("fuzz.obj:") and "\n" not in str(exc)
        return
    assert np.isfinite(mesh.positions).all()
    if mesh.normals is not None:
        assert np.isfinite(mesh.normals).all()


@settings(max_examples=200, deadline=None)
@given(st.text(alphabet="0123456789,.- \n", max_size=300))
def test_patch_parser_never_fails_otherwise(text):
    try:
        parse_patch(text, "fuzz.patch")
    except EngineError as exc:
        assert str(exc).startswith("fuzz.patch")


@given(st.lists(st.tuples(*[st.floats(-1e3, 1e3)] * 3), min_size=1, max_size=30))
def test_normalize_is_unit_and_finite(vectors):
    unit, valid = normalize(np.array(vectors))
    assert np.isfinite(unit).all()
    assert np.allclose(np.linalg.norm(unit, axis=1), 1.0)
    assert (valid == (np.linalg.norm(np.array(vectors), axis=1) > 1e-12)).all()


def test_vertex_normals_of_slivers_duplicates_and_isolated_vertices():
    p = np.array([[0, 0, 0], [1, 0, 0], [2, 1e-9, 0], [0, 1, 0], [0, 1, 0], [7, 7, 7.0]])
    f = np.array([[0, 1, 2], [0, 1, 3], [0, 1, 4], [1, 1, 1]])
    n = vertex_normals(p, f)
    assert np.isfinite(n).all() and np.allclose(np.linalg.norm(n, axis=1), 1.0)
    assert np.allclose(n[3], [0, 0, 1]) and np.allclose(n[5], [0, 1, 0])  # isolated: +Y
    assert n[2, 2] > 0.999  # a sliver still contributes its (tiny, correct) direction


def test_vertex_normals_of_a_mesh_near_the_float_limit_stay_finite():
    """Found by the OBJ fuzz test: coordinates of 1e308 overflowed the degeneracy threshold."""
    p = np.array([[0, 0, 0], [0, 0, 0], [1e308, 1e308, 1e308]])
    n = vertex_normals(p, np.array([[0, 1, 2]]))
    assert np.isfinite(n).all() and np.allclose(np.linalg.norm(n, axis=1), 1.0)
    parse_obj("v 0 0 0\nv 0 0 0\nvt 0.5 0.5\nvn 0 0 1\nf 1 2 3\nf 1/1/1 2/1/1 3/1/1\n"
              "v 1e308 1e308 1e308\n")


_STEP = st.one_of(
    st.builds(lambda v: ("T", v), st.lists(st.floats(-1e6, 1e6), min_size=3, max_size=3)),
    st.builds(lambda a, v: ("R", a, v), st.floats(-720, 720),
              st.lists(st.floats(-10, 10), min_size=3, max_size=3)),
    st.builds(lambda v: ("S", v), st.lists(st.floats(-100, 100), min_size=3, max_size=3)),
    st.builds(lambda p: ("timed", p), st.floats(0.1, 100)),
)


@given(st.lists(st.lists(_STEP, max_size=7), max_size=12))
@settings(max_examples=150, deadline=None)
def test_batched_step_factors_are_the_step_by_step_products(lists):
    """animation.all_factors makes every static run's matrix in batches; each must be, bit for
    bit, the product of its steps' matrices in order (``static_step_matrix`` one at a time)."""
    from engine.core.steps import Rotate, Scale, TimedRotate, Translate
    from engine.core.transforms import static_step_matrix
    from engine.ecs.animation import all_factors

    make = {"T": lambda v: Translate(v), "R": lambda a, v: Rotate(a, v),
            "S": lambda v: Scale(v), "timed": lambda p: TimedRotate(p, (0.0, 1.0, 0.0))}
    step_lists = [tuple(make[s[0]](*s[1:]) for s in steps) for steps in lists]
    for steps, factors in zip(step_lists, all_factors(step_lists)):
        expected, run = [], None
        for step in steps:
            if isinstance(step, TimedRotate):
                expected += [np.eye(4) if run is None else run, step]
                run = None
            else:
                m = static_step_matrix(step)
                run = m if run is None else run @ m
        expected.append(np.eye(4) if run is None else run)
        assert len(factors) == len(expected)
        for got, want in zip(factors, expected):
            if isinstance(want, np.ndarray):
                assert np.array_equal(got, want, equal_nan=True)
            else:
                assert got is want


@given(st.lists(st.integers(4, 40), min_size=1, max_size=30), st.integers(0, 2**31))
@settings(max_examples=60, deadline=None)
def test_curve_windows_are_each_loops_wrapped_control_points(sizes, seed):
    """CurveSet pads every loop as P[N-1], P[0..N-1], P[0], P[1] in one gather: each
    segment's window is its four control points, indices taken modulo the loop."""
    from engine.core.curves import CurveSet

    rng = np.random.default_rng(seed)
    loops = [rng.normal(size=(n, 3)) for n in sizes]
    curves = CurveSet(loops, np.ones(len(loops)))
    for i, loop in enumerate(loops):
        n = len(loop)
        for seg in range(n):
            window = curves._windows[curves._padded_start[i] + seg]
            assert np.array_equal(window, loop[[(seg - 1) % n, seg, (seg + 1) % n,
                                                (seg + 2) % n]])
