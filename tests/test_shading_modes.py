"""Gouraud shading and the texture filters, in both backends, against formulas computed here.

The scenes look straight down on one triangle (or a quad) in the y = 0 plane, so every pixel
centre maps to a known world point and all vertices share one depth (screen-space and
perspective-correct interpolation agree there)."""

from __future__ import annotations

import numpy as np
import pytest

from engine.backends.soft.texture import MipChain, sample_nearest
from engine.core.frame import RenderOptions
from engine.core.mesh import MeshData
from engine.ecs import load_scene
from engine.io import write_3d
from engine.render import metrics
from engine.render.offscreen import render

SIZE = 96
HEIGHT = 10.0  # the camera's height above the plane; fov 60
TRIANGLE = np.array([[-2.0, 0, 2.0], [2.0, 0, 2.0], [0.0, 0, -2.0]])  # counter-clockwise from +y
KA = 50 / 255  # the default ambient
E = 128 / 255  # the emissive term of the lit tests
TOP_VIEW = ("<window width='{n}' height='{n}'/><camera><position x='0' y='{h}' z='0'/>"
            "<lookAt x='0' y='0' z='0'/><up x='0' y='0' z='-1'/>"
            "<projection fov='60' near='1' far='100'/></camera>")


def _backends():
    return ["soft", "gl"]


def backend_or_skip(name):
    if name == "gl":
        from tests.glcheck import gl_or_skip

        gl_or_skip()
    return name


def pixel_world_points(n=SIZE):
    """World (x, z) of every pixel centre (top row first) of the top view."""
    half = HEIGHT * np.tan(np.radians(30))
    c = ((np.arange(n) + 0.5) / n * 2 - 1) * half
    x, z = np.meshgrid(c, c)  # screen right = +x, screen down = +z (up is -z)
    return x, z


def barycentric(x, z, corners):
    a, b, c = corners[:, [0, 2]]
    m = np.array([b - a, c - a]).T
    rel = np.stack([x - a[0], z - a[1]], axis=-1)
    l12 = np.linalg.solve(m, rel.reshape(-1, 2).T).T.reshape(*x.shape, 2)
    return np.concatenate([1 - l12.sum(-1, keepdims=True), l12], axis=-1)


def lit(points, light, emissive, kd=1.0):
    """Ka + Ke + Kd max(N.L, 0) for the normal +y and a point light, white materials."""
    to_light = light - points
    ndl = np.maximum(to_light[..., 1] / np.linalg.norm(to_light, axis=-1), 0.0)
    return KA + emissive + kd * ndl


def highlight(points, light, shininess, eye=(0.0, HEIGHT, 0.0)):
    """Ks max(V.R, 0)^shininess with Ks = 1, R = reflect(-L, N), N = +y (where N.L > 0)."""
    n = np.array([0.0, 1.0, 0.0])
    l = light - points
    l = l / np.linalg.norm(l, axis=-1, keepdims=True)
    v = np.asarray(eye) - points
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    ndl = l @ n
    r = 2 * ndl[..., None] * n - l
    return np.where(ndl > 0, np.maximum((v * r).sum(-1), 0.0) ** shininess, 0.0)


@pytest.fixture
def triangle_scene(tmp_path):
    def make(light=(1.8, 0.3, 1.8), emissive=0.5, lights=True, shininess=0, diffuse=255):
        mesh = MeshData(TRIANGLE, [[0, 1, 2]], normals=np.tile([0, 1.0, 0], (3, 1)))
        write_3d(tmp_path / "tri.3d", mesh)
        light_xml = (f"<lights><light type='point' posX='{light[0]}' posY='{light[1]}' "
                     f"posZ='{light[2]}'/></lights>") if lights else ""
        e = round(emissive * 255)
        shiny = (f"<specular R='255' G='255' B='255'/><shininess value='{shininess}'/>"
                 if shininess else "")
        (tmp_path / "s.xml").write_text(
            "<world>" + TOP_VIEW.format(n=SIZE, h=HEIGHT) + light_xml +
            f"<group><models><model file='tri.3d'><color><diffuse R='{diffuse}' G='{diffuse}' "
            f"B='{diffuse}'/><emissive R='{e}' G='{e}' B='{e}'/>{shiny}</color></model>"
            "</models></group></world>")
        return load_scene(tmp_path / "s.xml")
    return make


def surfaces(**kw):
    return RenderOptions(polygon="fill", axes=False, curves=False, **kw)


@pytest.mark.parametrize("backend", _backends())
def test_gouraud_interpolates_clamped_vertex_colours(triangle_scene, backend):
    """A point light just above one corner: that vertex's colour (1.43) clamps to 1 before it is
    interpolated, so the inside is the barycentric mix of (1, c1, c2) -- not of (1.43, c1, c2),
    and not the per-pixel formula, which Phong follows."""
    light = np.array([1.8, 0.3, 1.8])
    scene = triangle_scene(tuple(light), emissive=E)
    x, z = pixel_world_points()
    bary = barycentric(x, z, TRIANGLE)
    inside = (bary > 0.04).all(axis=-1)
    vertex = np.clip(lit(TRIANGLE, light, E), 0, 1)
    assert vertex[1] == 1.0 and lit(TRIANGLE, light, E)[1] > 1.4  # the clamp matters
    expected_gouraud = 255 * (bary @ vertex)
    points = np.stack([x, np.zeros_like(x), z], axis=-1)
    expected_phong = 255 * np.clip(lit(points, light, E), 0, 1)

    gouraud = render(scene, 0.0, backend=backend_or_skip(backend),
                     options=surfaces(shading="gouraud"))[..., 0].astype(float)
    phong = render(scene, 0.0, backend=backend, options=surfaces())[..., 0].astype(float)
    assert np.abs(gouraud - expected_gouraud)[inside].max() <= 1.5
    assert np.abs(phong - expected_phong)[inside].max() <= 1.5
    # the two tests tell the modes apart: their formulas differ by up to 19.5 levels here
    assert np.abs(expected_phong - expected_gouraud)[inside].max() > 15
    assert np.abs(phong - gouraud)[inside].max() > 15


@pytest.mark.parametrize("backend", _backends())
def test_gouraud_interpolates_the_vertex_specular_apart(triangle_scene, backend):
    """A shiny triangle (Kd 0.3, Ks 1, shininess 8) under a point light: Gouraud is the
    barycentric mix of the clamped lit colours plus that of the clamped vertex highlights;
    Phong has its highlight per pixel.  The vertex highlights are large enough here that a
    Gouraud without specular would be 20+ levels off."""
    light = np.array([-1.0, 4.0, 0.8])
    scene = triangle_scene(tuple(light), emissive=0.0, shininess=8, diffuse=77)
    x, z = pixel_world_points()
    bary = barycentric(x, z, TRIANGLE)
    inside = (bary > 0.04).all(axis=-1)
    kd = 77 / 255
    vertex_lit = np.clip(lit(TRIANGLE, light, 0.0, kd), 0, 1)
    vertex_spec = np.clip(highlight(TRIANGLE, light, 8), 0, 1)
    expected = 255 * np.clip(bary @ vertex_lit + bary @ vertex_spec, 0, 1)
    assert (255 * (bary @ vertex_spec))[inside].max() > 20  # the specular term matters
    points = np.stack([x, np.zeros_like(x), z], axis=-1)
    expected_phong = 255 * np.clip(lit(points, light, 0.0, kd) + highlight(points, light, 8), 0, 1)

    b = backend_or_skip(backend)
    gouraud = render(scene, 0.0, backend=b, options=surfaces(shading="gouraud"))[..., 0]
    phong = render(scene, 0.0, backend=b, options=surfaces())[..., 0]
    assert np.abs(gouraud - expected)[inside].max() <= 1.5
    assert np.abs(phong - expected_phong)[inside].max() <= 1.5


@pytest.mark.parametrize("backend", _backends())
def test_gouraud_lights_each_instance_with_its_own_material(tmp_path, backend):
    """Three instances of one mesh in one batch, red, green and blue diffuse: under Gouraud each
    shows its own colour (the per-vertex stage reads the instance's material row)."""
    b = backend_or_skip(backend)
    mesh = MeshData(TRIANGLE * 0.4, [[0, 1, 2]], normals=np.tile([0, 1.0, 0], (3, 1)))
    write_3d(tmp_path / "tri.3d", mesh)
    groups = "".join(
        f"<group><transform><translate x='{dx}' y='0' z='0'/></transform><models>"
        f"<model file='tri.3d'><color><diffuse R='{r}' G='{g}' B='{bl}'/>"
        "<ambient R='0' G='0' B='0'/></color></model></models></group>"
        for dx, (r, g, bl) in zip((-1.5, 0.0, 1.5), ((255, 0, 0), (0, 255, 0), (0, 0, 255))))
    (tmp_path / "s.xml").write_text(
        "<world>" + TOP_VIEW.format(n=SIZE, h=HEIGHT) + "<lights><light type='directional' "
        "dirX='0' dirY='1' dirZ='0'/></lights>" + groups + "</world>")
    scene = load_scene(tmp_path / "s.xml")
    image = render(scene, 0.0, backend=b, options=surfaces(shading="gouraud"))
    x, z = pixel_world_points()
    for k, dx in enumerate((-1.5, 0.0, 1.5)):
        bary = barycentric(x - dx, z, TRIANGLE * 0.4)
        inside = (bary > 0.1).all(axis=-1)
        want = np.zeros(3)
        want[k] = 255
        assert inside.sum() > 20
        assert np.abs(image[inside] - want).max() <= 1, k


@pytest.mark.parametrize("backend", _backends())
def test_gouraud_equals_phong_where_the_lighting_is_per_object(triangle_scene, backend):
    """No lights: both draw the model's own colour unlit (OpenGL with lighting off: the
    diffuse, at full brightness), the same pixels exactly."""
    scene = triangle_scene(lights=False, emissive=77 / 255, diffuse=140)
    b = backend_or_skip(backend)
    phong = render(scene, 0.0, backend=b, options=surfaces())
    gouraud = render(scene, 0.0, backend=b, options=surfaces(shading="gouraud"))
    assert np.array_equal(phong, gouraud)
    assert phong.max() == 140


def test_gouraud_soft_and_gl_agree_on_the_teacher_scenes(shared, tmp_path):
    from engine.render.reference import TEACHER_LOOK as look, regenerate_scene
    from tests.glcheck import gl_or_skip

    gl_or_skip()
    folder = shared / "seed-tests" / "scenes" / "test_files_phase_4"
    for xml in sorted(folder.glob("test_4_*.xml")):
        scene = load_scene(regenerate_scene(xml, tmp_path, shared / "seed-tests" / "models"))
        soft = render(scene, 0.0, backend="soft", options=look)
        gl = render(scene, 0.0, backend="gl", options=look)
        over = (np.abs(soft.astype(int) - gl).max(axis=2) > 32).mean()
        print(f"{xml.stem} gouraud/bilinear: gl vs soft MAE {metrics.mae(soft, gl):.3f}, "
              f"{100 * over:.2f} % over 32")
        assert metrics.mae(soft, gl) <= 1.0 and over <= 0.005, xml.stem


# ---------------------------------------------------------------------------- texture filters

@pytest.fixture
def checker_scene(tmp_path):
    """A 4 x 4 quad seen from above, textured with a 64 x 64 checkerboard of one-texel squares
    (black and white), white and no lights: drawn unlit, a pixel is its texel value exactly."""
    from PIL import Image

    def make(n=SIZE, repeat=1.0):
        p = np.array([[-2.0, 0, 2.0], [2.0, 0, 2.0], [2.0, 0, -2.0], [-2.0, 0, -2.0]])
        uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]]) * repeat
        write_3d(tmp_path / "quad.3d", MeshData(p, [[0, 1, 2], [0, 2, 3]],
                                                 normals=np.tile([0, 1.0, 0], (4, 1)), texcoords=uv))
        board = (np.indices((64, 64)).sum(axis=0) % 2 * 255).astype(np.uint8)
        Image.fromarray(board).convert("RGB").save(tmp_path / "checker.png")
        (tmp_path / "s.xml").write_text(
            "<world>" + TOP_VIEW.format(n=n, h=HEIGHT) +
            "<group><models><model file='quad.3d'><texture file='checker.png'/><color>"
            "<diffuse R='255' G='255' B='255'/></color></model></models></group></world>")
        return load_scene(tmp_path / "s.xml")
    return make


def _quad_pixels(image):
    """The quad's interior pixels (the quad covers the middle 4 / (2 * 10 tan 30) of the view)."""
    n = image.shape[0]
    half = int(n * 2 / (2 * HEIGHT * np.tan(np.radians(30)))) - 2
    c = n // 2
    return image[c - half:c + half, c - half:c + half, 0].astype(float)


@pytest.mark.parametrize("backend", _backends())
def test_minification_filters(checker_scene, backend):
    """64 texels over about 33 pixels: trilinear averages the board to grey; bilinear on the
    full-size image and nearest alias it (nearest to pure black and white)."""
    scene = checker_scene()
    b = backend_or_skip(backend)
    shots = {f: _quad_pixels(render(scene, 0.0, backend=b, options=surfaces(texture_filter=f)))
             for f in ("trilinear", "bilinear", "nearest")}
    assert abs(shots["trilinear"].mean() - 127.5) < 8 and shots["trilinear"].std() < 20
    assert shots["bilinear"].std() > 1.8 * shots["trilinear"].std() + 5  # about 40 against 15
    assert set(np.unique(shots["nearest"])) <= {0.0, 255.0}
    assert shots["nearest"].std() > 100


@pytest.mark.parametrize("backend", _backends())
def test_nearest_magnification_shows_texels_as_blocks(checker_scene, backend):
    """Two checker squares per 8 pixels (magnified): nearest gives exact 0 / 255 blocks,
    bilinear the ramps between them."""
    scene = checker_scene(n=256, repeat=1 / 16)  # 4 x 4 texels over the quad's ~110 pixels
    b = backend_or_skip(backend)
    nearest = _quad_pixels(render(scene, 0.0, backend=b, options=surfaces(texture_filter="nearest")))
    bilinear = _quad_pixels(render(scene, 0.0, backend=b,
                                   options=surfaces(texture_filter="bilinear")))
    assert set(np.unique(nearest)) <= {0.0, 255.0}
    between = ((bilinear > 20) & (bilinear < 235)).mean()
    assert between > 0.3  # ramps over most of each ~28-pixel texel


def test_filters_agree_between_backends(checker_scene):
    from tests.glcheck import gl_or_skip

    gl_or_skip()
    scene = checker_scene(n=128, repeat=3.0)
    for f in ("trilinear", "bilinear", "nearest"):
        soft = render(scene, 0.0, backend="soft", options=surfaces(texture_filter=f))
        gl = render(scene, 0.0, backend="gl", options=surfaces(texture_filter=f))
        # aliased filters flip texels where gl's and numpy's float rounding straddle a texel edge
        over = (np.abs(soft.astype(int) - gl).max(axis=2) > 32).mean()
        assert over <= (0.002 if f == "trilinear" else 0.03), f


def test_sample_nearest_returns_texels_exactly():
    rng = np.random.default_rng(0)
    image = rng.integers(0, 256, (5, 7, 3), dtype=np.uint8)
    chain = MipChain(image)
    j, i = np.meshgrid(np.arange(5), np.arange(7), indexing="ij")
    for du, dv in ((0.01, 0.01), (0.5, 0.5), (0.99, 0.99)):
        u, v = (i.ravel() + du) / 7, (j.ravel() + dv) / 5
        got = sample_nearest(chain, u, v)
        assert np.array_equal(np.rint(got * 255), image[j.ravel(), i.ravel()])
        assert np.array_equal(sample_nearest(chain, u + 3, v - 2), got)  # GL_REPEAT
    edge = sample_nearest(chain, [1.0, -1e-9, np.nan], [1.0, -1e-9, np.inf])
    assert np.array_equal(np.rint(edge * 255), image[[0, 4, 0], [0, 6, 0]])


def test_options_are_validated():
    with pytest.raises(ValueError, match="shading must be one of"):
        RenderOptions(shading="flat")
    with pytest.raises(ValueError, match="texture_filter must be one of"):
        RenderOptions(texture_filter="anisotropic")


# ---------------------------------------------------------------- the teacher's texcoords

def test_the_default_layouts_are_the_teachers_fitted_ones(teapot):
    """docs/REFERENCES.md fitted the teacher's plane (x/L + 1/2, 1/2 - z/L) and patch
    (1 - v, 1 - u); the generator's default layout is both, the original's is neither."""
    from generator.registry import default_registry

    registry = default_registry()
    plane = registry.get("plane")(length=2, divisions=3)
    p, uv = plane.positions, plane.texcoords
    assert np.allclose(uv[:, 0], (p[:, 0] + 1) / 2) and np.allclose(uv[:, 1], (1 - p[:, 2]) / 2)
    ours = registry.get("patch")(patch_file=str(teapot), tessellation=2)
    theirs = registry.get("patch")(patch_file=str(teapot), tessellation=2, uv="original")
    u, v = theirs.texcoords.T
    assert np.allclose(ours.texcoords, np.stack([1 - v, 1 - u], 1))
