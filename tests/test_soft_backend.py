"""The soft rasterizer on tiny framebuffers: coverage rules, clipping, depth, culling, lines,
ids, and the lighting equations' test vectors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.backends.soft import SoftBackend
from engine.backends.soft.raster import screen_area2, rasterize
from engine.backends.soft.shading import shade
from engine.core.camera import look_at, perspective
from engine.core.frame import Batch, FrameData, LightData, Lines
from engine.core.mesh import MeshData

RED, GREEN = (1.0, 0, 0), (0, 1.0, 0)


def material(emissive=(0, 0, 0), diffuse=(0, 0, 0), ambient=(0, 0, 0), specular=(0, 0, 0), shininess=0):
    return np.array([*diffuse, *ambient, *specular, *emissive, shininess], dtype=np.float64)


def quad(z=0.0, size=1.0) -> MeshData:
    """A square in the plane at depth z facing +Z (towards a camera on +Z)."""
    p = np.array([[-size, -size, z], [size, -size, z], [size, size, z], [-size, size, z]])
    return MeshData(p, [[0, 1, 2], [0, 2, 3]], normals=np.tile([0, 0, 1.0], (4, 1)),
                    texcoords=np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]]))


def frame(batches, w=8, h=8, lines=None, filled=True, cull=True, eye=(0, 0, 5.0), lights=None):
    return FrameData(w, h, look_at(eye, (0, 0, 0)), perspective(60, w / h, 0.5, 100),
                     np.asarray(eye, float), lights or LightData(), batches, (lines,) if lines else (),
                     filled=filled, lit=filled, cull_back=cull)


def draw(meshes, batches, **kw):
    b = SoftBackend(kw.get("w", 8), kw.get("h", 8))
    b.upload(meshes, [])
    b.draw(frame(batches, **kw))
    return b


def batch(mesh, mat, ids=1, model=None):
    return Batch(mesh, -1, (model if model is not None else np.eye(4))[None], mat[None],
                 np.array([ids], np.uint32))


def test_top_left_rule_covers_every_sample_exactly_once():
    # a 4x4 screen split into two triangles along the diagonal, vertices on pixel corners
    xy = np.array([[[0, 0], [0, 4], [4, 4]], [[0, 0], [4, 4], [4, 0]]], dtype=float)
    z = np.zeros((2, 3))
    inv_w = np.ones((2, 3))
    pix = np.concatenate([f.pix for f in rasterize(xy, z, inv_w, 4, 4)])
    assert np.array_equal(np.bincount(pix, minlength=16), np.ones(16, int))


def test_fan_of_triangles_has_no_gaps_or_double_coverage():
    rng = np.random.default_rng(3)
    centre = np.array([8.3, 7.9])
    a = np.sort(rng.uniform(0, 2 * np.pi, 12))
    ring = centre + 20 * np.stack([np.cos(a), np.sin(a)], 1)
    tris = np.array([[centre, ring[(i + 1) % 12], ring[i]] for i in range(12)])
    pix = np.concatenate([f.pix for f in rasterize(tris, np.zeros((12, 3)), np.ones((12, 3)), 16, 16)])
    assert np.array_equal(np.bincount(pix, minlength=256), np.ones(256, int))


@pytest.mark.parametrize("shift", [0.0, 1e-9, 0.25, 1 / 3, 0.5])
def test_fan_whose_edges_run_through_pixel_centres_is_watertight(shift):
    """Eight triangles around a pixel corner with 45-degree and axis-aligned edges: every shared
    edge passes exactly (or within rounding) through pixel centres, and the top-left rule must
    give each of those pixels to exactly one triangle -- which needs both triangles to evaluate
    the shared edge from the same numbers (raster.edge_canonical)."""
    c = np.array([8.0, 8.0]) + shift
    ring = c + np.array([[8, 0], [8, 8], [0, 8], [-8, 8], [-8, 0], [-8, -8], [0, -8], [8, -8.0]])
    # counter-clockwise on screen as seen by the viewer (y down): centre, next, this
    tris = np.array([[c, ring[(i + 1) % 8], ring[i]] for i in range(8)])[:, [0, 2, 1]]
    tris = tris if (screen_area2(tris) < 0).all() else tris[:, [0, 2, 1]]
    frags = list(rasterize(tris, np.zeros((8, 3)), np.ones((8, 3)), 16, 16))
    pix = np.concatenate([f.pix for f in frags])
    counts = np.bincount(pix, minlength=256).reshape(16, 16)
    inside = np.zeros((16, 16), bool)  # pixel centres inside the 16x16 square around c
    ys, xs = np.mgrid[0:16, 0:16] + 0.5
    inside = (xs >= c[0] - 8) & (xs < c[0] + 8) & (ys >= c[1] - 8) & (ys < c[1] + 8)
    assert (counts[inside] == 1).all() and (counts[~inside] == 0).all()


def test_filled_quad_depth_test_and_emissive_colour():
    near, far = quad(1.0, 0.5), quad(0.0, 4.0)
    for order in ((0, 1), (1, 0)):  # draw order does not matter
        meshes = [near, far]
        b = draw(meshes, [batch(i, material(emissive=(RED, GREEN)[i]), ids=10 + i) for i in order])
        img = b.read_color()
        assert tuple(img[4, 4]) == (255, 0, 0) and tuple(img[0, 0]) == (0, 255, 0)
        assert b.read_ids()[4, 4] == 10 and b.read_ids()[0, 0] == 11
        assert b.read_depth()[4, 4] > b.read_depth()[0, 0] > 0.0  # reversed Z: nearer larger


def test_back_faces_are_culled_unless_told_otherwise():
    flipped = np.diag([-1.0, 1, 1, 1])  # mirror: the quad now winds clockwise on screen
    b = draw([quad()], [batch(0, material(emissive=RED), model=flipped)])
    assert b.read_color().max() == 0
    b = draw([quad()], [batch(0, material(emissive=RED), model=flipped)], cull=False)
    assert tuple(b.read_color()[4, 4]) == (255, 0, 0)


def test_geometry_behind_the_camera_and_across_the_near_plane():
    behind = quad(10.0, 1.0)  # camera at z = 5 looking at -Z: z = 10 is behind it
    b = draw([behind], [batch(0, material(emissive=RED))])
    assert b.read_color().max() == 0
    # a floor reaching from in front of the camera to behind it: clipped, drawn below the centre
    floor = MeshData(np.array([[-50, -1, -50], [50, -1, -50], [50, -1, 50], [-50, -1, 50.0]]),
                     [[0, 2, 1], [0, 3, 2]], normals=np.tile([0, 1.0, 0], (4, 1)))
    b = draw([floor], [batch(0, material(emissive=RED))], w=16, h=16)
    img = b.read_color()
    assert img[12:, :, 0].min() == 255 and img[:7, :, 0].max() == 0  # ground below the horizon


def test_lines_are_depth_tested_and_huge_axes_are_clipped():
    axes = Lines(np.array([[-1e5, 0, 0], [1e5, 0, 0]]), np.array([[0, 0, 1.0]]))
    b = draw([quad(1.0, 0.5)], [batch(0, material(emissive=RED))], lines=axes, w=9, h=9)
    img = b.read_color()
    assert tuple(img[4, 4]) == (255, 0, 0)         # the quad in front hides the axis there
    assert tuple(img[4, 0]) == (0, 0, 255)         # the axis shows beside it
    assert img[:4, 0].max() == 0 and img[5:, 0].max() == 0


def test_wireframe_draws_white_edges_of_front_faces_only():
    b = draw([quad(0.0, 1.0)], [batch(0, material(emissive=RED), ids=7)], filled=False, w=17, h=17,
             eye=(0, 0, 2.0))
    img = b.read_color()
    assert set(map(tuple, img.reshape(-1, 3))) <= {(0, 0, 0), (255, 255, 255)}
    on = (img == 255).all(axis=2)
    assert on.sum() > 40 and not on[8, 4] and not on[4, 8]  # edges, not a filled square
    i = np.arange(4, 13)
    assert on[16 - i, i].all()  # the shared diagonal, bottom-left to top-right on screen
    assert b.read_ids()[on].min() == 7


# --------------------------------------------------------------------------- shading vectors


N_UP = np.array([[0.0, 1.0, 0.0]])
ORIGIN = np.zeros((1, 3))


def lights(*specs) -> LightData:
    kinds, pos, dirs, cos = [], [], [], []
    for kind, p, d, cutoff in specs:
        kinds.append(kind)
        pos.append(p)
        dirs.append(np.asarray(d, float) / np.linalg.norm(d))
        cos.append(np.cos(np.radians(cutoff)))
    return LightData(np.array(kinds), np.array(pos, float), np.array(dirs), np.array(cos))


MAT = np.array([[0.8, 0.6, 0.4, 0.2, 0.2, 0.2, 1, 1, 1, 0.05, 0, 0, 16.0]])


def test_directional_diffuse_and_ambient_once():
    rgb = shade(ORIGIN, N_UP, MAT, np.array([0, 10, 0.0]),
                lights((0, (0, 0, 0), (0, 1, 1), 0), (0, (0, 0, 0), (0, 1, -1), 0)))
    cos45 = np.sqrt(0.5)
    expected = MAT[0, 3:6] + MAT[0, 9:12] + 2 * MAT[0, 0:3] * cos45
    # specular: V = +Y, R = reflect(-L, N) makes 45 degrees with V: (cos 45)^16 per light
    expected = expected + 2 * cos45**16
    assert np.allclose(rgb[0], expected)


def test_no_specular_without_shininess_and_none_from_behind():
    mat = MAT.copy()
    mat[0, 12] = 0
    rgb = shade(ORIGIN, N_UP, mat, np.array([0, 10, 0.0]), lights((0, (0, 0, 0), (0, 1, 0), 0)))
    assert np.allclose(rgb[0], mat[0, 3:6] + mat[0, 9:12] + mat[0, 0:3])
    below = shade(ORIGIN, N_UP, MAT, np.array([0, 10, 0.0]), lights((0, (0, 0, 0), (0, -1, 0), 0)))
    assert np.allclose(below[0], MAT[0, 3:6] + MAT[0, 9:12])


def test_point_and_spot_lights():
    pos = np.array([[0, 0, 0.0], [3, 0, 0.0]])
    n = np.tile(N_UP, (2, 1))
    mat = np.tile(MAT, (2, 1))
    mat[:, 6:9] = 0
    spot = lights((2, (0, 5, 0), (0, -1, 0), 20))  # cone of 20 degrees straight down
    rgb = shade(pos, n, mat, np.array([0, 10, 0.0]), spot)
    assert np.allclose(rgb[0], mat[0, 3:6] + mat[0, 9:12] + mat[0, 0:3])  # under the spot
    assert np.allclose(rgb[1], mat[1, 3:6] + mat[1, 9:12])               # outside the cone
    point = shade(pos[1:], n[1:], mat[1:], np.array([0, 10, 0.0]), lights((1, (3, 4, 3), (0, 1, 0), 0)))
    assert np.allclose(point[0], mat[0, 3:6] + mat[0, 9:12] + mat[0, 0:3] * 0.8)


def test_textured_formula_and_unlit_scene():
    tex = np.array([[0.5, 0.25, 1.0]])
    rgb = shade(ORIGIN, N_UP, MAT, np.array([0, 10, 0.0]), lights((0, (0, 0, 0), (0, 1, 0), 0)), tex)
    assert np.allclose(rgb[0], tex[0] * (MAT[0, 3:6] + MAT[0, 9:12] + MAT[0, 0:3]) + 1.0)
    assert np.allclose(shade(ORIGIN, N_UP, MAT, ORIGIN[0], LightData()), MAT[0, 3:6] + MAT[0, 9:12])


@pytest.mark.parametrize("scale", [0.0, -1.0])
def test_zero_and_negative_scale_give_finite_pixels(scale):
    m = np.diag([scale, 1.0, 1.0, 1.0])
    light = lights((0, (0, 0, 0), (0, 0, 1), 0))
    b = draw([quad()], [batch(0, material(diffuse=(1, 1, 1)), model=m)], cull=False, lights=light)
    assert np.isfinite(b.g_attr).all() and b.read_color().shape == (8, 8, 3)


def test_non_finite_triangles_are_skipped_with_one_warning(caplog):
    huge = np.diag([1e308, 1e308, 1.0, 1.0])  # overflows to inf in the vertex stage:
    huge[:2, 3] = 1e308                       # positions (normal matrices are unit-sized)
    b = SoftBackend(8, 8)
    b.upload([quad()], [])
    for _ in range(2):
        b.draw(frame([batch(0, material(emissive=RED), model=huge)]))
    assert np.isfinite(b.g_attr).all() and b.read_color().max() == 0  # nothing drawn
    assert sum("non-finite" in r.getMessage() for r in caplog.records) == 1


def test_no_lights_and_no_textures_mean_no_lighting_or_texture_work(monkeypatch):
    import engine.backends.soft.shading as shading
    import engine.backends.soft.texture as texture

    calls = {"normalize": 0, "sample": 0}
    real_normalize, real_sample = shading.normalize, texture.sample

    def counting_normalize(*a, **k):
        calls["normalize"] += 1
        return real_normalize(*a, **k)

    def counting_sample(*a, **k):
        calls["sample"] += 1
        return real_sample(*a, **k)

    monkeypatch.setattr(shading, "normalize", counting_normalize)
    monkeypatch.setattr(texture, "sample", counting_sample)
    monkeypatch.setenv("CGENGINE_SOFT_KERNELS", "numpy")  # the path whose calls are counted
    b = draw([quad()], [batch(0, material(ambient=(0.2, 0.2, 0.2)))])
    assert tuple(b.read_color()[4, 4]) == (51, 51, 51)  # Ka only
    assert calls == {"normalize": 0, "sample": 0}
    assert b.g_lod.size == 0  # no texture level kept either
    lit = draw([quad()], [batch(0, material(diffuse=(1, 1, 1)))],
               lights=lights((0, (0, 0, 0), (0, 0, 1), 0)))
    assert calls["normalize"] > 0 and tuple(lit.read_color()[4, 4]) == (255, 255, 255)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.integers(2, 6), st.integers(0, 2**32 - 1), st.sampled_from([0.5, 0.25, 0.0]))
def test_jittered_meshes_cover_every_pixel_exactly_once(n, seed, snap):
    """A square split into a jittered n x n grid of triangles (interior vertices snapped to
    multiples of ``snap``, so edges often pass through pixel centres exactly): each pixel centre
    inside the square is covered by exactly one triangle, none outside."""
    rng = np.random.default_rng(seed)
    lo, hi = 1.25, 14.75
    g = np.linspace(lo, hi, n + 1)
    pts = np.stack(np.meshgrid(g, g, indexing="xy"), axis=-1)
    step = (hi - lo) / n
    jitter = rng.uniform(-0.3 * step, 0.3 * step, pts.shape)
    if snap:
        jitter = np.round(jitter / snap) * snap
    pts[1:-1, 1:-1] += jitter[1:-1, 1:-1]
    tris = []
    for j in range(n):
        for i in range(n):
            a, b, c, d = pts[j, i], pts[j, i + 1], pts[j + 1, i + 1], pts[j + 1, i]
            tris += [[a, c, b], [a, d, c]] if rng.random() < 0.5 else [[a, d, b], [b, d, c]]
    tris = np.array(tris)
    flip = screen_area2(tris) > 0
    tris[flip] = tris[flip][:, [0, 2, 1]]
    k = len(tris)
    pix = np.concatenate([f.pix for f in rasterize(tris, np.zeros((k, 3)), np.ones((k, 3)), 16, 16)])
    counts = np.bincount(pix, minlength=256).reshape(16, 16)
    ys, xs = np.mgrid[0:16, 0:16] + 0.5
    inside = (xs > lo) & (xs < hi) & (ys > lo) & (ys < hi)
    assert (counts[inside] == 1).all() and (counts[~inside] == 0).all()
