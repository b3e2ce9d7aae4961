"""Numerical stress tests end to end: degenerate scenes written as XML, loaded with
engine.ecs.load_scene and rendered with the soft backend give finite, defined, deterministic
images (docs/NUMERICS.md lists what each test guarantees).

"Free of NaN effects" is checked where a NaN would hide: colours are clamped to 8 bits (a NaN
becomes 0), so each render also runs with numpy's floating-point warnings as errors, asserts the
depth buffer and the frame's matrices are finite, that the soft backend skipped no triangle for
non-finite coordinates, and that the picture is what the degenerate input should give.
"""

from __future__ import annotations

import logging
import warnings

import numpy as np
import pytest

from engine.core.frame import RenderOptions
from engine.ecs import load_scene
from engine.ecs.cameras import FreeController, Inputs, OrbitalController, ThirdPersonController
from engine.ecs.frame import build_frame
from engine.io import write_3d
from engine.render.metrics import mae
from engine.render.offscreen import render_frame
from generator.registry import default_registry

SIZE = (64, 48)
SURFACES = RenderOptions(axes=False)
LIGHT = "<lights><light type='directional' dirX='0.3' dirY='1' dirZ='0.6'/></lights>"
CAMERA = "<position x='1.2' y='2.6' z='3.9'/><lookAt x='0.05' y='0.02' z='-0.03'/>"
MATTE = ("<color><diffuse R='200' G='200' B='200'/><ambient R='40' G='40' B='40'/>"
         "<specular R='0' G='0' B='0'/></color>")


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    """A folder with a sphere, a box, collapsed Bezier patches and scenes written into it."""
    from tests.test_stress_numerics import _patch_file, dome

    folder = tmp_path_factory.mktemp("stress_scenes")
    registry = default_registry()
    write_3d(folder / "sphere.3d", registry.get("sphere")(radius=1, slices=24, stacks=12))
    write_3d(folder / "box.3d", registry.get("box")(length=1, divisions=1, multi_textured=False))
    patch = registry.get("patch")
    both = np.stack([dome(0), dome(1)])  # two patches, a collapsed edge each
    line = np.zeros((4, 4, 3))
    line[..., 0] = np.linspace(0, 1, 4)[None, :]
    for name, control in (("dome", both), ("far_dome", both + 1e5),
                          ("line", line), ("point", np.full((4, 4, 3), 0.5))):
        mesh = patch(patch_file=_patch_file(folder, control, f"{name}.patch"), tessellation=7)
        write_3d(folder / f"{name}.3d", mesh, digits=17)  # 1e5 + x needs more than 6 digits
    return folder


def scene(folder, body: str, camera: str = CAMERA, lights: str = LIGHT, name="s.xml"):
    (folder / name).write_text(f"<world><window width='{SIZE[0]}' height='{SIZE[1]}'/>"
                               f"<camera>{camera}</camera>{lights}{body}</world>")
    return load_scene(folder / name)


def group(steps: str, model: str = "sphere.3d", color: str = MATTE) -> str:
    return (f"<group><transform>{steps}</transform><models><model file='{model}'>{color}"
            f"</model></models></group>")


def checked(s, t: float = 0.0, options: RenderOptions = SURFACES, caplog=None):
    """Render with every floating-point warning an error; assert what a NaN would break.
    Returns (colour, ids)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with np.errstate(all="raise", under="ignore"):
            backend = render_frame(s, t, SIZE, options, backend="soft")
            frame = build_frame(s, *SIZE, options)
    for m in (frame.view, frame.projection, *(b.models for b in frame.batches)):
        assert np.isfinite(m).all()
    assert np.isfinite(backend.read_depth()).all()
    if caplog is not None:
        assert not [r for r in caplog.records if "non-finite" in r.getMessage()]
    return backend.read_color(), backend.read_ids()


def deterministic(folder, body: str, t: float = 0.0, **kw):
    """The image of a freshly loaded scene twice, and of the first scene again: all equal."""
    first = scene(folder, body, **kw)
    a, ids = checked(first, t)
    b, _ = checked(scene(folder, body, name="again.xml", **kw), t)
    c, _ = checked(first, t)
    assert np.array_equal(a, b) and np.array_equal(a, c)
    return a, ids


# --------------------------------------------------------------------------- scale steps


def test_zero_scale_draws_nothing_and_stays_finite(models, caplog):
    caplog.set_level(logging.WARNING)
    s = scene(models, group("<scale x='0' y='0' z='0'/>") + group(
        "<translate x='100' y='0' z='0'/><scale x='0' y='0' z='0'/>"))
    image, ids = checked(s, caplog=caplog)
    assert not ids.any() and not image.any()
    assert np.isfinite(s.arrays.spheres).all()
    assert np.isfinite(s.bounds()[0]).all()


def test_flattening_scale_lights_the_sheet_by_its_own_normal(models):
    """scale (1, 0, 1) squashes the sphere into a disc: the cofactor normal matrix makes every
    normal +-Y, so under a directional light without specular the disc is one flat colour."""
    image, ids = deterministic(models, group("<scale x='1' y='0' z='1'/>"))
    disc = image[ids > 0]
    assert len(disc) > 30
    assert (disc == disc[0]).all() and disc[0].max() > 100  # lit from above, uniform
    tiny, _ = deterministic(models, group("<scale x='1' y='1e-300' z='1'/>"))
    assert np.array_equal(tiny, image)


@pytest.mark.parametrize("factors", [(-1, 1, 1), (-1, -1, -1), (1, -2, 0.5)])
def test_negative_scales_render_finite_and_deterministic(models, factors):
    x, y, z = factors
    image, ids = deterministic(models, group(f"<scale x='{x}' y='{y}' z='{z}'/>"))
    assert (ids > 0).sum() > 30 and image[ids > 0].max() > 50


@pytest.mark.parametrize("scale", [1e-6, 1e-9, 1e20])
def test_tiny_and_huge_models_light_like_unit_ones(models, scale):
    """The same scene shrunk or grown by ``scale`` (model, camera, near and far) is the same
    picture.  Before, the cofactor normals (scale**2) went below the shading's zero threshold
    at 1e-6 (unlit: ambient only) and overflowed float32 at 1e20 (triangles dropped)."""
    def at(k):
        camera = (f"<position x='{1.2 * k}' y='{1.9 * k}' z='{2.9 * k}'/>"
                  f"<lookAt x='0' y='0' z='0'/><projection fov='60' near='{0.5 * k}' "
                  f"far='{100 * k}'/>")
        return deterministic(models, group(f"<scale x='{k}' y='{k}' z='{k}'/>"), camera=camera)

    unit, ids = at(1.0)
    image, _ = at(scale)
    assert (ids > 0).sum() > 100
    assert mae(image, unit) <= 0.5


def test_timed_scale_through_zero_is_finite(models):
    points = "".join(f"<point x='{v}' y='{v}' z='{v}'/>" for v in (1, 0, 1, 2))
    s = scene(models, group(f"<scale time='4'>{points}</scale>"))
    covered = []
    for t in np.linspace(0, 4, 17):  # t = 1 is exactly the zero scale
        _, ids = checked(s, float(t))
        covered.append((ids > 0).sum())
        assert np.isfinite(s.arrays.world).all() and np.isfinite(s.arrays.spheres).all()
    assert covered[4] == 0 and max(covered) > 100


# --------------------------------------------------------------------------- Bezier patches


@pytest.mark.parametrize("model", ["dome", "far_dome", "line", "point"])
def test_collapsed_bezier_patches_render_finite(models, model, caplog):
    """Patches with a collapsed edge (at the origin and at 1e5), and ones collapsed to a line or
    a point, tessellated, written, read back and drawn lit from both sides."""
    caplog.set_level(logging.WARNING)
    body = group("", f"{model}.3d")
    if model == "far_dome":
        body = group("<translate x='-1e5' y='-1e5' z='-1e5'/>", "far_dome.3d")
    both_sides = ("<lights><light type='directional' dirX='0.3' dirY='0.5' dirZ='1'/>"
                  "<light type='directional' dirX='-0.3' dirY='0.5' dirZ='-1'/></lights>")
    s = scene(models, body, lights=both_sides)
    image, ids = checked(s, options=RenderOptions(axes=False, cull_back=False), caplog=caplog)
    again, _ = checked(s, options=RenderOptions(axes=False, cull_back=False))
    assert np.array_equal(image, again)
    if "dome" in model:
        assert (ids > 0).sum() > 50 and image[ids > 0].max() > 100
    if model == "far_dome":  # the same picture as the dome at the origin
        near, _ = checked(scene(models, group("", "dome.3d"), lights=both_sides, name="near.xml"),
                          options=RenderOptions(axes=False, cull_back=False))
        assert mae(image, near) <= 1.0


# --------------------------------------------------------------------------- Catmull-Rom loops


def _loop(points, align="true", period=6) -> str:
    pts = "".join(f"<point x='{x}' y='{y}' z='{z}'/>" for x, y, z in points)
    return f"<translate time='{period}' align='{align}'>{pts}</translate>"


_DEGENERATE_LOOPS = {
    "repeated points": [(0, 0, 0), (0, 0, 0), (2, 0, 0), (2, 0, 0), (0, 0, -2)],
    "tangent along up": [(0, -2, 0), (0, 0, 0), (0, 2, 0), (0, 0, 0.001)],
    "vertical circle": [(2, 0, 0), (0, 2, 0), (-2, 0, 0), (0, -2, 0)],
    "all points equal": [(1, 1, 1)] * 4,
}


@pytest.mark.parametrize("name", list(_DEGENERATE_LOOPS))
def test_degenerate_catmull_rom_loops_render_finite(models, name, caplog):
    """align="true" where the tangent vanishes or is parallel to up: at every sampled time the
    box's world matrix has an orthonormal, det +1 rotation and the frame renders."""
    caplog.set_level(logging.WARNING)
    body = group(_loop(_DEGENERATE_LOOPS[name]) + "<scale x='0.5' y='0.5' z='0.5'/>", "box.3d")
    s = scene(models, body)
    seen = 0
    for t in np.linspace(0, 6, 25):
        image, ids = checked(s, float(t), options=RenderOptions(axes=False), caplog=caplog)
        r = s.model_world()[0][:3, :3] / 0.5
        assert np.allclose(r.T @ r, np.eye(3), atol=1e-9, rtol=0) and np.linalg.det(r) > 0.999
        seen += (ids > 0).sum() > 0
    assert seen >= 20  # the box stays in view (and is drawn) almost all the time


# --------------------------------------------------------------------------- degenerate cameras


def _camera(eye, target, up=None) -> str:
    c = (f"<position x='{eye[0]}' y='{eye[1]}' z='{eye[2]}'/>"
         f"<lookAt x='{target[0]}' y='{target[1]}' z='{target[2]}'/>")
    return c + (f"<up x='{up[0]}' y='{up[1]}' z='{up[2]}'/>" if up else "")


_ASYMMETRIC = (group("<translate x='0' y='0' z='-1.5'/><scale x='0.4' y='0.4' z='0.4'/>")
               + group("<translate x='1.5' y='0' z='0'/><scale x='0.6' y='0.6' z='0.6'/>", "box.3d")
               + group("<scale x='0.8' y='0.8' z='0.8'/>"))


@pytest.mark.parametrize("up, neighbour", [
    ((0, 1, 0), (0, 5, 1e-6)),      # straight down with up +Y: as seen from just south
    ((0, -3, 0), (0, 5, 1e-6)),     # up -Y (not unit)
])
def test_camera_up_along_the_view_renders_as_its_neighbour(models, up, neighbour):
    """A camera straight above its target with up parallel to the view: the image is the
    documented limit (look_at: the eye moved a vanishing step towards +Z), equal to a camera a
    micro-step away -- not NaN, not an arbitrary turn.  Content is asymmetric so a turned
    picture would differ."""
    image, ids = deterministic(models, _ASYMMETRIC, camera=_camera((0, 5, 0), (0, 0, 0), up))
    near, _ = deterministic(models, _ASYMMETRIC, camera=_camera(neighbour, (0, 0, 0), up))
    assert (ids > 0).sum() > 100
    assert mae(image, near) <= 0.5


def test_camera_on_its_look_at_point_looks_down_minus_z(models):
    """position == lookAt: the documented default view direction -Z (OpenGL's), the same
    picture as a camera at that point looking at a point in -Z."""
    image, ids = deterministic(models, _ASYMMETRIC, camera=_camera((0.2, 0.1, 6), (0.2, 0.1, 6)))
    ahead, _ = deterministic(models, _ASYMMETRIC, camera=_camera((0.2, 0.1, 6), (0.2, 0.1, 5)))
    assert (ids > 0).sum() > 100
    assert np.array_equal(image, ahead)


@pytest.mark.parametrize("make, kind", [(OrbitalController, "orbital"),
                                        (FreeController, "free"),
                                        (ThirdPersonController, "thirdperson")])
@pytest.mark.parametrize("camera", [_camera((0, 8, 0), (0, 0, 0)),
                                    _camera((1, 2, 3), (1, 2, 3))])
def test_camera_controllers_on_degenerate_cameras_stay_finite(models, make, kind, camera):
    """Every key held on a camera on its target, or straight above it: the controllers move
    it to finite places and the scene's view stays a rotation."""
    s = scene(models, group(""), camera=camera)
    controller = make(s.camera)
    keys = {"up", "down", "left", "right", "w", "a", "s", "d", "space", "shift", "zoom_in"}
    for held in (keys, {"up"}, {"w"}, set()):
        controller.update(1 / 60, Inputs(held, drag=(3.0, -2.0), wheel=1.0))
        assert np.isfinite(s.camera.position).all() and np.isfinite(s.camera.look_at).all()
        r = s.view_matrix()[:3, :3]
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-12, rtol=0)
    checked(s)


def test_sphere_seen_exactly_from_above_has_no_holes(models):
    """Straight above the pole, the fan of pole triangles meets at a pixel corner and its 45
    degree edges pass (within rounding) through pixel centres: with the top-left rule each such
    pixel belongs to exactly one triangle (the soft backend used to leave holes there)."""
    s = scene(models, group("<scale x='0.8' y='0.8' z='0.8'/>"),
              camera=_camera((0, 5, 0), (0, 0, 0)))
    _, ids = checked(s)
    covered = ids > 0
    inner = covered[:-2, 1:-1] & covered[2:, 1:-1] & covered[1:-1, :-2] & covered[1:-1, 2:]
    assert not (inner & ~covered[1:-1, 1:-1]).any()
