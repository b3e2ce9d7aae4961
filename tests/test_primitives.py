"""Every primitive: well-formed, oriented, analytic normals, and the original's conventions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from generator.registry import default_registry
from tests.meshcheck import degenerate_count, signed_volume, winding_agrees

REGISTRY = default_registry()

SMALL = {
    "plane": dict(length=2.0, divisions=3),
    "box": dict(length=2.0, divisions=3, multi_textured=False),
    "sphere": dict(radius=1.5, slices=12, stacks=7),
    "cone": dict(radius=1.0, height=2.0, slices=9, stacks=3),
    "cylinder": dict(radius=1.0, height=2.0, slices=10, stacks=3, multi_textured=True),
    "torus": dict(major_radius=2.0, minor_radius=0.5, slices=12, sides=8),
    "mobiusStrip": dict(radius=3.0, width=1.0, twists=1, slices=32, stacks=5),
    "kleinBottle": dict(radius=1.0, slices=16, stacks=16),
    "gear": dict(major=2.5, minor=1.0, tooth_height=0.5, height=1.0, teeth=10, stacks=2),
    "ring": dict(inner_radius=1.2, outer_radius=2.0, slices=24),
}


def make(name, **params):
    return REGISTRY.get(name)(**params)


@pytest.fixture(params=sorted(SMALL))
def any_mesh(request):
    return request.param, make(request.param, **SMALL[request.param])


def test_every_builtin_and_plugin_is_covered():
    assert set(SMALL) | {"patch"} <= {p.name for p in REGISTRY}


def test_attributes_are_complete_finite_and_unit(any_mesh):
    name, mesh = any_mesh
    for arr in (mesh.positions, mesh.normals, mesh.texcoords):
        assert arr is not None and np.isfinite(arr).all(), name
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-6), name
    assert mesh.texcoords.min() >= -1e-12 and mesh.texcoords.max() <= 1 + 1e-12, name


def test_triangles_wind_towards_their_normals(any_mesh):
    name, mesh = any_mesh
    agrees = winding_agrees(mesh)
    assert agrees.size > 0 and agrees.all(), f"{name}: {np.count_nonzero(~agrees)} faces wrong"


def test_no_degenerate_triangles(any_mesh):
    name, mesh = any_mesh
    assert degenerate_count(mesh) == 0, name


def test_indexed_not_a_soup(any_mesh):
    name, mesh = any_mesh
    rows = np.hstack([mesh.positions, mesh.texcoords, mesh.normals]).round(12)
    assert len(np.unique(rows, axis=0)) == mesh.vertex_count, f"{name} has duplicate vertices"
    uses = np.bincount(mesh.indices.ravel(), minlength=mesh.vertex_count)
    assert uses.min() >= 1, f"{name} has unused vertices"
    assert uses.mean() > 2.5, f"{name} looks like a triangle soup"


@pytest.mark.parametrize(
    "name, params, volume",
    [
        ("sphere", dict(radius=1.0, slices=128, stacks=64), 4 / 3 * math.pi),
        ("box", dict(length=2.0, divisions=2, multi_textured=False), 8.0),
        ("cone", dict(radius=1.0, height=3.0, slices=256, stacks=2), math.pi),
        ("cylinder", dict(radius=1.0, height=2.0, slices=256, stacks=1, multi_textured=False),
         2 * math.pi),
        ("torus", dict(major_radius=2.0, minor_radius=0.5, slices=128, sides=64),
         2 * math.pi**2 * 2.0 * 0.25),
    ],
)
def test_closed_surfaces_enclose_their_volume(name, params, volume):
    assert signed_volume(make(name, **params)) == pytest.approx(volume, rel=5e-3)


def test_gear_is_closed_and_outward():
    g = make("gear", **SMALL["gear"])
    r_out, r_in, h = 3.0, 1.0, 1.0
    vol = signed_volume(g)
    assert 0 < vol and math.pi * (2.5**2 - r_in**2) * h < vol < math.pi * (r_out**2 - r_in**2) * h


# --------------------------------------------------------------------------- conventions


def test_plane_layout():
    m = make("plane", length=4.0, divisions=2)
    assert np.allclose(m.positions[:, 1], 0) and np.allclose(m.normals, [0, 1, 0])
    corner = np.flatnonzero(np.all(np.isclose(m.positions, [2.0, 0.0, -2.0]), axis=1))
    assert np.allclose(m.texcoords[corner], [[1.0, 1.0]])  # s along +X, t along -Z
    original = make("plane", length=4.0, divisions=2, uv="original")
    assert np.allclose(original.texcoords[corner], [[0.0, 1.0]])  # s along +Z, t along +X


def test_box_single_texture_shows_whole_image_on_every_face():
    m = make("box", length=2.0, divisions=2, multi_textured=False)
    for normal in np.vstack([np.eye(3), -np.eye(3)]):
        face = np.all(np.isclose(m.normals, normal), axis=1)
        uv = m.texcoords[face]
        assert np.allclose(uv.min(axis=0), 0) and np.allclose(uv.max(axis=0), 1)
    corner = np.all(np.isclose(m.positions, 1.0), axis=1)  # (1, 1, 1): top right of the front
    for normal, uv in (((0, 0, 1), (1, 1)), ((1, 0, 0), (0, 1)), ((0, 1, 0), (1, 0))):
        on = corner & np.all(np.isclose(m.normals, normal), axis=1)
        assert np.allclose(m.texcoords[on], [uv]), normal


def test_box_multi_texture_cross_layout():
    m = make("box", length=2.0, divisions=3, multi_textured=True)
    expected = {  # normal -> (s range, t range) of its cell in the 4 x 3 cross
        (0, 0, 1): (0.25, 1 / 3), (0, 0, -1): (0.75, 1 / 3), (1, 0, 0): (0.5, 1 / 3),
        (-1, 0, 0): (0.0, 1 / 3), (0, 1, 0): (0.25, 2 / 3), (0, -1, 0): (0.25, 0.0),
    }
    for normal, (s0, t0) in expected.items():
        uv = m.texcoords[np.all(np.isclose(m.normals, normal), axis=1)]
        assert np.allclose(uv.min(axis=0), [s0, t0]) and np.allclose(uv.max(axis=0), [s0 + 0.25, t0 + 1 / 3])


def test_sphere_angles_and_texcoords():
    m = make("sphere", radius=2.0, slices=8, stacks=4)
    assert np.allclose(np.linalg.norm(m.positions, axis=1), 2.0)
    assert np.allclose(m.normals * 2.0, m.positions)
    plus_x = np.all(np.isclose(m.positions, [2.0, 0.0, 0.0]), axis=1)
    assert np.allclose(m.texcoords[plus_x], [[0.25, 0.5]])  # phi = 0 at +Z, towards +X
    plus_z = np.all(np.isclose(m.positions, [0.0, 0.0, 2.0]), axis=1)
    assert sorted(m.texcoords[plus_z][:, 0]) == pytest.approx([0.0, 1.0])  # the seam


@pytest.mark.parametrize("pole_y", [1.0, -1.0])
def test_sphere_cap_texcoords_follow_their_slice(pole_y):
    """Fix of the original's south cap: its pole texcoord was one constant, ring s one slice off."""
    m = make("sphere", radius=1.0, slices=8, stacks=6)
    uv = m.texcoords[m.indices]
    pole = np.isclose(m.positions[m.indices][..., 1], pole_y)
    caps = pole.any(axis=1)
    assert caps.sum() == 8
    for tri_uv, tri_pole in zip(uv[caps], pole[caps]):
        ring_s = tri_uv[~tri_pole, 0]
        assert tri_uv[tri_pole, 0][0] == pytest.approx(ring_s.mean())
        assert abs(ring_s[0] - ring_s[1]) == pytest.approx(1 / 8)
        assert tri_uv[tri_pole, 1][0] == (1.0 if pole_y > 0 else 0.0)


def test_sphere_refuses_a_single_stack():
    """Fix: the original wrote invalid indices for stacks = 1."""
    from generator.params import parse_arguments

    prim = REGISTRY.get("sphere")
    with pytest.raises(Exception, match="stacks must be >= 2"):
        parse_arguments("sphere", prim.params, ["1", "8", "1"])


def test_cone_geometry_and_smooth_normals():
    r, h = 1.5, 3.0
    m = make("cone", radius=r, height=h, slices=16, stacks=4)
    assert m.positions[:, 1].min() == 0.0 and m.positions[:, 1].max() == pytest.approx(h)
    side = (m.normals[:, 1] > -0.99) & (m.positions[:, 1] < h - 1e-9)
    a = np.arctan2(m.positions[side, 2], m.positions[side, 0])
    exact = np.stack([np.cos(a), np.full_like(a, r / h), np.sin(a)], 1)
    exact /= np.linalg.norm(exact, axis=1, keepdims=True)
    assert np.abs(m.normals[side] - exact).max() < 1e-12
    apex = np.isclose(m.positions[:, 1], h)
    assert apex.sum() == 16  # one apex vertex per slice, each with its slice's middle normal


def test_cylinder_stands_on_the_xz_plane_with_barrel_layout():
    m = make("cylinder", radius=2.0, height=3.0, slices=8, stacks=2, multi_textured=True)
    assert m.positions[:, 1].min() == 0.0 and m.positions[:, 1].max() == 3.0
    bottom_centre = np.all(np.isclose(m.positions, 0.0), axis=1)
    top_centre = np.all(np.isclose(m.positions, [0, 3, 0]), axis=1)
    assert np.allclose(m.texcoords[bottom_centre], [[0.8125, 0.1875]])
    assert np.allclose(m.texcoords[top_centre], [[0.4375, 0.1875]])
    top_front = np.all(np.isclose(m.positions, [0, 3, 2]), axis=1) & (m.normals[:, 1] > 0.5)
    assert np.allclose(m.texcoords[top_front], [[0.4375, 0.1875 - 0.175]])  # front at the bottom
    side = np.abs(m.normals[:, 1]) < 0.5
    assert np.allclose(m.texcoords[side, 1].min(), 0.375) and np.allclose(m.texcoords[side, 1].max(), 1.0)


def test_torus_position_is_ring_plus_tube_normal():
    R, r = 3.0, 1.0
    m = make("torus", major_radius=R, minor_radius=r, slices=10, sides=6)
    rho = np.hypot(m.positions[:, 0], m.positions[:, 2])
    ring = R * np.stack([m.positions[:, 0] / rho, np.zeros_like(rho), m.positions[:, 2] / rho], 1)
    assert np.allclose(ring + r * m.normals, m.positions)


def test_mobius_strip_has_the_requested_width_and_a_half_twist():
    """Fix: the original's v ran over [-1, 2pi - 1] and the twist angle was doubled."""
    R, W, slices, stacks = 3.0, 1.0, 32, 6
    m = make("mobiusStrip", radius=R, width=W, twists=1, slices=slices, stacks=stacks)
    front = m.positions[: (slices + 1) * (stacks + 1)].reshape(slices + 1, stacks + 1, 3)
    assert np.linalg.norm(front[0, -1] - front[0, 0]) == pytest.approx(W)
    centre = front[:, stacks // 2]
    assert np.allclose(np.hypot(centre[:, 0], centre[:, 2]), R)  # symmetric about R
    assert np.allclose(front[-1], front[0, ::-1])  # one half-twist: v -> -v after a turn


def test_two_sided_surfaces_carry_both_normals():
    for name in ("mobiusStrip", "kleinBottle", "ring"):
        m = make(name, **SMALL[name])
        half = m.vertex_count // 2
        assert np.allclose(m.positions[:half], m.positions[half:])
        assert np.allclose(m.normals[:half], -m.normals[half:])


def test_gear_facets_and_bore():
    m = make("gear", **SMALL["gear"])
    bore = np.isclose(np.hypot(m.positions[:, 0], m.positions[:, 2]), 1.0) & (np.abs(m.normals[:, 1]) < 0.5)
    flat = ~bore[m.indices].any(axis=1)  # outer facets and the two annuli
    tris = m.positions[m.indices[flat]]
    fn = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    fn /= np.linalg.norm(fn, axis=1, keepdims=True)
    for corner in range(3):  # flat facets with sharp edges: every corner has the face normal
        assert np.allclose(fn, m.normals[m.indices[flat, corner]], atol=1e-9)
    radial = m.positions[bore] * [1, 0, 1]
    assert np.einsum("ij,ij->i", radial, m.normals[bore]).max() < 0  # bore normals face the axis


# --------------------------------------------------------------------------- Bezier patches


def _patch_file(tmp_path, control):
    idx = ", ".join(str(i) for i in range(16))
    pts = "\n".join(f"{x:.17g}, {y:.17g}, {z:.17g}" for x, y, z in control.reshape(16, 3))
    path = tmp_path / "p.patch"
    path.write_text(f"1\n{idx}\n16\n{pts}\n")
    return str(path)


def _angle_deg(a, b):
    return np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", a, b), -1, 1)))


def test_teapot_normals_point_outwards_and_lid_and_base_are_vertical(teapot):
    m = make("patch", patch_file=str(teapot), tessellation=16)
    assert np.isfinite(m.normals).all()
    assert np.allclose(np.linalg.norm(m.normals, axis=1), 1.0, atol=1e-6)
    top = np.all(np.isclose(m.positions, [0, 0, m.positions[:, 2].max()]), axis=1)
    bottom = np.all(np.isclose(m.positions[:, :2], 0), axis=1) & np.isclose(m.positions[:, 2], 0)
    assert top.sum() > 0 and bottom.sum() > 0
    assert _angle_deg(m.normals[top], np.array([[0, 0, 1.0]])).max() < 1.0
    assert _angle_deg(m.normals[bottom], np.array([[0, 0, -1.0]])).max() < 1.0


def test_collapsed_edge_gets_the_limit_normal(tmp_path):
    """A dome whose u = 0 row collapses to its apex, like the teapot lid."""
    a = np.linspace(0, np.pi / 2, 4)
    control = np.zeros((4, 4, 3))
    for row, radius in enumerate([0.0, 0.6, 0.9, 1.0]):
        control[row] = np.stack([radius * np.cos(a), radius * np.sin(a),
                                 np.full(4, 1.0 - radius**2)], 1)
    m = make("patch", patch_file=_patch_file(tmp_path, control), tessellation=8)
    apex = np.all(np.isclose(m.positions, [0, 0, 1]), axis=1)
    assert apex.sum() == 9
    # The limit: the plain normal just inside the patch, evaluated without the special case.
    from generator.primitives.bezier import bernstein

    v = np.linspace(0, 1, 9)
    u = np.full(9, 1e-7)
    pu = np.einsum("na,nb,abc->nc", bernstein(u, 1), bernstein(v, 0), control)
    pv = np.einsum("na,nb,abc->nc", bernstein(u, 0), bernstein(v, 1), control)
    near = np.cross(pv, pu)
    near /= np.linalg.norm(near, axis=1, keepdims=True)
    assert _angle_deg(m.normals[apex], near).max() < 1.0


def test_fully_collapsed_patch_is_finite(tmp_path):
    m = make("patch", patch_file=_patch_file(tmp_path, np.ones((4, 4, 3))), tessellation=4)
    assert np.isfinite(m.normals).all()
    assert np.allclose(np.linalg.norm(m.normals, axis=1), 1.0)


def test_collapsed_corner_with_parallel_derivatives_is_finite(tmp_path):
    control = np.zeros((4, 4, 3))
    g = np.linspace(0, 1, 4)
    control[..., 0], control[..., 1] = np.meshgrid(g, g, indexing="ij")
    control[0, 0] = control[0, 1] = control[1, 0] = control[1, 1] = 0.0  # corner pinched
    m = make("patch", patch_file=_patch_file(tmp_path, control), tessellation=6)
    assert np.isfinite(m.normals).all()
    # A flat patch in z = 0: every normal, the pinched corner included, is +-Z.
    assert np.allclose(np.abs(m.normals[:, 2]), 1.0)
