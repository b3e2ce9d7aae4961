"""Numerical stress tests of the kernels (engine/core, the Bezier generator): degenerate and
extreme input gives finite, defined, precise results.  docs/NUMERICS.md lists what each test
guarantees; tests/test_stress_scenes.py and tests/test_stress_worlds.py check the same end to end.

Exact references are rational arithmetic (fractions.Fraction) on the same float64 inputs, so a
test measures the kernel's rounding and nothing else.
"""

from __future__ import annotations

import math
import re
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.core.camera import look_at
from engine.core.curves import CurveSet, phases
from engine.core.normals import vertex_normals
from engine.core.transforms import cofactor3
from generator.registry import default_registry

EPS = np.finfo(np.float64).eps


def _angle(a, b) -> np.ndarray:
    """Angles in radians between rows of unit vectors (atan2: accurate for tiny angles too)."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))


def _exact_cross(p0, p1, p2) -> np.ndarray:
    """The cross product (p1 - p0) x (p2 - p0) of float64 points in rational arithmetic, as the
    nearest float64 unit vector (and its exact length as a float)."""
    a = [Fraction(float(x)) - Fraction(float(y)) for x, y in zip(p1, p0)]
    b = [Fraction(float(x)) - Fraction(float(y)) for x, y in zip(p2, p0)]
    c = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    big = max(abs(x) for x in c)
    v = np.array([float(x / big) for x in c]) if big else np.zeros(3)
    return v / np.linalg.norm(v) if big else v


def _rotation(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


# --------------------------------------------------------------------------- vertex normals


@pytest.mark.parametrize("height", [1e-3, 1e-6, 1e-9, 1e-12, 1e-13])
@pytest.mark.parametrize("seed", [None, 1, 2])
@pytest.mark.parametrize("offset", [0.0, 1e3])
def test_sliver_normals_match_the_exact_cross_product(height, seed, offset):
    """A triangle of base 1 and height h: its normal, against the exact one of the same float
    inputs, is good to ~1e-16 / sin(angle) -- the cross product's own rounding, no worse.  Before,
    a sliver below h ~ 1e-12 fell back to +Y (90 degrees off): the zero-length test was relative
    to the mesh's size, not to the triangle."""
    base = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, height, 0.0]])
    p = base if seed is None else base @ _rotation(seed).T
    p = p + offset
    n = vertex_normals(p, [[0, 1, 2]])
    exact = _exact_cross(*p)
    sine = 2 * height / (1.0 * math.hypot(0.5, height))  # |e1 x e2| / (|e1| |e2|)
    bound = 64 * EPS / sine * (1 + offset)  # subtracting coordinates near `offset` rounds too
    assert _angle(n, exact).max() <= max(bound, 1e-15)
    if seed is None and offset == 0.0:
        assert np.array_equal(n, np.tile([0.0, 0.0, 1.0], (3, 1)))


def _heron_area(p) -> float:
    a, b, c = sorted((np.linalg.norm(p[i] - p[(i + 1) % 3]) for i in range(3)))
    s = (a + b + c) / 2
    return math.sqrt(max(s * (s - a) * (s - b) * (s - c), 0.0))


def test_area_weighting_is_the_cross_product_not_herons_formula():
    """Vertex 0 is shared by a sliver (area 5e-10, normal +Z) and a right triangle turned away
    (area 0.5, normal +X): the normal is the exact area-weighted sum.  Heron's formula gives the
    sliver no area at all (its half-perimeter minus the long side cancels to 0)."""
    sliver = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1e-9, 0.0]])
    other = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    p = np.concatenate([sliver, other[1:]])
    n = vertex_normals(p, [[0, 1, 2], [0, 3, 4]])
    # exact: 2 A1 (0, 0, 1) + 2 A2 (1, 0, 0) with 2 A1 = 1e-9 and 2 A2 = 1
    want = np.array([1.0, 0.0, 1e-9]) / math.hypot(1.0, 1e-9)
    assert _angle(n[0], want)[0] < 1e-15
    assert np.allclose(n[1], [0, 0, 1]) and np.allclose(n[3], [1, 0, 0])
    assert _heron_area(sliver) == 0.0  # exact: 5e-10


def test_small_detail_of_a_large_mesh_keeps_its_normal():
    """A 1e-4 triangle in a mesh 1e3 wide (a rivet on a ship): before, the zero-length threshold
    scaled with the whole mesh's size and the detail's normal fell back to +Y."""
    p = np.array([[0, 0, 0], [1e3, 0, 0], [0, 1e3, 0],
                  [5, 5, 5], [5, 5, 5 + 1e-4], [5 + 1e-4, 5, 5.0]])
    n = vertex_normals(p, [[0, 1, 2], [3, 4, 5]])
    assert np.allclose(n[:3], [0, 0, 1]) and np.allclose(n[3:], [0, 1, 0], atol=1e-9, rtol=0)
    p[3:, 1] -= 2.0  # the same detail facing -Y
    p[3:, 2] -= 0.0
    q = p[[0, 1, 2, 3, 5, 4]]
    n = vertex_normals(q, [[0, 1, 2], [3, 4, 5]])
    assert np.allclose(n[3:], [0, -1, 0], atol=1e-9, rtol=0)


_coord = st.integers(-6, 6)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(_coord, _coord, _coord), min_size=3, max_size=12),
       st.lists(st.tuples(st.integers(0, 11), st.integers(0, 11), st.integers(0, 11)),
                min_size=1, max_size=20),
       st.integers(0, 3))
def test_vertex_normals_of_any_mesh_are_exact_sums_or_up(points, faces, extra):
    """Random meshes on an integer grid (so the exact answer is known): repeated indices,
    coincident and collinear corners, duplicate vertices, opposite faces that cancel, unused
    vertices.  Each vertex gets the normalised sum of its faces' cross products exactly, or +Y
    where that sum is zero (no usable face, or faces that cancel); never NaN."""
    p = np.array(points + [points[0]] * extra, dtype=np.float64)  # duplicates of vertex 0
    f = np.array([[i % len(p) for i in face] for face in faces], dtype=np.int64)
    f = np.concatenate([f, f[:1, ::-1]])  # and a face seen from both sides
    n = vertex_normals(p, f)
    assert np.isfinite(n).all() and np.allclose(np.linalg.norm(n, axis=1), 1.0)
    e1, e2 = p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]]
    cross = np.cross(e1, e2)  # exact: small integers
    total = np.zeros_like(p)
    for face, c in zip(f, cross):
        for v in face:
            total[v] += c
    length = np.linalg.norm(total, axis=1)
    summed = length > 0
    assert np.allclose(n[summed], total[summed] / length[summed, None], atol=1e-12, rtol=0)
    assert np.array_equal(n[~summed], np.tile([0.0, 1.0, 0.0], (int((~summed).sum()), 1)))


def test_two_sided_sheet_and_isolated_vertices_fall_back_to_up():
    """A quad with a back face on the same four vertices: the sums cancel (up to rounding) and
    the vertices get +Y, not a direction made of rounding noise; unused vertices get +Y too."""
    p = np.array([[0.1, 0.2, 0.3], [1.3, 0.2, 0.31], [1.3, 1.7, 0.29], [0.1, 1.7, 0.3],
                  [9.0, 9.0, 9.0]])
    front = np.array([[0, 1, 2], [0, 2, 3]])
    back = np.array([[1, 0, 2], [2, 0, 3]])  # reversed, other corners first: other rounding
    n = vertex_normals(p, np.concatenate([front, back]))
    assert np.array_equal(n, np.tile([0.0, 1.0, 0.0], (5, 1)))


# --------------------------------------------------------------------------- normal matrices


def _rot(seed: int) -> np.ndarray:
    return _rotation(seed)


@pytest.mark.parametrize("scale", [1e-200, 1e-9, 1e-6, 1.0, 1e6, 1e20, 1e200])
def test_normal_matrices_hold_any_scale_in_float32(scale):
    """The cofactor matrix grows as scale**2: before, a model scaled by 1e-6 had normals of
    length 1e-12 (treated as zero by the shading: unlit) and one scaled by 1e20 had inf.  Now
    every normal matrix has unit size and the direction and sign of det(M) inverse(M)^T."""
    m = np.stack([_rot(k) @ np.diag([1.0, 2.0, -0.5]) @ _rot(k + 7) * scale for k in range(4)])
    c = cofactor3(m)
    assert np.isfinite(c).all()
    assert np.allclose(np.linalg.norm(c.reshape(-1, 9), axis=1), 1.0)
    c32 = c.astype(np.float32)
    assert np.isfinite(c32).all() and (np.abs(c32).max(axis=(1, 2)) > 0.1).all()
    unit = m / scale
    ref = np.linalg.det(unit)[:, None, None] * np.linalg.inv(unit).transpose(0, 2, 1)
    ref /= np.linalg.norm(ref.reshape(-1, 9), axis=1)[:, None, None]
    assert np.allclose(c, ref, atol=1e-12, rtol=0)


def test_normal_matrices_of_zero_and_negative_scales():
    """scale 0 gives zero normals (the shading's fallback); a flattening scale (1, 0, 1) turns
    every normal into +-Y, the flattened sheet's own normal; a mirror has det(M) inverse(M)^T,
    flipped by its negative determinant (the backends' convention, with the winding flipped)."""
    cases = np.array([np.zeros((3, 3)), np.diag([1.0, 0.0, 1.0]), np.diag([0.0, 0.0, 3.0]),
                      np.diag([-1.0, 1.0, 1.0]), np.diag([-2.0, -3.0, -4.0])])
    c = cofactor3(cases)
    assert np.isfinite(c).all()
    assert not c[0].any() and not c[2].any()  # rank < 2: no plane left, no normal
    normals = np.random.default_rng(0).normal(size=(50, 3))
    flat = normals @ c[1].T
    assert np.allclose(flat[:, [0, 2]], 0.0) and (np.abs(flat[:, 1]) > 0).all()
    assert np.allclose(c[3], np.diag([1.0, -1.0, -1.0]) / math.sqrt(3))
    assert np.allclose(c[4], np.diag([12.0, 8.0, 6.0]) / math.sqrt(244))  # det -24 x (-1/2, ..)
    assert np.isnan(cofactor3(np.full((1, 3, 3), np.nan))).all()  # NaN in, NaN out (no raise)


# --------------------------------------------------------------------------- Bezier patches


def _patch_file(tmp_path, control: np.ndarray, name="p.patch") -> str:
    control = np.asarray(control, np.float64).reshape(-1, 16, 3)
    lines = [str(len(control))]
    lines += [", ".join(str(16 * k + i) for i in range(16)) for k in range(len(control))]
    lines.append(str(16 * len(control)))
    lines += [", ".join(repr(float(c)) for c in point) for point in control.reshape(-1, 3)]
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def dome(edge: int = 0) -> np.ndarray:
    """A quarter dome whose u = 0 row collapses to the apex (0, 0, 1), turned so that the
    collapsed edge is edge 0 (u = 0), 1 (u = 1), 2 (v = 0) or 3 (v = 1)."""
    a = np.linspace(0, np.pi / 2, 4)
    c = np.zeros((4, 4, 3))
    for row, radius in enumerate([0.0, 0.6, 0.9, 1.0]):
        c[row] = np.stack([radius * np.cos(a), radius * np.sin(a), np.full(4, 1.0 - radius**2)], 1)
    return [c, c[::-1, ::-1], c.transpose(1, 0, 2)[::-1], c.transpose(1, 0, 2)[:, ::-1]][edge]


def _patch(tmp_path, control, tessellation):
    return default_registry().get("patch")(patch_file=_patch_file(tmp_path, control),
                                           tessellation=tessellation)


@pytest.mark.parametrize("edge", [0, 1, 2, 3])
@pytest.mark.parametrize("tessellation", [7, 10])
def test_collapsed_edges_keep_their_limit_normal_far_from_the_origin(tmp_path, edge, tessellation):
    """Each of the four edges collapsed to a point, and the patch moved to 1e5 and 1e7: the
    normals are those at the origin (the apex's limit normal included).  Before, derivatives
    came from the absolute control points: rounding of size 1e-16 x 1e7 survived the collapsed
    edge's cancellation and the apex normals were 70-120 degrees off at 1e5 (tessellations
    whose samples are not dyadic)."""
    c = dome(edge)
    here = _patch(tmp_path, c, tessellation)
    apex = np.all(np.isclose(here.positions, [0, 0, 1], atol=1e-12), axis=1)
    assert apex.sum() == tessellation + 1
    assert np.isfinite(here.normals).all() and (np.abs(here.normals[apex, 2]) > 0.8).all()
    for offset in (1e5, 1e7):
        far = _patch(tmp_path, c + offset, tessellation)
        assert _angle(far.normals, here.normals).max() < 1e-6, offset


@pytest.mark.parametrize("offset", [0.0, 1e7])
def test_patches_collapsed_to_a_line_or_a_point_are_finite(tmp_path, offset):
    """No regular sample at all (every N = P_v x P_u vanishes, to all orders): +Y, finite."""
    line = np.zeros((4, 4, 3))
    line[..., 0] = np.linspace(0, 1, 4)[None, :]  # every row the same segment: a line
    point = np.full((4, 4, 3), 0.25)
    for control in (line, point):
        m = _patch(tmp_path, control + offset, 5)
        assert np.isfinite(m.normals).all() and np.isfinite(m.positions).all()
        assert np.allclose(m.normals, [0, 1, 0])


# --------------------------------------------------------------------------- phases at long times


_PERIODS = np.array([1e-3, 3e-3, 0.0123, 0.1, 1 / 3, 7.0, 10.0, 86400.0, 3.15576e7])


def _exact_phase(t: float, period: float) -> Fraction:
    x = Fraction(t) / Fraction(period)
    return x - math.floor(x)


def _turn_error(got: float, exact: Fraction) -> float:
    e = abs(Fraction(got) - exact)
    return float(min(e, 1 - e))  # phases are on a circle


@pytest.mark.parametrize("t", [1e7, 1e7 + 1 / 60, 1e7 + 0.123456, 3.14159e7, 1e9, -1e7 - 0.3])
def test_phases_are_exact_at_long_times(t):
    """(t mod period) / period against the exact rational value: within 2 roundings of the result
    (1e-16 of a turn).  Before, ``x - floor(x)`` of the rounded t / period lost 2e-7 of a turn
    at t = 1e7 for a 3 ms period (1e-5 at t = 1e9)."""
    got = phases(t, _PERIODS)
    assert ((got >= 0) & (got < 1)).all()
    errors = [_turn_error(g, _exact_phase(t, p)) for g, p in zip(got.tolist(), _PERIODS.tolist())]
    assert max(errors) <= 2 * EPS, errors


def test_phases_at_short_times_and_their_steps():
    """Short times keep the fast path (x - floor(x), good to 1e-10 of a turn); at any time the
    step from t to t + 1/60 is (1/60) / period mod 1, as at t = 0."""
    for t in (0.0, 1e-3, 5.0, 100.0, -5.5):
        got = phases(t, _PERIODS)
        assert max(_turn_error(g, _exact_phase(t, p))
                   for g, p in zip(got.tolist(), _PERIODS.tolist())) < 1e-10
    for t in (0.0, 1e7, 1e9):
        t1 = t + 1 / 60
        step = (phases(t1, _PERIODS) - phases(t, _PERIODS)) % 1.0
        exact = [float(_exact_phase(t1 - t, p)) for p in _PERIODS.tolist()]  # t1 - t is exact
        assert np.allclose(step, exact, atol=1e-12, rtol=0)


def test_phases_of_absurd_times_and_periods_are_finite():
    """No overflow warning, no NaN: phases in [0, 1) for t up to 1e300 and periods from 1e-300
    to 1.7e308 (found by the scene fuzz test: a period of 1e308 overflowed the switch test)."""
    periods = np.concatenate([_PERIODS, [1e-300, 1e300, 1.7e308]])
    with np.errstate(all="raise", under="ignore"):
        for t in (0.0, 5.0, 1e7, 1e20, -1e20, 1e300, -1e300):
            got = phases(t, periods)
            assert np.isfinite(got).all() and ((got >= 0) & (got < 1)).all()


# --------------------------------------------------------------------------- look_at


_DEGENERATE_VIEWS = [
    # eye, target, up, a step of the eye that makes it regular
    ((0, 8, 0), (0, 0, 0), (0, 1, 0), (0, 0, 1e-9)),       # straight down, up +Y
    ((0, -8, 0), (0, 0, 0), (0, 1, 0), (0, 0, 1e-9)),      # straight up
    ((0, 8, 0), (0, 0, 0), (0, -2, 0), (0, 0, 1e-9)),      # up -Y, not unit
    ((0, 0, 8), (0, 0, 0), (0, 0, 1), (1e-9, 0, 0)),       # along Z
    ((-5, 0, 0), (0, 0, 0), (3, 0, 0), (0, 0, 1e-9)),      # along X
    ((3, 3, 3), (0, 0, 0), (1, 1, 1), (0, 0, 1e-9)),       # a diagonal
    ((1e7, 1e7 + 8, -1e7), (1e7, 1e7, -1e7), (0, 1, 0), (0, 0, 1e-6)),  # far away
]


@pytest.mark.parametrize("eye, target, up, step", _DEGENERATE_VIEWS)
def test_up_parallel_to_the_view_gives_the_limit_of_its_neighbours(eye, target, up, step):
    """Documented fallback (engine.core.camera.look_at): the view as the eye moves a vanishing
    step towards +Z (+X for views along Z).  So a camera straight above its target shows -Z at
    the top, like one at z = 0.001 (before: +X, a quarter turn from all its neighbours)."""
    view = look_at(eye, target, up)
    near = look_at(np.add(eye, step), target, up)
    r = view[:3, :3]
    assert np.isfinite(view).all()
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-15, rtol=0)
    assert np.linalg.det(r) == pytest.approx(1.0)
    assert np.allclose(view[:3, :3], near[:3, :3], atol=1e-6, rtol=0)
    if eye == (0, 8, 0) and up == (0, 1, 0):
        assert np.allclose(r[1], [0, 0, -1])  # the screen's up is -Z


def test_eye_on_its_target_looks_down_minus_z():
    view = look_at([1.0, 2.0, 3.0], [1.0, 2.0, 3.0])
    assert np.allclose(view[:3, :3], np.eye(3)) and np.allclose(view[:3, 3], [-1, -2, -3])
    # with an up along -Z as well: both fallbacks at once, still a rotation
    r = look_at([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [0, 0, 1])[:3, :3]
    assert np.allclose(r @ r.T, np.eye(3)) and np.allclose(r[2], [0, 0, 1])
    assert np.allclose(look_at([0, 0, 5], [0, 0, 0], [0, 0, 0]), look_at([0, 0, 5], [0, 0, 0]))


# --------------------------------------------------------------------------- aligned frames


def _circle(start: int = 0) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, 9)[:-1]
    c = np.stack([4 * np.cos(a), 4 * np.sin(a), np.zeros_like(a)], 1)
    return np.roll(c, -start, axis=0)


_LOOPS = {
    "all points equal": np.full((5, 3), 2.0),
    "repeated points, flat": np.array([[0, 0, 0], [0, 0, 0], [1, 0, 0], [1, 0, 0], [0, 0, 1.0]]),
    "repeated points, vertical": np.array([[0, 0, 0], [0, 0, 0], [0, 5, 0], [0, 10, 0],
                                           [0, 10, 0], [1, 5, 0.0]]),
    "a vertical line": np.array([[0, 0, 0], [0, 1, 0], [0, 2, 0], [0, 1, 0.0]]),
    "vertical circle, tangent +Y at t = 0": _circle(0),
    "vertical circle, tangent -X at t = 0": _circle(2),
}


@pytest.mark.parametrize("name", list(_LOOPS))
def test_aligned_frames_of_degenerate_loops_are_rotations(name):
    """align="true" on loops with repeated points (zero tangent) and with tangents parallel to
    the up vector: every frame is a finite rotation (orthonormal, det +1), and at t = 1e7 + s
    the frame of t = s (period 10: 1e7 is a whole number of turns)."""
    curves = CurveSet([_LOOPS[name]], [10.0])
    curves.prepare_frames(np.array([0]))
    ts = np.linspace(0, 10, 401)
    frames = []
    for t in ts:
        _, deriv = curves.evaluate(t)
        r = curves.aligned_rotations(t, deriv)[0]
        assert np.isfinite(r).all()
        assert np.allclose(r.T @ r, np.eye(3), atol=1e-12, rtol=0)
        assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-12)
        frames.append(r)
    for t, r in zip(ts[::40], frames[::40]):
        _, deriv = curves.evaluate(1e7 + t)
        assert np.allclose(curves.aligned_rotations(1e7 + t, deriv)[0], r, atol=1e-7, rtol=0)
    if name.startswith("vertical circle"):  # smooth where the tangent passes through +-Y
        jumps = np.abs(np.diff(np.array(frames), axis=0)).max()
        assert jumps < 0.1


# --------------------------------------------------------------------------- the document


def test_every_stress_test_is_listed_in_docs_numerics():
    """docs/NUMERICS.md names each test of the three stress files, and nothing else."""
    root = Path(__file__).resolve().parents[1]
    listed = set(re.findall(r"`(test_\w+)`", (root / "docs" / "NUMERICS.md").read_text()))
    defined = set()
    for name in ("test_stress_numerics.py", "test_stress_scenes.py", "test_stress_worlds.py"):
        defined |= set(re.findall(r"^def (test_\w+)", (root / "tests" / name).read_text(), re.M))
    assert defined - listed == set(), "not in docs/NUMERICS.md"
    assert listed - defined == set(), "in docs/NUMERICS.md but not a stress test"
