"""Scenes as entities: the esper wrapper, transforms, animation, bounds, culling and picking."""

from __future__ import annotations

import math
from pathlib import Path

import esper
import numpy as np
import pytest

from engine.core.bounds import bounding_sphere, centroid_sphere
from engine.core.camera import look_at, perspective
from engine.core.curves import CurveSet
from engine.core.steps import CurveTranslate, Rotate, Scale, TimedRotate, TimedScale, Translate
from engine.core.transforms import rotations, scalings, translations
from engine.ecs import Name, Scene, WorldTransform
from engine.io.scene_desc import AssetRef, CameraDesc, GroupDesc, ModelDesc, SceneDesc
from generator.registry import default_registry
from engine.io import write_3d


@pytest.fixture
def ball(tmp_path) -> Path:
    """A unit sphere model file in a temporary folder."""
    write_3d(tmp_path / "ball.3d", default_registry().get("sphere")(radius=1.0, slices=12, stacks=6))
    return tmp_path


def model(folder, name="", file="ball.3d"):
    return ModelDesc(AssetRef(file, folder), name=name)


def scene_of(folder, *groups, camera=None) -> Scene:
    camera = camera or CameraDesc(np.array([0.0, 0.0, 20.0]), np.zeros(3))
    return Scene(SceneDesc(folder / "scene.xml", camera=camera, groups=list(groups)))


def world_of(scene, name):
    for entity, (n, w) in scene.query(Name, WorldTransform):
        if n.name == name:
            return w.matrix
    raise KeyError(name)


# --------------------------------------------------------------------------- esper wrapper


def test_two_scenes_never_see_each_other(ball):
    a = scene_of(ball, GroupDesc(models=[model(ball, "a1"), model(ball, "a2")]))
    b = scene_of(ball, GroupDesc(models=[model(ball, "b1")]))
    before = esper.current_world
    assert sorted(n.name for _, n in a.query(Name)) == ["a1", "a2"]
    assert [n.name for _, n in b.query(Name)] == ["b1"]
    assert esper.current_world == before  # the caller's world is left as it was
    a.update(1.0)
    assert a.total_models == 2 and b.total_models == 1


# --------------------------------------------------------------------------- transforms


def test_steps_apply_in_document_order(ball):
    steps_tr = (Translate([5, 0, 0]), Rotate(90, [0, 1, 0]))
    steps_rt = (Rotate(90, [0, 1, 0]), Translate([5, 0, 0]))
    s = scene_of(ball, GroupDesc(steps=steps_tr, models=[model(ball, "tr")]),
                 GroupDesc(steps=steps_rt, models=[model(ball, "rt")]))
    expected_tr = translations([5, 0, 0])[0] @ rotations(math.pi / 2, [0, 1, 0])[0]
    expected_rt = rotations(math.pi / 2, [0, 1, 0])[0] @ translations([5, 0, 0])[0]
    assert np.allclose(world_of(s, "tr"), expected_tr)
    assert np.allclose(world_of(s, "rt"), expected_rt)
    assert np.allclose(world_of(s, "rt")[:3, 3], [0, 0, -5])  # +X rotated 90 deg about Y


def test_world_is_parent_times_local_and_static_subtrees_stay_put(ball):
    child = GroupDesc(steps=(Scale([2, 2, 2]),), models=[model(ball, "child")])
    spinning = GroupDesc(steps=(Translate([0, 3, 0]), TimedRotate(4.0, [0, 0, 1])), children=[child])
    still = GroupDesc(steps=(Translate([7, 0, 0]),), models=[model(ball, "still")])
    s = scene_of(ball, spinning, still)
    static_world = world_of(s, "still").copy()
    for t in (0.0, 1.0, 2.5):
        s.update(t)
        expected = (translations([0, 3, 0])[0] @ rotations(2 * math.pi * t / 4, [0, 0, 1])[0]
                    @ scalings([2, 2, 2])[0])
        assert np.allclose(world_of(s, "child"), expected)
        assert np.array_equal(world_of(s, "still"), static_world)
    arrays = s.arrays
    assert arrays.dynamic.sum() == 2  # the spinning group and its child only
    for start, dynamic_end, end in arrays.levels:  # moving rows first, static rows never touched
        assert arrays.dynamic[start:dynamic_end].all() and not arrays.dynamic[dynamic_end:end].any()


@pytest.mark.parametrize("clockwise, sign", [(False, 1), (True, -1)])
def test_timed_rotation_is_counter_clockwise_unless_clockwise(ball, clockwise, sign):
    s = scene_of(ball, GroupDesc(steps=(TimedRotate(8.0, [0, 1, 0], clockwise), Translate([1, 0, 0])),
                                 models=[model(ball, "m")]))
    s.update(2.0)  # a quarter turn
    assert np.allclose(world_of(s, "m")[:3, 3], [0, 0, -sign * 1.0])


# --------------------------------------------------------------------------- Catmull-Rom


LOOP = np.array([[0, 0, 4], [4, 0, 0], [0, 0, -4], [-4, 10, 0.0]])


def test_catmull_rom_passes_through_its_points_in_time():
    curves = CurveSet([LOOP], [10.0])
    for k in range(4):
        pos, _ = curves.evaluate(k * 10.0 / 4)
        assert np.allclose(pos[0], LOOP[k])
    pos0, _ = curves.evaluate(0.0)
    pos1, _ = curves.evaluate(10.0 - 1e-9)
    assert np.allclose(pos0, pos1, atol=1e-6)  # closed loop


def test_catmull_rom_derivative_is_exact():
    curves = CurveSet([LOOP], [10.0])
    for t in (0.3, 3.7, 6.2, 9.1):
        h = 1e-6
        _, deriv = curves.evaluate(t)
        numeric = (curves.evaluate(t + h)[0] - curves.evaluate(t - h)[0]) / (2 * h)
        # d/dt = d/dlt * N / period
        assert np.allclose(deriv[0] * 4 / 10.0, numeric[0], rtol=1e-5, atol=1e-7)


def _curve_scene(ball, align=True, points=LOOP):
    return scene_of(ball, GroupDesc(steps=(CurveTranslate(10.0, points, align),),
                                    models=[model(ball, "m")]))


def test_align_is_a_pure_function_of_time(ball):
    one = _curve_scene(ball)
    one.update(37.5)
    many = _curve_scene(ball)
    for t in np.linspace(0, 37.5, 10_001):
        many.update(t)
    assert np.array_equal(world_of(one, "m"), world_of(many, "m"))


def test_aligned_frame_follows_the_tangent_and_is_a_rotation(ball):
    s = _curve_scene(ball)
    curves = CurveSet([LOOP], [10.0])
    for t in np.linspace(0, 10, 41):
        s.update(t)
        m = world_of(s, "m")
        r = m[:3, :3]
        assert np.allclose(r.T @ r, np.eye(3), atol=1e-9) and np.linalg.det(r) > 0.999
        tangent = curves.evaluate(t)[1][0]
        assert np.allclose(r[:, 0], tangent / np.linalg.norm(tangent))


def test_horizontal_loop_keeps_up_like_the_original(ball):
    flat = LOOP * [1, 0, 1]
    s = _curve_scene(ball, points=flat)
    for t in (0.0, 1.3, 4.4, 9.9):
        s.update(t)
        assert np.allclose(world_of(s, "m")[:3, 1], [0, 1, 0])


def test_repeated_points_and_vertical_tangents_stay_finite(ball):
    pts = np.array([[0, 0, 0], [0, 0, 0], [0, 5, 0], [0, 10, 0], [0, 10, 0], [1, 5, 0.0]])
    s = _curve_scene(ball, points=pts)
    for t in np.linspace(0, 10, 61):
        s.update(t)
        assert np.isfinite(world_of(s, "m")).all()


def test_long_times_animate_as_smoothly_as_short_ones(ball):
    s = _curve_scene(ball, align=False)

    def step(t):
        s.update(t)
        a = world_of(s, "m")[:3, 3].copy()
        s.update(t + 1 / 60)
        return np.linalg.norm(world_of(s, "m")[:3, 3] - a)

    # t = 1e7 is a whole number of periods from t = 0 (period 10 s)
    assert step(1e7) == pytest.approx(step(0.0), rel=1e-4)
    assert step(1e7 + 3.3) == pytest.approx(step(3.3), rel=1e-4)


def test_timed_scale_is_a_loop_of_scale_factors(ball):
    pts = np.array([[1, 1, 1], [2, 2, 2], [3, 3, 3], [2, 2, 2.0]])
    s = scene_of(ball, GroupDesc(steps=(TimedScale(4.0, pts),), models=[model(ball, "m")]))
    s.update(1.0)
    assert np.allclose(np.diag(world_of(s, "m"))[:3], 2.0)


# --------------------------------------------------------------------------- bounds


@pytest.mark.parametrize("name, params", [
    ("cone", dict(radius=1.0, height=3.0, slices=16, stacks=4)),
    ("cylinder", dict(radius=0.5, height=4.0, slices=16, stacks=2, multi_textured=False)),
    ("box", dict(length=2.0, divisions=3, multi_textured=False)),
])
def test_mesh_spheres_are_tighter_than_the_originals_and_enclose(name, params):
    p = default_registry().get(name)(**params).positions
    c, r = bounding_sphere(p)
    _, r_orig = centroid_sphere(p)
    assert r <= r_orig + 1e-12
    assert np.linalg.norm(p - c, axis=1).max() <= r + 1e-12
    if name == "cone":  # the minimum sphere passes through the apex and the base rim: r = 5/3
        assert r < 0.96 * r_orig and r == pytest.approx(5 / 3, rel=0.02)


def test_real_model_sphere_is_tighter(shared):
    from engine.io import read_obj

    p = read_obj(shared / "seed-project" / "models" / "bunny.obj").positions
    _, r = bounding_sphere(p)
    _, r_orig = centroid_sphere(p)
    assert r < r_orig


def test_entity_and_group_spheres(ball):
    s = scene_of(ball, GroupDesc(models=[model(ball, "a")], children=[
        GroupDesc(steps=(Translate([10, 0, 0]), Scale([1, 3, 2])), models=[model(ball, "b")])]))
    arrays = s.arrays
    spheres = {name: arrays.spheres[len(arrays.entity) + i]
               for i, e in enumerate(arrays.model_entity.tolist())
               for name in [s.name_of[e]]}
    assert np.allclose(spheres["b"][:3], [10, 0, 0]) and spheres["b"][3] == pytest.approx(3.0)
    root = arrays.spheres[0]
    for sph in spheres.values():  # the group's sphere holds its children's
        assert np.linalg.norm(sph[:3] - root[:3]) + sph[3] <= root[3] + 1e-9


# --------------------------------------------------------------------------- culling


def test_culling_hides_what_is_behind_and_whole_subtrees(ball):
    camera = CameraDesc(np.array([0.0, 0.0, 10.0]), np.zeros(3))
    front = GroupDesc(models=[model(ball, "front")])
    behind = GroupDesc(steps=(Translate([0, 0, 30]),), models=[model(ball, "behind")],
                       children=[GroupDesc(models=[model(ball, "behind-child")])])
    s = scene_of(ball, front, behind, camera=camera)
    s.update(0.0)
    drawn = {s.name_of[int(e)] for e in s.arrays.model_entity[s.visible_models()]}
    assert drawn == {"front"}
    assert (s.drawn_models, s.total_models) == (1, 3)


def test_frustum_edges(ball):
    camera = CameraDesc(np.array([0.0, 0.0, 10.0]), np.zeros(3), fov_deg=60, near=1, far=100)
    half_width = 10 * math.tan(math.radians(30))  # at the origin's depth (square window)
    groups = [GroupDesc(steps=(Translate([x, 0, 0]),), models=[model(ball, f"x{x:g}")])
              for x in (half_width + 0.9, half_width + 1.5)]
    s = scene_of(ball, *groups, camera=camera)
    s.update(0.0)
    drawn = {s.name_of[int(e)] for e in s.arrays.model_entity[s.visible_models()]}
    assert drawn == {f"x{half_width + 0.9:g}"}  # sphere of radius 1 still touches the frustum


# --------------------------------------------------------------------------- picking


def test_pick_reads_the_right_pixel(ball):
    s = scene_of(ball, GroupDesc(models=[model(ball, "target"), model(ball)]))
    named, unnamed = (int(e) for e in s.arrays.model_entity)
    ids = np.zeros((4, 6), dtype=np.uint32)
    ids[0, 5] = named   # top-right pixel only
    ids[3, 0] = unnamed
    assert s.pick(5, 0, ids).name == "target"   # (x, y) from the top-left, no off-by-one
    assert s.pick(5, 1, ids) is None
    assert s.pick(0, 3, ids).entity == unnamed and s.pick(0, 3, ids).name == ""
    assert s.pick(6, 0, ids) is None and s.pick(-1, 0, ids) is None


# --------------------------------------------------------------------------- camera


def test_camera_matrices_match_glm_and_survive_degenerate_input():
    from pyglm import glm

    view = look_at([10, 20, 8], [0, 0, 0], [0, 1, 0])
    ref = np.array(glm.lookAt(glm.vec3(10, 20, 8), glm.vec3(0), glm.vec3(0, 1, 0)))
    assert np.allclose(view, ref, atol=1e-5)
    proj = perspective(60, 1.5, 1, 1000)
    assert np.allclose(proj, np.array(glm.perspective(glm.radians(60), 1.5, 1, 1000)), atol=1e-5)
    assert np.isfinite(look_at([0, 5, 0], [0, 0, 0], [0, 1, 0])).all()  # up along the view
    assert np.isfinite(look_at([1, 1, 1], [1, 1, 1])).all()            # eye on the target


def test_missing_camera_frames_the_scene(ball):
    s = Scene(SceneDesc(ball / "s.xml", camera=None, groups=[
        GroupDesc(steps=(Translate([100, 0, 0]),), models=[model(ball, "far")])]))
    s.update(0.0)
    assert s.drawn_models == 1
    assert np.allclose(s.camera.look_at, [100, 0, 0])


def test_path_polyline_stays_within_its_error_bound():
    rng = np.random.default_rng(5)
    loops = [rng.normal(size=(int(n), 3)) * 30 for n in rng.integers(4, 12, 15)]
    loops.append(np.array([[0, 0, 4], [4, 0, 0], [0, 0, -4], [-4, 0, 0.0]]))  # a near-circle
    curves = CurveSet(loops, np.ones(len(loops)))
    for rel in (1e-2, 2e-4):
        which, phase, counts, pos = curves.polyline(rel)
        assert np.allclose(pos, curves.evaluate_at(which, phase)[0])
        start = 0
        for i, k in enumerate(counts.tolist()):
            idx = np.arange(start, start + k)
            nxt = np.roll(idx, -1)
            p0, p1 = phase[idx], phase[nxt]
            mid = ((p0 + np.where(p1 < p0, p1 + 1, p1)) / 2) % 1
            exact = curves.evaluate_at(np.full(k, i), mid)[0]
            gap = np.linalg.norm(exact - (pos[idx] + pos[nxt]) / 2, axis=1).max()
            assert gap <= rel * np.ptp(loops[i], axis=0).max()
            start += k
    coarse, fine = curves.polyline(1e-2)[2].sum(), curves.polyline(2e-4)[2].sum()
    assert fine > 4 * coarse  # halving the error costs about sqrt(2) more samples per segment


def test_lod_levels_bound_their_error_and_save_triangles():
    from engine.core.simplify import cluster_simplify, lod_chain

    mesh = default_registry().get("sphere")(radius=2.0, slices=48, stacks=24)
    chain = lod_chain(mesh)
    assert len(chain) >= 2
    counts = [mesh.triangle_count] + [level.mesh.triangle_count for level in chain]
    assert all(a > b for a, b in zip(counts, counts[1:]))
    for cells in (16, 8):
        level, error = cluster_simplify(mesh, cells)
        assert error <= np.sqrt(3) * 4.0 / cells  # a vertex moves at most a cell's diagonal
        assert np.isfinite(level.normals).all() and level.triangle_count > 0


def test_far_models_draw_coarser_levels_with_the_same_picture(ball):
    from engine.core.frame import RenderOptions
    from engine.ecs.frame import build_frame
    from engine.render import metrics
    from engine.render.offscreen import render

    write_3d(ball / "fine.3d", default_registry().get("sphere")(radius=1.0, slices=48, stacks=24))
    near = GroupDesc(models=[model(ball, "near", "fine.3d")])
    far = GroupDesc(steps=(Translate([0, 0, -400]),), models=[model(ball, "far", "fine.3d")])
    s = scene_of(ball, near, far, camera=CameraDesc(np.array([0.0, 0.0, 6.0]), np.zeros(3),
                                                    far=2000.0))
    s.update(0.0)
    frame = build_frame(s, 128, 128)
    handles = {int(b.mesh) for b in frame.batches}
    base = [h for h in s.meshes.base_handles() if s.meshes.names[h].endswith("fine.3d")][0]
    assert base in handles and len(handles) == 2  # the near ball in full, the far one coarser
    with_lod = render(s, 0.0, size=(128, 128), options=RenderOptions(axes=False, curves=False))
    without = render(s, 0.0, size=(128, 128),
                     options=RenderOptions(axes=False, curves=False, lod=False))
    assert metrics.mae(with_lod, without) < 0.05


@pytest.mark.parametrize("groups", [
    [GroupDesc()],
    [GroupDesc(children=[GroupDesc(), GroupDesc()])],
    [GroupDesc(steps=(TimedRotate(4.0, np.array([0.0, 1.0, 0.0])),))],
])
def test_scenes_without_models_have_empty_bounds_and_no_nan(ball, groups):
    """Groups with nothing in them (the original's empty-group NaN, SEED_FEATURES 9.10): empty
    spheres (radius -1), finite centres, no floating-point warning, a black frame."""
    import warnings

    from engine.render.offscreen import render

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        scene = scene_of(ball, *groups)
        scene.update(1.0)
        image = render(scene, 1.0, size=(16, 16))
    assert np.isfinite(scene.arrays.spheres).all()
    assert (scene.arrays.spheres[:, 3] < 0).all()
    assert scene.drawn_models == 0
    assert image.shape == (16, 16, 3)


def test_a_still_scene_keeps_its_frame_while_nothing_changes(ball):
    """Issue 16, part 2: a still view of a still scene costs no frame building; whatever the
    frame depends on (camera, size, options, a culling answer, the model tables) makes a new
    one, and a scene with something moving never reuses its frame."""
    from engine.core.frame import RenderOptions
    from engine.ecs.frame import build_frame

    still = scene_of(ball, GroupDesc(steps=(Translate((1.0, 0.0, 0.0)),),
                                     models=[model(ball, "a")]),
                     GroupDesc(steps=(Translate((-1.0, 0.0, 0.0)),), models=[model(ball, "b")]))
    still.update(0.0)
    first = build_frame(still, 64, 48)
    still.update(1.0)
    assert build_frame(still, 64, 48) is first
    assert build_frame(still, 64, 64) is not first                       # size
    assert build_frame(still, 64, 48, RenderOptions(axes=False)) is not first  # options
    again = build_frame(still, 64, 48)
    still.camera.position = np.array([0.0, 0.0, 30.0])                   # camera
    still.update(1.0)
    moved = build_frame(still, 64, 48)
    assert moved is not again and not np.array_equal(moved.view, again.view)
    # the same models still in view: a new frame on the same batches (nothing to rebuild)
    assert moved.batches is again.batches
    still.camera.look_at = np.array([0.0, 0.0, 60.0])    # looking away: culled, a new answer
    still.update(1.0)
    away = build_frame(still, 64, 48)
    assert away is not moved and len(away.batches) == 0
    still.materials = still.materials.copy()                             # the model tables
    still.materials[:, 0:3] = 0.25
    still.camera.look_at = np.zeros(3)
    still.update(1.0)
    tinted = build_frame(still, 64, 48)
    assert tinted is not moved and np.allclose(tinted.batches[0].materials[:, 0:3], 0.25)
    assert tinted.batches is not moved.batches

    spinning = scene_of(ball, GroupDesc(steps=(TimedRotate(4.0, (0.0, 1.0, 0.0)),),
                                        models=[model(ball, "c")]))
    spinning.update(0.0)
    a = build_frame(spinning, 64, 48)
    spinning.update(0.0)
    b = build_frame(spinning, 64, 48)
    assert a is not b and a.batches is not b.batches
