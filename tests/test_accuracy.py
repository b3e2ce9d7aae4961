"""Accuracy of the tessellated primitives against their exact surfaces (generator.accuracy).

The bounds are convergence orders and closed forms, not snapshots: chord and area errors of the
curved primitives fall as O(1/n^2), flat ones are exact, vertex normals are the analytic ones,
and the teapot's midpoint error falls by ~4 per doubling of the tessellation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from engine.core.mesh import MeshData
from engine.core.tolerances import UNIT_ATOL
from engine.io.patch_file import read_patch
from generator.accuracy import (analytic_errors, angle_deg, measure, patch_midpoint_error,
                                patch_normals, surface_area, triangle_areas)
from generator.primitives import bezier_patches, cone, sphere
from plugins.ring import ring

#: Vertex normals are computed from closed forms: only rounding separates them from exact.
VERTEX_DEG = 1e-9

SMOOTH = {
    "sphere": lambda n: dict(radius=1.0, slices=n, stacks=n),
    "cone": lambda n: dict(radius=1.0, height=2.0, slices=n, stacks=n),
    "cylinder": lambda n: dict(radius=1.0, height=2.0, slices=n, stacks=n, multi_textured=False),
    "torus": lambda n: dict(major_radius=1.0, minor_radius=0.25, slices=n, sides=n),
}


def test_triangle_areas_and_surface_area():
    mesh = MeshData([[0, 0, 0], [3, 0, 0], [0, 4, 0], [6, 0, 0]], [[0, 1, 2], [0, 1, 3]])
    assert triangle_areas(mesh) == pytest.approx([6.0, 0.0])
    assert surface_area(mesh) == pytest.approx(6.0)


def test_angle_keeps_tiny_angles():
    a, b = np.array([[1.0, 0, 0]]), np.array([[1.0, 1e-10, 0]])
    assert angle_deg(a, b)[0] == pytest.approx(math.degrees(1e-10), rel=1e-6)
    assert angle_deg(a, -a)[0] == pytest.approx(180.0)


@pytest.mark.parametrize("name", sorted(SMOOTH))
def test_curved_primitives_converge_as_one_over_n_squared(name):
    rows = {n: measure(name, **SMOOTH[name](n)) for n in (8, 16, 32, 64)}
    area = [abs(rows[n]["area_rel_err"]) for n in (8, 16, 32, 64)]
    pos = [rows[n]["pos_err"] for n in (8, 16, 32, 64)]
    assert all(rows[n]["area_rel_err"] < 0 for n in rows)  # inscribed: always a little smaller
    assert area[-1] < 0.01
    assert area == sorted(area, reverse=True) and pos == sorted(pos, reverse=True)
    assert 3.0 < area[2] / area[3] < 5.0
    assert 3.0 < pos[2] / pos[3] < 5.0


def test_sphere_bounds():
    m64 = measure("sphere", **SMOOTH["sphere"](64))
    assert abs(m64["area_rel_err"]) < 0.01
    # An equator edge's midpoint is 1 - cos(pi/n) inside; centroids are deeper, but not twice.
    assert 1 - math.cos(math.pi / 64) <= m64["pos_err"] < 2 * (1 - math.cos(math.pi / 64))
    assert m64["normal_err_deg"] < VERTEX_DEG  # interpolated normals stay radial by symmetry


@pytest.mark.parametrize("n", [3, 7, 64])
def test_cylinder_matches_the_inscribed_prism_exactly(n):
    m = measure("cylinder", radius=1.0, height=2.0, slices=n, stacks=2, multi_textured=False)
    prism = 2 * (n / 2 * math.sin(2 * math.pi / n)) + n * 2 * math.sin(math.pi / n) * 2.0
    exact = 2 * math.pi * (1.0 + 2.0)
    assert m["area_rel_err"] == pytest.approx((prism - exact) / exact, abs=1e-12)
    assert m["pos_err"] == pytest.approx(1 - math.cos(math.pi / n), rel=1e-9)  # a side sagitta


def test_interpolated_normal_errors():
    torus = [measure("torus", **SMOOTH["torus"](n))["normal_err_deg"] for n in (32, 64)]
    assert 3.0 < torus[0] / torus[1] < 5.0
    # The cone's worst is the row next to the apex, where a triangle's centroid and its normals'
    # mean point to different azimuths: first order in the slice angle, but small.
    assert measure("cone", **SMOOTH["cone"](64))["normal_err_deg"] < 0.5
    assert measure("cylinder", **SMOOTH["cylinder"](16))["normal_err_deg"] < VERTEX_DEG


@pytest.mark.parametrize("name,params", [
    ("plane", dict(length=2.0, divisions=1)), ("plane", dict(length=3.0, divisions=7)),
    ("box", dict(length=2.0, divisions=1, multi_textured=False)),
    ("box", dict(length=0.5, divisions=5, multi_textured=True)),
])
def test_flat_primitives_are_exact(name, params):
    m = measure(name, **params)
    assert abs(m["area_rel_err"]) < 1e-12
    assert m["pos_err"] < 1e-12
    assert m["normal_err_deg"] < VERTEX_DEG and m["vertex_normal_err_deg"] < VERTEX_DEG


@pytest.mark.parametrize("name", sorted(SMOOTH))
@pytest.mark.parametrize("n", [3, 5, 17])
def test_vertex_normals_are_unit_and_exact(name, n):
    m = measure(name, **SMOOTH[name](n))
    assert m["unit_err"] < UNIT_ATOL
    assert m["vertex_normal_err_deg"] < VERTEX_DEG


def test_metrics_catch_a_wrong_vertex():
    params = SMOOTH["sphere"](16)
    good = sphere(**params)
    normals, positions = good.normals.copy(), good.positions.copy()
    normals[40] *= -1
    positions[41] *= 1.1
    bad = MeshData(positions, good.indices, normals, good.texcoords)
    errors = analytic_errors("sphere", bad, params)
    assert errors["vertex_normal_err_deg"] == pytest.approx(180.0)
    assert errors["pos_err"] > 0.03


def test_cone_apex_normals_are_compared_at_the_slice_middle():
    params = dict(radius=1.0, height=1.0, slices=6, stacks=1)
    good = cone(**params)
    assert analytic_errors("cone", good, params)["vertex_normal_err_deg"] < VERTEX_DEG
    normals = good.normals.copy()
    apex = np.flatnonzero(np.isclose(good.positions[:, 1], 1.0))
    assert len(apex) == 6
    a = np.arange(6) * 2 * np.pi / 6  # the slice's start angle instead of its middle
    normals[apex] = np.stack([np.cos(a), np.ones(6), np.sin(a)], 1) / math.sqrt(2)
    shifted = MeshData(good.positions, good.indices, normals, good.texcoords)
    assert analytic_errors("cone", shifted, params)["vertex_normal_err_deg"] > 10.0


@pytest.mark.parametrize("prim,params,checked", [
    ("gear", dict(major=1.0, minor=0.4, tooth_height=0.2, height=0.5, teeth=9, stacks=2), True),
    (ring, dict(inner_radius=0.5, outer_radius=1.0, slices=12), True),
    ("mobiusStrip", dict(radius=1.0, width=0.5, twists=1, slices=16, stacks=3), False),
    ("kleinBottle", dict(radius=1.0, slices=12, stacks=10), False),
])
def test_other_primitives_report_size_and_normals(prim, params, checked):
    m = measure(prim, **params)
    assert m["time_s"] > 0 and m["vertices"] > 0 and m["triangles"] > 0
    assert m["pos_err"] is None and m["area_rel_err"] is None and m["normal_err_deg"] is None
    assert m["unit_err"] < UNIT_ATOL
    if checked:
        assert m["vertex_normal_err_deg"] < VERTEX_DEG
    else:
        assert m["vertex_normal_err_deg"] is None


def _parabolic_patch():
    """P(u, v) = (u, v, u^2) as one bicubic patch (u^2 has Bernstein coefficients 0, 0, 1/3, 1)."""
    a, b = np.meshgrid(np.arange(4), np.arange(4), indexing="ij")
    return np.stack([a / 3, b / 3, np.array([0, 0, 1 / 3, 1])[a]], axis=-1)[None].astype(float)


@pytest.mark.parametrize("n", [1, 3, 8])
def test_midpoint_error_of_a_parabola_is_h_squared_over_four(n):
    # ((i + 1/2) h)^2 - (i^2 + (i + 1)^2) h^2 / 2 = -h^2 / 4 on every cell
    assert patch_midpoint_error(_parabolic_patch(), n) == pytest.approx(0.25 / n**2, rel=1e-12)
    flat = _parabolic_patch()
    flat[..., 2] = 0.0
    assert patch_midpoint_error(flat, n) < 1e-15


def test_teapot_converges_as_one_over_t_squared(teapot):
    if not teapot.is_file():
        pytest.skip(f"teapot patch file not found at {teapot}")
    control = read_patch(teapot).control
    errors = {n: patch_midpoint_error(control, n) for n in (4, 8, 16, 32)}
    for n in (8, 16, 32):
        assert 3.0 < errors[n // 2] / errors[n] < 5.0
    m = measure("patch", patch_file=str(teapot), tessellation=8)
    assert m["pos_err"] == pytest.approx(errors[8], rel=1e-12)  # the mesh is the exact grid
    assert m["vertex_normal_err_deg"] < 1e-4  # limit normals at the lid and bottom centres
    mesh = bezier_patches(patch_file=str(teapot), tessellation=8)
    t = np.arange(9) / 8
    exact = patch_normals(control, t, t).reshape(-1, 3)
    regular = np.linalg.norm(exact, axis=1) > 1e-6
    assert angle_deg(mesh.normals[regular], exact[regular]).max() < VERTEX_DEG
