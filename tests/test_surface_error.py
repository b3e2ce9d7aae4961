"""The levels of detail's geometry and the measured distance between a level and its mesh
(engine.core.simplify, engine.core.surface_error), against brute force and exact shapes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.core.mesh import MeshData
from engine.core.simplify import cluster_level, lod_chain
from engine.core.surface_error import SurfaceDistance, point_triangle_distance
from generator.registry import default_registry


def _dense(a, b, c, n=60):
    """Points of triangle (a, b, c) on a barycentric grid of n steps a side (edges included)."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    keep = i + j <= n
    u, v = i[keep] / n, j[keep] / n
    return a + u[:, None] * (b - a) + v[:, None] * (c - a)


coordinate = st.floats(-3, 3, allow_nan=False, width=32)
point = st.tuples(coordinate, coordinate, coordinate).map(np.array)


@settings(max_examples=150, deadline=None)
@given(point, point, point, point)
def test_point_triangle_distance_is_the_nearest_point_of_the_triangle(p, a, b, c):
    """Never more than the nearest of many points of the triangle, and no more than a grid
    step less (degenerate triangles too: hypothesis makes coincident and collinear corners)."""
    d = point_triangle_distance(p[None], a[None], b[None], c[None])[0]
    grid = _dense(a, b, c)
    nearest = np.sqrt(((grid - p) ** 2).sum(axis=1)).min()
    step = max(np.linalg.norm(b - a), np.linalg.norm(c - a), np.linalg.norm(c - b)) / 60
    assert np.isfinite(d)
    assert d <= nearest + 1e-9
    assert d >= nearest - step - 1e-9


def test_point_triangle_distance_cases():
    a, b, c = np.array([0.0, 0, 0]), np.array([2.0, 0, 0]), np.array([0.0, 2, 0])
    cases = [((0.5, 0.5, 3.0), 3.0),        # above the inside: the plane
             ((-3.0, -4.0, 0.0), 5.0),      # beyond corner a
             ((1.0, -2.0, 0.0), 2.0),       # beside edge ab
             ((2.0, 2.0, 0.0), np.sqrt(2))]  # beyond the hypotenuse
    for p, expected in cases:
        got = point_triangle_distance(np.array([p]), a[None], b[None], c[None])[0]
        assert got == pytest.approx(expected)
    # all corners one point: the distance to it; collinear corners: to the segment
    one = np.array([[1.0, 1.0, 1.0]])
    assert point_triangle_distance(np.array([[1.0, 1.0, 4.0]]), one, one, one)[0] == 3.0
    line = point_triangle_distance(np.array([[1.0, 3.0, 0.0]]), np.array([[0.0, 0, 0]]),
                                   np.array([[2.0, 0, 0]]), np.array([[4.0, 0, 0]]))[0]
    assert line == pytest.approx(3.0)


def _sphere(slices=32, stacks=16):
    return default_registry().get("sphere")(radius=1.0, slices=slices, stacks=stacks)


def test_a_level_that_is_its_mesh_measures_zero():
    mesh = _sphere(12, 6)
    identity = np.arange(mesh.vertex_count)
    assert SurfaceDistance(mesh, mesh, identity).measure() == pytest.approx(0.0, abs=1e-12)


def test_the_measured_distance_of_a_sphere_level_against_brute_force():
    """At least what brute force finds at the same samples (each sample's distance is an
    over-estimate), close to brute force over dense samples of both surfaces, and far under
    the vertices' move that bounds it."""
    mesh = _sphere()
    level = cluster_level(mesh, 6)
    measured = SurfaceDistance(mesh, level.mesh, level.cluster).measure()
    tri_m, tri_l = mesh.positions[mesh.indices], level.mesh.positions[level.mesh.indices]

    def to_surface(points, tris):
        best = np.full(len(points), np.inf)
        for t in tris:  # every point against every triangle
            d = point_triangle_distance(points, *(np.broadcast_to(t[k], points.shape)
                                                  for k in range(3)))
            best = np.minimum(best, d)
        return best

    rng = np.random.default_rng(2)

    def samples(tris, n):
        w = rng.dirichlet([1, 1, 1], n)
        pick = rng.integers(0, len(tris), n)
        return np.einsum("nk,nkc->nc", w, tris[pick])

    dense = max(to_surface(samples(tri_m, 3000), tri_l).max(),
                to_surface(samples(tri_l, 3000), tri_m).max())
    at_samples = to_surface(level.mesh.positions[np.unique(level.mesh.indices)], tri_m).max()
    assert measured >= at_samples - 1e-12
    assert 0.7 * dense <= measured <= 1.3 * dense
    assert measured < level.error / 4  # the bound: 0.24 for a measured 0.03


def test_stepping_in_slices_gives_the_whole_measurement():
    mesh = _sphere()
    level = cluster_level(mesh, 8)
    whole = SurfaceDistance(mesh, level.mesh, level.cluster)
    expected = whole.measure()
    assert whole.pairs_done == whole.pairs > 0
    for pairs in (1, 97, 5000):
        work, slices = SurfaceDistance(mesh, level.mesh, level.cluster), 0
        while True:
            before = work.pairs_done
            done = work.step(pairs)
            slices += 1
            assert work.pairs_done - before <= pairs + 256  # whole samples: one sample over
            if done:
                break
        assert work.value == expected
        assert slices >= whole.pairs // (pairs + 256)


def test_a_level_that_lost_part_of_the_surface_is_not_measured_small():
    """A cluster whose triangles all collapsed has nothing to measure its vertices against:
    the measurement says inf (the level keeps its bound), not a small number."""
    mesh = _sphere(12, 6)
    level = cluster_level(mesh, 4)
    tri = level.mesh.indices
    gone = tri[0, 0]  # take away every triangle of one of the level's vertices
    cut = MeshData(level.mesh.positions, tri[(tri != gone).all(axis=1)], level.mesh.normals,
                   level.mesh.texcoords)
    assert SurfaceDistance(mesh, cut, level.cluster).measure() == np.inf
    empty = MeshData(level.mesh.positions, np.zeros((0, 3), np.int64))
    assert SurfaceDistance(mesh, empty, level.cluster).measure() == np.inf


def test_levels_put_their_vertices_where_the_surfaces_meet():
    """The quadric places a box's level vertices on its faces, edges and corners, where the
    mean of a corner's vertices lies inside the box; a sphere's levels lie closer to it than
    the same clusters at their means; no vertex leaves the cell it is in."""
    box = default_registry().get("box")(length=2.0, divisions=4)
    level = cluster_level(box, 2)
    used = np.unique(level.mesh.indices)
    assert np.allclose(np.abs(level.mesh.positions[used]).max(axis=1), 1.0, atol=1e-9)
    assert SurfaceDistance(box, level.mesh, level.cluster).measure() < 1e-9
    mean = _means(box, level.cluster)
    assert (np.abs(mean[used]).max(axis=1) < 1 - 1e-3).any()

    sphere = _sphere()
    for cells in (8, 6, 4):
        level = cluster_level(sphere, cells)
        at_means = MeshData(_means(sphere, level.cluster), level.mesh.indices)
        placed = SurfaceDistance(sphere, level.mesh, level.cluster).measure()
        averaged = SurfaceDistance(sphere, at_means, level.cluster).measure()
        assert placed < 0.8 * averaged  # 0.021 against 0.031 at 8 cells, 0.046 / 0.096 at 4
        assert level.error <= np.sqrt(3) * 2.0 / cells  # a cell's diagonal, the sphere 2 wide


def _means(mesh, cluster):
    count = np.bincount(cluster)[:, None]
    return np.stack([np.bincount(cluster, mesh.positions[:, k]) for k in range(3)], 1) / count


def test_flat_and_degenerate_meshes_keep_finite_levels():
    """A plane's quadrics leave two directions free (the mean stays there), a mesh of
    slivers has no area at all: the levels are finite and on the plane."""
    plane = default_registry().get("plane")(length=4.0, divisions=16)
    for level in lod_chain(plane):
        assert np.isfinite(level.mesh.positions).all()
        assert np.abs(level.mesh.positions[:, 1]).max() <= 1e-12
    n = 400
    x = np.linspace(0, 1, n)
    line = np.stack([x, 2 * x, 3 * x], axis=1)
    slivers = MeshData(line, np.stack([np.arange(n - 2), np.arange(1, n - 1),
                                       np.arange(2, n)], axis=1))
    level = cluster_level(slivers, 4)
    assert np.isfinite(level.mesh.positions).all()


@pytest.mark.parametrize("scale", [1e300, 1e-300])
def test_levels_and_their_measure_do_not_depend_on_the_units(scale):
    """A mesh 1e300 or 1e-300 wide gets the same levels, bounds and measures, relative to its
    size, with no overflow or underflow on the way (no warning either)."""
    import warnings

    sphere = _sphere()
    big = MeshData(sphere.positions * scale, sphere.indices, sphere.normals, sphere.texcoords)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        scaled = lod_chain(big)
        measures = [SurfaceDistance(big, level.mesh, level.cluster).measure() / scale
                    for level in scaled]
    unit = lod_chain(sphere)
    assert [level.mesh.triangle_count for level in scaled] == [
        level.mesh.triangle_count for level in unit]
    for level, one, measure in zip(scaled, unit, measures):
        assert level.error / scale == pytest.approx(one.error, rel=0.1)
        assert measure == pytest.approx(SurfaceDistance(sphere, one.mesh, one.cluster).measure(),
                                        rel=0.1)
