"""Numerical stress tests of large worlds and long times, end to end (docs/NUMERICS.md).

* The same scene translated by 1e7 renders the same image as at the origin, with both backends,
  overlay lines (Catmull-Rom paths) included, with the same culling and levels of detail.
* Animations at t = 1e7 s move as they do at small t (timed rotate, timed scale, Catmull-Rom
  translate with and without align), and so does an animated object 1e7 away: no jitter.

The gl backend runs on Mesa llvmpipe through EGL; as in tests/test_gl_backend.py its tests skip
on a user's machine without a GL context but FAIL in CI (CI=true), where a missing context is a
broken setup.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from engine.core.frame import RenderOptions, lines_clip_matrix, paths_clip_matrices
from engine.ecs import load_scene
from engine.ecs.frame import build_frame, choose_lods
from engine.io import write_3d
from engine.render.metrics import mae
from engine.render.offscreen import render, render_frame
from generator.registry import default_registry

SIZE = (96, 72)
FAR = [(1e7, 1e7, 1e7), (-1e7, 3e7, 1e7)]
NO_AXES = RenderOptions(axes=False)  # the axes stay at the world's origin, the scene moves


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("stress_worlds")
    registry = default_registry()
    write_3d(folder / "sphere.3d", registry.get("sphere")(radius=1, slices=24, stacks=12))
    write_3d(folder / "box.3d", registry.get("box")(length=1, divisions=2, multi_textured=False))
    write_3d(folder / "plane.3d", registry.get("plane")(length=20, divisions=4))
    return folder


def world(offset, lights: bool = True, camera=(0.37, 4.1, 9.7)) -> str:
    """A floor, a sphere on a timed rotation, a box on an aligned Catmull-Rom loop (drawn as a
    path overlay), a timed scale, point and spot lights, all translated by ``offset``.  The
    camera is off the axes so no edge lies exactly on a pixel boundary (such ties go either way
    under any rounding)."""
    x, y, z = offset
    cx, cy, cz = camera
    lit = (f"<lights><light type='point' posX='{x + 3}' posY='{y + 5}' posZ='{z + 4}'/>"
           f"<light type='spot' posX='{x - 2}' posY='{y + 6}' posZ='{z}' dirX='0.3' dirY='-1' "
           f"dirZ='0' cutoff='40'/></lights>") if lights else ""
    loop = "".join(f"<point x='{px}' y='{py}' z='{pz}'/>" for px, py, pz in
                   [(-4, 1, 0), (0, 2, -4), (4, 1, 0), (0, 0.5, 4)])
    grow = "".join(f"<point x='{v}' y='{v}' z='{v}'/>" for v in (0.3, 0.6, 0.9, 0.6))
    return f"""<world><window width='{SIZE[0]}' height='{SIZE[1]}'/><camera>
<position x='{x + cx}' y='{y + cy}' z='{z + cz}'/>
<lookAt x='{x + 0.11}' y='{y - 0.07}' z='{z + 0.05}'/>
<projection fov='60' near='1' far='200'/></camera>{lit}
<group><transform><translate x='{x}' y='{y}' z='{z}'/></transform>
 <models><model file='plane.3d'/></models>
 <group><transform><translate x='0' y='1' z='0'/><rotate time='7' x='0' y='1' z='0'/>
   <translate x='3' y='0' z='0'/></transform><models><model file='sphere.3d'/></models></group>
 <group><transform><translate time='5' align='true'>{loop}</translate></transform>
   <models><model file='box.3d'/></models></group>
 <group><transform><translate x='-3' y='1' z='-2'/><scale time='3'>{grow}</scale></transform>
   <models><model file='sphere.3d'/></models></group>
</group></world>"""


def load(folder, text: str, name: str):
    (folder / name).write_text(text)
    return load_scene(folder / name)


# --------------------------------------------------------------------------- translation


@pytest.mark.parametrize("lights", [True, False], ids=["lit", "wireframe"])
@pytest.mark.parametrize("offset", FAR, ids=["1e7", "mixed"])
def test_large_world_renders_like_the_origin_soft(folder, lights, offset):
    home = load(folder, world((0, 0, 0), lights), "home.xml")
    far = load(folder, world(offset, lights), "far.xml")
    for t in (1.3, 1.3 + 1 / 60):
        assert mae(render(far, t, backend="soft", options=NO_AXES),
                   render(home, t, backend="soft", options=NO_AXES)) <= 1.0


@pytest.mark.parametrize("lights", [True, False], ids=["lit", "wireframe"])
def test_large_world_renders_like_the_origin_gl(folder, gl, lights):
    home = load(folder, world((0, 0, 0), lights), "home.xml")
    far = load(folder, world(FAR[1], lights), "far.xml")
    for t in (1.3, 1.3 + 1 / 60):
        here = render(home, t, backend=gl, options=NO_AXES)
        assert mae(render(far, t, backend=gl, options=NO_AXES), here) <= 1.0
        assert mae(here, render(home, t, backend="soft", options=NO_AXES)) <= 2.0  # sanity


def _centroid(ids: np.ndarray, entity: int) -> np.ndarray:
    ys, xs = np.nonzero(ids == entity)
    assert len(xs) > 20
    return np.array([xs.mean(), ys.mean()])


@pytest.mark.parametrize("backend", ["soft", "gl"])
def test_no_jitter_of_an_animated_object_far_away(folder, request, backend):
    """The rotating sphere's drawn position (the centroid of its pixels in the id buffer) over a
    few frames at 1/60 s, 1e7 from the origin, follows the same track as at the origin."""
    if backend == "gl":
        request.getfixturevalue("gl")
    home = load(folder, world((0, 0, 0)), "home.xml")
    far = load(folder, world(FAR[0]), "far.xml")
    entity = {}
    for s in (home, far):  # the rotating sphere: the model of the group with the timed rotate
        row = next(i for i, steps in enumerate(s.arrays.steps)
                   if any(type(step).__name__ == "TimedRotate" for step in steps))
        entity[id(s)] = int(s.arrays.model_entity[list(s.arrays.model_group).index(row)])
    track = {id(s): [] for s in (home, far)}
    for k in range(6):
        t = 2.0 + k / 60
        for s in (home, far):
            ids = render_frame(s, t, backend=backend, options=NO_AXES).read_ids()
            track[id(s)].append(_centroid(ids, entity[id(s)]))
    a, b = np.array(track[id(home)]), np.array(track[id(far)])
    assert np.abs(a - b).max() <= 0.05  # pixels
    assert np.abs(np.diff(a, axis=0) - np.diff(b, axis=0)).max() <= 0.05


def test_frame_data_is_camera_relative_and_translation_invariant(folder):
    """What the backends receive: model matrices minus the eye, the view's rotation, the
    visible set, the chosen levels of detail and the paths' and overlay lines' float32 clip
    coordinates are those of the scene at the origin."""
    home = load(folder, world((0, 0, 0)), "home.xml")
    far = load(folder, world(FAR[1]), "far.xml")
    options = RenderOptions(axes=False, curves=True)
    frames = []
    for s in (home, far):
        s.aspect = SIZE[0] / SIZE[1]
        s.update(1.7)
        frames.append(build_frame(s, *SIZE, options))
    fh, ff = frames
    assert np.array_equal(home.visible_models(), far.visible_models())
    # the eye and target at 3e7 are themselves rounded to 3.7e-9, 10 units apart
    assert np.allclose(fh.view[:3, :3], ff.view[:3, :3], atol=1e-8, rtol=0)
    assert [b.mesh for b in fh.batches] == [b.mesh for b in ff.batches]  # LOD choices
    for bh, bf in zip(fh.batches, ff.batches):
        rel_h, rel_f = bh.models.copy(), bf.models.copy()
        rel_h[:, :3, 3] -= fh.camera_position
        rel_f[:, :3, 3] -= ff.camera_position
        assert np.allclose(rel_h, rel_f, atol=1e-7, rtol=0)
    assert len(fh.paths) == len(ff.paths) > 0
    for dh, df in zip(fh.paths, ff.paths):  # each path draw as the backends transform it
        assert np.array_equal(dh.which, df.which) and np.array_equal(dh.level, df.level)
        clips = []
        for frame, draw in ((fh, dh), (ff, df)):
            points, rows, _ = draw.vertices()
            m32 = paths_clip_matrices(frame, draw.frames)[draw.frame_of[rows]]
            p32 = np.c_[points, np.ones(len(points))].astype(np.float32)
            clip = np.einsum("nij,nj->ni", m32, p32)
            clips.append(clip[:, :2] / clip[:, 3:])
        assert np.abs(clips[0] - clips[1]).max() * SIZE[1] / 2 <= 1e-3  # pixels
    assert len(fh.overlays) == len(ff.overlays)
    for lh, lf in zip(fh.overlays, ff.overlays):  # each line set as the backends transform it
        clips = []
        for frame, lines in ((fh, lh), (ff, lf)):
            anchor, _ = lines.anchor(frame.camera_position)
            p = (lines.points - anchor).astype(np.float32)
            clip = np.c_[p, np.ones(len(p), np.float32)] @ lines_clip_matrix(frame, anchor).T
            clips.append(clip[:, :2] / clip[:, 3:])
        assert np.abs(clips[0] - clips[1]).max() * SIZE[1] / 2 <= 1e-3  # pixels


def test_culling_and_lod_at_1e7_are_those_at_the_origin(folder):
    """Spheres scattered across the frustum's edges and at many distances: the frustum test
    (planes of P V in float64) and the LOD choice give the same answers 1e7 away."""
    rng = np.random.default_rng(11)
    spots = rng.uniform([-60, -40, -150], [60, 40, 5], size=(300, 3))

    def scene(offset, name):
        x, y, z = offset
        groups = "".join(
            f"<group><transform><translate x='{x + a}' y='{y + b}' z='{z + c}'/></transform>"
            f"<models><model file='sphere.3d'/></models></group>" for a, b, c in spots)
        return load(folder, f"<world><window width='{SIZE[0]}' height='{SIZE[1]}'/><camera>"
                    f"<position x='{x + 0.3}' y='{y + 0.2}' z='{z + 10}'/>"
                    f"<lookAt x='{x}' y='{y}' z='{z - 1}'/><projection fov='50' near='1' "
                    f"far='120'/></camera>{groups}</world>", name)

    home, far = scene((0, 0, 0), "cull_home.xml"), scene(FAR[0], "cull_far.xml")
    for s in (home, far):
        s.aspect = SIZE[0] / SIZE[1]
        s.update(0.0)
    visible = home.visible_models()
    assert 0 < len(visible) < len(spots)
    assert np.array_equal(visible, far.visible_models())
    mesh = home.arrays.model_mesh[visible]
    lods = choose_lods(home, visible, mesh, SIZE[1])
    assert len(set(lods.tolist())) > 1  # several levels in use
    assert np.array_equal(lods, choose_lods(far, visible, far.arrays.model_mesh[visible], SIZE[1]))


# --------------------------------------------------------------------------- long times


def _animated(folder, steps: str, name: str):
    return load(folder, f"<world><camera><position x='0' y='5' z='20'/><lookAt x='0' y='0' z='0'/>"
                f"</camera><group><transform>{steps}</transform><models>"
                f"<model file='sphere.3d'/></models></group></world>", name)


def _points(pts) -> str:
    return "".join(f"<point x='{x}' y='{y}' z='{z}'/>" for x, y, z in pts)


_LOOP = [(-4, 1, 0), (0, 2, -4), (4, 1, 0), (0, 0.5, 4), (1, 3, 1)]
_STEPS = {
    "timed rotate": "<rotate time='{p}' x='0.3' y='1' z='0.2'/><translate x='3' y='0' z='0'/>",
    "timed scale": "<scale time='{p}'>" + _points([(1, 1, 1), (2, 0.5, 1), (3, 3, 1),
                                                   (0.5, 2, 2)]) + "</scale>",
    "Catmull-Rom": "<translate time='{p}'>" + _points(_LOOP) + "</translate>",
    "aligned Catmull-Rom": "<translate time='{p}' align='true'>" + _points(_LOOP) + "</translate>",
}


def _matrix(s, t):
    s.update(t)
    return s.model_world()[0].copy()


@pytest.mark.parametrize("kind", list(_STEPS))
@pytest.mark.parametrize("period", [10.0, 0.5])  # 1e7 is a whole number of both periods
def test_long_times_move_as_short_ones(folder, kind, period):
    """At t = 1e7 + s the state of t = s, and the step to t + 1/60 is the step at small t: the
    same animation (no precision lost to the size of t)."""
    s = _animated(folder, _STEPS[kind].format(p=period), "long.xml")
    for small in (0.0, 0.3, 2.2):
        at_small, at_big = _matrix(s, small), _matrix(s, 1e7 + small)
        step_small = _matrix(s, small + 1 / 60) - at_small
        step_big = _matrix(s, 1e7 + small + 1 / 60) - at_big
        # 1e7 + s is itself rounded, by up to 9.3e-10 s: allow that much motion (and no more)
        rounding = 60 * np.abs(step_small).max() * np.spacing(1e7)
        assert np.allclose(at_big, at_small, rtol=0, atol=rounding + 1e-12)
        assert np.allclose(step_big, step_small, rtol=0, atol=2 * rounding + 1e-12)


@pytest.mark.parametrize("kind", list(_STEPS))
def test_long_times_with_short_periods_are_exact(folder, kind):
    """Periods that do not divide 1e7 (3 ms, 0.1 s, 1/3 s): the world matrix at t = 1e7 + 1/60
    is the one at the exactly reduced time (t mod period, in rational arithmetic).  Before, the
    phase of a 3 ms period was 2e-7 of a turn off at t = 1e7 (an angle error of 1.4e-6)."""
    t = 1e7 + 1 / 60
    for period in (3e-3, 0.1, 1 / 3):
        s = _animated(folder, _STEPS[kind].format(p=repr(period)), "short.xml")
        exact = Fraction(t) - math.floor(Fraction(t) / Fraction(period)) * Fraction(period)
        assert np.allclose(_matrix(s, t), _matrix(s, float(exact)), atol=1e-9, rtol=0), period


def test_long_time_renders_the_small_time_image(folder):
    s = load(folder, world((0, 0, 0)), "home.xml")
    # the periods are 7, 5 and 3 s: 1.05e7 is a whole number of all three
    for t in (0.4, 2.9):
        assert np.array_equal(render(s, 1.05e7 + t, backend="soft", options=NO_AXES),
                              render(s, t, backend="soft", options=NO_AXES))


@pytest.mark.parametrize("radius", [1e5, 1e6])
def test_a_large_path_seen_up_close_is_drawn_where_it_is(radius):
    """A circular Catmull-Rom orbit of radius 1e5 / 1e6 seen from 5 units away: the float32
    clip coordinates the backends compute for its segments are within 0.25 pixel of the exact
    ones (a planet drawn camera-relative sits on its drawn orbit; anchored at the orbit's
    centre it was 1.3 / 18 pixels off)."""
    from engine.core.camera import look_at, perspective
    from engine.core.frame import FrameData, LightData, Lines

    a = np.concatenate([np.linspace(-1e-3, 1e-3, 2001), [np.pi]])  # near the camera, and across
    pts = radius * np.stack([np.cos(a), np.zeros_like(a), np.sin(a)], 1)
    eye, target = np.array([radius, 2.0, 5.0]), np.array([radius, 0.0, 0.0])
    w, h = 1024, 768
    frame = FrameData(w, h, look_at(eye, target), perspective(60, w / h, 0.1, 1e9), eye,
                      LightData(), [], (), filled=False, lit=False)
    lines = Lines(np.concatenate([pts[:2000], pts[-1:], pts[:1]]), np.ones((1001, 3)))
    anchor, own = lines.anchor(eye)
    assert not own  # far too close for the set's own centre
    p32 = (lines.points - anchor).astype(np.float32)
    c32 = np.c_[p32, np.ones(len(p32), np.float32)] @ lines_clip_matrix(frame, anchor).T
    c64 = np.c_[lines.points, np.ones(len(p32))] @ frame.clip_from_world.T
    ndc64 = c64[:, :2] / c64[:, 3:]
    seen = (c64[:, 3] > 0.1) & (np.abs(ndc64) < 1).all(axis=1)
    error = np.abs(c32[seen, :2] / c32[seen, 3:] - ndc64[seen]).max() * h / 2
    assert seen.sum() > 100
    assert error <= 0.25


@pytest.mark.parametrize("offset", [(3e7, 3e7, 3e7), (1e8, 0.0, 0.0)])
def test_edges_on_pixel_boundaries_stay_put_far_away_soft(tmp_path, offset):
    """A wireframe box seen straight on, its edges exactly on pixel boundaries (fov 90 at
    distance 2: x = +-1 lands on ndc +-0.5): far from the origin the soft backend draws the same
    pixels, because its clip coordinates come from eye-relative positions (it used to multiply
    the absolute ones, and the rounding at 3e7 moved edges across pixel boundaries: MAE 3.9)."""
    write_3d(tmp_path / "b.3d", default_registry().get("box")(length=2, divisions=3,
                                                             multi_textured=False))

    def image(x, y, z):
        path = tmp_path / "w.xml"
        path.write_text(
            f"<world><window width='128' height='128'/><camera><position x='{x!r}' y='{y!r}' "
            f"z='{z + 2.0!r}'/><lookAt x='{x!r}' y='{y!r}' z='{z!r}'/><projection fov='90' "
            "near='0.5' far='100'/></camera><group><transform><translate "
            f"x='{x!r}' y='{y!r}' z='{z!r}'/></transform><models><model file='b.3d'/></models>"
            "</group></world>")
        return render(load_scene(path), 0.0, (128, 128), NO_AXES, "soft")

    home = image(0.0, 0.0, 0.0)
    assert (home == 255).all(axis=-1).sum() > 300  # the wireframe is there
    assert np.array_equal(image(*offset), home)
