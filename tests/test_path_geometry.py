"""Paths as geometry (engine.core.paths, issue 16 part 1): chunks and levels against the exact
Catmull-Rom curve, the per-frame choice (culling, level, near chunks), what crosses to the
backends per frame, and the pictures: LOD against full detail, gl against soft, indirect draws
against their CPU fallback."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.core.camera import look_at, perspective
from engine.core.curves import CurveSet
from engine.core.frame import FrameData, LightData, RenderOptions, paths_clip_matrices
from engine.core.paths import (CHUNK_SEGMENTS, PATH_PIXELS, PathDraw, build_levels,
                               choose_levels, chunk_spheres, stretch, strip_frames)
from engine.ecs import load_scene
from engine.ecs.frame import build_frame
from engine.io import write_3d
from engine.render.metrics import mae
from engine.render.offscreen import backend_for, render
from generator.registry import default_registry

SOLAR = (Path(__file__).resolve().parents[2] / "shared" / "seed-project" / "solar-system"
         / "scene.xml")


def _loops(seed: int = 3, n: int = 6):
    rng = np.random.default_rng(seed)
    loops = []
    for k in range(n):
        count = int(rng.integers(4, 19))
        a = np.sort(rng.uniform(0, 2 * np.pi, count))
        r = rng.uniform(1, 30) * (1 + 0.3 * rng.standard_normal(count))
        loops.append(np.stack([r * np.cos(a), rng.normal(0, 2, count), r * np.sin(a)], 1)
                     + rng.uniform(-50, 50, 3))
    return loops


def _draw_all(paths, level: int) -> PathDraw:
    frames = strip_frames(paths, np.tile(np.eye(4), (len(paths.loop_centre), 1, 1)),
                          np.arange(len(paths.loop_centre)))
    every = np.arange(len(paths))
    return PathDraw(paths, every, np.full(len(every), level), frames, paths.chunk_loop)


def test_every_level_follows_the_curve_within_its_error_and_chunks_join():
    loops = _loops()
    paths = build_levels(loops, np.ones(len(loops)), key="t")
    curves = CurveSet(loops, np.ones(len(loops)))
    dense_phase = np.linspace(0, 1, 4001)[:-1]
    assert paths.levels >= 3
    for level in range(paths.levels):
        start, end = _draw_all(paths, level).world_segments()
        chunk = np.repeat(np.arange(len(paths)), paths.count[:, level] - 1)
        loop = paths.chunk_loop[chunk]
        for c in range(len(loops)):
            exact = curves.evaluate_at(np.full(len(dense_phase), c), dense_phase)[0]
            mine = loop == c
            # the strips' vertices are points of the curve
            gap = np.linalg.norm(start[mine][:, None] - exact[None], axis=2).min(axis=1)
            step = np.linalg.norm(np.diff(exact, axis=0), axis=1).max()
            assert gap.max() <= step
            # every chord stays within its chunk's error of the curve (the midpoints' gap)
            mid = 0.5 * (start[mine] + end[mine])
            dist = np.linalg.norm(mid[:, None] - exact[None], axis=2).min(axis=1)
            bound = paths.error[chunk[mine], level] + step
            assert (dist <= bound + 1e-9).all()
            # the chunks of a loop form one closed polyline: each chord ends where the next
            # starts, the last at the loop's first vertex
            s, e = start[mine], end[mine]
            assert np.allclose(e[:-1], s[1:], atol=1e-9)
            assert np.allclose(e[-1], s[0], atol=1e-9)
    # chunks of CHUNK_SEGMENTS segments; coarsest level: one chord per segment
    assert (np.diff(paths.error, axis=1) >= 0).all()
    assert (paths.count[:, -1] - 1 <= CHUNK_SEGMENTS).all()
    assert (paths.count[:, -1] - 1).sum() == sum(len(p) for p in loops)


def _choose_reference(spheres, view, projection, eye, height, lod):
    """choose_levels as first written: every chunk through the (k, 6) frustum test and the
    (k, K) level comparison."""
    from engine.core.frustum import frustum_planes, spheres_in_frustum
    from engine.core.paths import FLOAT32_SLACK, NEAR_PIXELS

    inside = spheres_in_frustum(frustum_planes(projection @ view), spheres.centre,
                                spheres.radius)
    rel = spheres.centre - eye
    depth = np.maximum(np.sqrt((rel * rel).sum(axis=1)) - spheres.radius, 0.0)
    focal = 0.5 * height * abs(projection[1, 1])
    rel = spheres.origin - eye
    span = spheres.extent + np.sqrt((rel * rel).sum(axis=1))
    near = depth < FLOAT32_SLACK * span * focal / NEAR_PIXELS
    level = (spheres.error <= (PATH_PIXELS / (spheres.stretch * focal) * depth)[:, None]).sum(1) - 1
    level = np.maximum(level, 0) if lod else np.zeros_like(level)
    return spheres.chunks[inside], level[inside], near[inside]


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), distance=st.floats(0.5, 5000.0),
       yaw=st.floats(0.0, 360.0), pitch=st.floats(-80.0, 80.0), lod=st.booleans())
def test_choose_levels_matches_the_whole_array_formulation(seed, distance, yaw, pitch, lod):
    """The column-by-column frustum test and the level looked up only where level 1 would do
    choose what the plain formulation over every chunk and every level chooses."""
    loops = _loops(seed % 50, n=5)
    paths = build_levels(loops, np.ones(len(loops)), key="t")
    n = len(paths.loop_centre)
    rng = np.random.default_rng(seed)
    loop = np.tile(np.eye(4), (n, 1, 1))
    loop[:, :3, :3] *= rng.uniform(0.2, 3.0, (n, 1, 1))  # stretched frames too
    frames = strip_frames(paths, loop, np.arange(n))
    spheres = chunk_spheres(paths, np.arange(len(paths)), frames, paths.chunk_loop,
                            stretch(frames))
    a, b = np.radians(yaw), np.radians(pitch)
    eye = distance * np.array([np.cos(b) * np.cos(a), np.sin(b), np.cos(b) * np.sin(a)])
    view, proj = look_at(eye, (0.0, 0.0, 0.0)), perspective(60, 4 / 3, 0.1, 1e7)
    got = choose_levels(paths, spheres, view, proj, eye, 768, lod)
    want = _choose_reference(spheres, view, proj, eye, 768, lod)
    for g, w in zip(got, want):
        assert g.shape == w.shape and (g == w).all()


@pytest.mark.parametrize("gap", [0.0, 1e-4, 1e-3, 1e-2, 0.05, 0.2])
def test_choose_levels_finds_the_near_chunks_the_whole_array_formulation_does(gap):
    """Cameras at and just off a chunk's sphere, looking along the loop: the chunks too near
    for float32 are those the plain formulation names (the near test runs only on chunks
    close enough to be near)."""
    loops = [loop * 50.0 for loop in _loops(7, n=4)]
    paths = build_levels(loops, np.ones(len(loops)), key="t")
    n = len(paths.loop_centre)
    frames = strip_frames(paths, np.tile(np.eye(4), (n, 1, 1)), np.arange(n))
    spheres = chunk_spheres(paths, np.arange(len(paths)), frames, paths.chunk_loop,
                            stretch(frames))
    found = 0
    for j in range(0, len(paths), max(1, len(paths) // 9)):
        centre, radius = spheres.centre[j], spheres.radius[j]
        eye = centre + (radius + gap * radius) * np.array([0.6, 0.0, 0.8])
        view, proj = look_at(eye, centre), perspective(60, 4 / 3, 1e-4, 1e7)
        got = choose_levels(paths, spheres, view, proj, eye, 768, True)
        want = _choose_reference(spheres, view, proj, eye, 768, True)
        for g, w in zip(got, want):
            assert g.shape == w.shape and (g == w).all()
        found += int(got[2].sum())
    if gap <= 1e-3:
        assert found  # cameras this close have near chunks


def test_mixed_levels_join_without_gaps():
    loops = _loops(5, 3)
    paths = build_levels(loops, np.ones(len(loops)), key="t")
    draw = _draw_all(paths, 0)
    draw.level = np.arange(len(paths)) % paths.levels  # neighbours at different levels
    points, rows, _ = draw.vertices()  # strips come level by level: find each chunk's ends
    world = points + paths.loop_centre[paths.chunk_loop[draw.which[rows]]]
    first = {int(r): world[i] for i, r in reversed(list(enumerate(rows)))}
    last = {int(r): world[i] for i, r in enumerate(rows)}
    joins = 0
    for h in range(len(paths) - 1):
        if paths.chunk_loop[h] == paths.chunk_loop[h + 1]:
            assert np.allclose(last[h], first[h + 1], atol=1e-9)
            joins += draw.level[h] != draw.level[h + 1]
    assert joins > 3


def test_bounding_spheres_hold_every_level():
    loops = _loops(9, 5)
    paths = build_levels(loops, np.ones(len(loops)), key="t")
    for level in range(paths.levels):
        points, rows, _ = _draw_all(paths, level).vertices()
        local = points + paths.loop_centre[paths.chunk_loop[rows]]
        gap = np.linalg.norm(local - paths.centre[rows], axis=1)
        assert (gap <= paths.radius[rows] * (1 + 1e-12) + 1e-9).all()


def _choose(paths, eye, target, frames=None, height=768, lod=True):
    n = len(paths.loop_centre)
    loop = np.tile(np.eye(4), (n, 1, 1)) if frames is None else frames
    frames = strip_frames(paths, loop, np.arange(n))
    spheres = chunk_spheres(paths, np.arange(len(paths)), frames, paths.chunk_loop,
                            stretch(frames))
    view, proj = look_at(eye, target), perspective(60, 4 / 3, 0.1, 1e7)
    return choose_levels(paths, spheres, view, proj, np.asarray(eye, float), height, lod)


def _circle(radius, n=16, centre=(0.0, 0.0, 0.0)):
    a = np.arange(n) * 2 * np.pi / n
    return np.stack([radius * np.cos(a), np.zeros(n), radius * np.sin(a)], 1) + centre


def test_far_loops_are_coarse_near_ones_fine_and_what_is_behind_is_culled():
    paths = build_levels([_circle(10.0)], [1.0], key="t")
    eye = np.array([0.0, 5.0, 40.0])
    which, level, near = _choose(paths, eye, (0, 0, 0))
    assert len(which) == len(paths) and not near.any()
    which_far, level_far, _ = _choose(paths, eye * 1000, (0, 0, 0))
    assert (level_far == paths.levels - 1).all()          # a few pixels wide: fewest chords
    assert level.max() < paths.levels - 1                  # 40 units away: finer
    _, level_full, _ = _choose(paths, eye, (0, 0, 0), lod=False)
    assert (level_full == 0).all()
    # the level drawn is the coarsest whose error stays under PATH_PIXELS
    focal = 0.5 * 768 / np.tan(np.radians(30))
    depth = np.linalg.norm(paths.centre[which] - eye, axis=1) - paths.radius[which]
    px = paths.error[which, level] * focal / depth
    assert (px <= PATH_PIXELS).all()
    coarser = np.minimum(level + 1, paths.levels - 1)
    finer_ok = (level == paths.levels - 1) | (paths.error[which, coarser] * focal / depth
                                              > PATH_PIXELS)
    assert finer_ok.all()
    # looking away: the chunks behind the camera are culled, all of them for a small loop
    which_away, _, _ = _choose(paths, eye, eye + (0, 0, 10))
    assert len(which_away) == 0
    # standing on the loop, looking along it: the chunks behind are culled, not all
    big = build_levels([_circle(1000.0, 32)], [1.0], key="t")
    on, _, _ = _choose(big, (1000.0, 1.0, 0.0), (1000.0, 1.0, 100.0))
    assert 0 < len(on) < len(big)


@pytest.mark.parametrize("radius", [1e5, 1e6])
def test_a_large_path_seen_up_close_is_drawn_where_it_is(radius):
    """A circular orbit of radius 1e5 / 1e6 seen from 5 units: the chunks near the camera are
    transformed on the CPU in float64, and every chunk left to float32 lands within 0.25 pixel
    of its exact place (the chunk form of tests/test_stress_worlds.py's test of the same name)."""
    paths = build_levels([_circle(radius, 64)], [1.0], key="t")
    eye, target = np.array([radius, 2.0, 5.0]), np.array([radius, 0.0, 0.0])
    w, h = 1024, 768
    view, proj = look_at(eye, target), perspective(60, w / h, 0.1, 1e9)
    frames = strip_frames(paths, np.eye(4)[None], np.arange(1))
    which, level, near = _choose(paths, eye, target, height=h)
    assert near.any() and not near.all()
    far = PathDraw(paths, which[~near], level[~near], frames, paths.chunk_loop[which[~near]])
    frame = FrameData(w, h, view, proj, eye, LightData(), [], (), filled=False, lit=False)
    points, rows, _ = far.vertices()
    m32 = paths_clip_matrices(frame, far.frames)[far.frame_of[rows]]
    c32 = np.einsum("nij,nj->ni", m32, np.c_[points, np.ones(len(points))].astype(np.float32))
    world = points + paths.loop_centre[0]
    c64 = np.c_[world, np.ones(len(world))] @ frame.clip_from_world.T
    seen = (c64[:, 3] > 0.1) & (np.abs(c64[:, :2] / c64[:, 3:]) < 1).all(axis=1)
    assert seen.any()
    error = np.abs(c32[seen, :2] / c32[seen, 3:] - c64[seen, :2] / c64[seen, 3:]).max() * h / 2
    assert error <= 0.25


@pytest.fixture(scope="module")
def orbits(tmp_path_factory):
    """Planets on nested, tilted orbits around a lit sphere, one of them with a moon."""
    folder = tmp_path_factory.mktemp("orbits")
    write_3d(folder / "ball.3d", default_registry().get("sphere")(radius=1, slices=16,
                                                                   stacks=8))

    def orbit(r, period, inner=""):
        pts = "".join(f'<point x="{x:.6f}" y="{y:.6f}" z="{z:.6f}"/>'
                      for x, y, z in _circle(r, 12) + (0, 0.02 * r, 0))
        return (f'<group><transform><translate time="{period}" align="true">{pts}</translate>'
                f'</transform><models><model file="ball.3d"/></models>{inner}</group>')

    groups = "".join(orbit(r, 5 + r) for r in (3, 6, 9, 14, 20, 27))
    moon = orbit(1.5, 2)
    text = (f'<world><window width="320" height="240"/><camera>'
            f'<position x="30" y="45" z="60"/><lookAt x="0" y="0" z="0"/>'
            f'<projection fov="60" near="0.5" far="500"/></camera>'
            f'<lights><light type="point" posx="0" posy="10" posz="0"/></lights>'
            f'<group><models><model file="ball.3d"/></models>{groups}'
            f'{orbit(35, 40, moon)}</group></world>')
    (folder / "orbits.xml").write_text(text)
    return folder / "orbits.xml"


def test_paths_are_uploaded_once_and_only_per_chunk_data_is_per_frame(orbits, gl):
    scene = load_scene(orbits)
    frames = []
    for k in range(3):
        scene.camera.position = np.array([30.0 + k, 45.0, 60.0 - k])
        scene.update(0.5 * k)
        frames.append(build_frame(scene, 320, 240, RenderOptions()))
    levels = {id(d.paths) for f in frames for d in f.paths}
    assert len(levels) == 1  # one PathLevels for the scene
    paths = frames[0].paths[0].paths
    segments = int((paths.count[:, 0] - 1).sum())
    for f in frames:
        keyed = [d for d in f.paths if d.key is not None]
        moving = [d for d in f.paths if d.key is None]
        assert len(keyed) == 1 and len(moving) == 1  # the moon's orbit moves with its planet
        for d in f.paths:  # O(chunks) and O(loops), never O(segments)
            assert len(d.which) <= len(paths) < segments
            assert len(d.frames) == len(paths.loop_centre)
    target = backend_for(scene, "gl", 320, 240)
    target.draw(frames[0])
    strips = target._overlays.paths
    buffers = {k: v.glo for k, v in strips._levels.items()}
    assert buffers  # the levels drawn were uploaded
    for f in frames[1:]:
        target.draw(f)
    assert {k: v.glo for k, v in strips._levels.items() if k in buffers} == buffers


def test_lod_paths_look_like_full_detail_and_gl_like_soft(orbits, gl):
    """Both backends, with the same view first at LOD and then at full detail (a cached
    picture of the paths must not survive the change of levels)."""
    scene = load_scene(orbits)
    full = RenderOptions(lod=False)
    images = {}
    for backend in ("soft", gl):
        for name, options in (("lod", RenderOptions()), ("full", full)):
            images[backend, name] = render(scene, 3.0, options=options, backend=backend)
    for backend in ("soft", gl):  # a small view full of orbits: 0.46 (PATH_PIXELS' comment)
        assert mae(images[backend, "lod"], images[backend, "full"]) <= 0.6
    assert mae(images["soft", "lod"], images[gl, "lod"]) <= 1.0
    white = (images[gl, "lod"] > 200).all(axis=2).sum()
    assert white > 500  # the paths are there


def test_without_compute_shaders_the_cpu_fallback_draws_the_same(orbits, gl):
    scene = load_scene(orbits)
    scene.aspect = 320 / 240
    scene.update(2.0)
    frame = build_frame(scene, 320, 240, RenderOptions(axes=False))
    target = backend_for(scene, "gl", 320, 240)
    target.draw(frame)
    direct = target.read_color()
    raster = target._overlays.paths
    raster.available = False
    try:
        target._overlays._state = None
        target.draw(frame)
        fallback = target.read_color()
    finally:
        raster.available = True
    assert mae(direct, fallback) <= 0.05
    assert (direct > 200).all(axis=2).sum() > 500


def _path_views(scene, n: int):
    """``n`` frames of ``scene`` with the camera turning: the paths drawn straight into each
    frame (a moving view), at 320x240."""
    from engine.bench import _orbit

    scene.aspect = 320 / 240
    for k in range(n):
        _orbit(scene.camera, 7.0)
        scene.update(1.0 + 0.1 * k)
        yield build_frame(scene, 320, 240, RenderOptions(axes=False))


def test_gl_paths_light_the_soft_backends_pixels_and_leave_their_depth(orbits, gl,
                                                                        monkeypatch):
    """The compute passes step chords with the soft backend's line rule: the same pixels,
    moving camera or still (the cached target, used here for the scene's few segments), and
    read_depth has the paths' depth in it as the soft backend's buffer does.  Once the view
    stays, the cache is used again (it used to stay off for good after the first move)."""
    from engine.backends.gl import overlay

    monkeypatch.setattr(overlay, "CACHE_SEGMENTS", 0)
    scene = load_scene(orbits)
    target, soft = backend_for(scene, "gl", 320, 240), backend_for(scene, "soft", 320, 240)
    frames = list(_path_views(scene, 3))
    drawn_as = []
    for frame in frames + [frames[-1]] * 2:  # then a still view: drawn, then composited
        target.draw(frame)
        soft.draw(frame)
        drawn_as.append(target._last_keyed_as)
        image, reference = target.read_color(), soft.read_color()
        lit, lit_soft = (image > 200).all(axis=2), (reference > 200).all(axis=2)
        assert lit.sum() > 500
        assert (lit != lit_soft).sum() <= 2  # float32 against float64 at a tie, at most
        depth, depth_soft = target.read_depth(), soft.read_depth()
        on_paths = lit & lit_soft
        assert np.abs(depth[on_paths] - depth_soft[on_paths]).max() < 1e-5
    assert drawn_as == ["direct"] * 3 + ["cached"] * 2


@pytest.mark.parametrize("color", [(0.3, 0.6, 0.1), (1.0, 0.5, 0.0), (0.999, 0.002, 0.5)])
def test_gl_paths_store_the_colours_rgba8_bytes(orbits, gl, monkeypatch, color):
    """The compute pass stores the path colour as one 32-bit word into the RGBA8 texture: the
    bytes GL's own float-to-unorm8 conversion gives (a clear of that colour here), at the
    pixels the soft backend lights."""
    import moderngl

    from engine.backends.gl.paths import packed_rgba8
    from engine.ecs import frame as ecs_frame

    monkeypatch.setattr(ecs_frame, "CURVE_COLOR", color)
    scene = load_scene(orbits)
    frame = next(_path_views(scene, 1))
    target, soft = backend_for(scene, "gl", 320, 240), backend_for(scene, "soft", 320, 240)
    target.draw(frame)
    soft.draw(frame)
    ctx = moderngl.create_standalone_context(backend="egl")
    try:
        texture = ctx.texture((1, 1), 4)
        fbo = ctx.framebuffer([texture])
        fbo.clear(*color, 1.0)
        cleared = np.frombuffer(texture.read(), np.uint8)
    finally:
        ctx.release()
    assert (np.array([packed_rgba8(color)], np.uint32).view(np.uint8) == cleared).all()
    image, reference = target.read_color(), soft.read_color()
    on_path = (reference == cleared[:3]).all(axis=2)
    assert on_path.sum() > 500
    assert ((image == cleared[:3]).all(axis=2) != on_path).sum() <= 2


def test_gl_paths_with_standard_depth(orbits, gl, monkeypatch):
    """Without glClipControl the passes clip to GL's [-w, w] depth range and test against its
    depth: the same picture and read-back depth as reversed Z."""
    from engine.backends.gl import depth as gl_depth

    scene = load_scene(orbits)
    frame = next(_path_views(scene, 1))
    reversed_z = backend_for(scene, "gl", 320, 240)
    reversed_z.draw(frame)
    monkeypatch.setattr(gl_depth, "convention", lambda ctx: gl_depth.Standard())
    standard = backend_for(load_scene(orbits), "gl", 320, 240)  # not the scene's kept one
    assert standard.depth_mode.__class__ is gl_depth.Standard
    standard.draw(frame)
    assert mae(standard.read_color(), reversed_z.read_color()) <= 0.05
    lit = (reversed_z.read_color() > 200).all(axis=2)
    assert np.abs(standard.read_depth()[lit] - reversed_z.read_depth()[lit]).max() < 1e-3


@pytest.mark.skipif(not SOLAR.exists(), reason="needs ../shared (the seed project's solar system)")
def test_solar_system_moving_camera_lod_is_within_half_a_level_of_full_detail(gl):
    """Issue 16 part 1's picture criterion, at two cameras of an orbit: MAE <= 0.5 between the
    default (paths by chunks and levels) and full detail."""
    from engine.bench import _orbit

    scene = load_scene(SOLAR)
    for turn in (0.0, 40.0):
        _orbit(scene.camera, turn)
        a = render(scene, 630.0, size=(512, 384), backend=gl)
        b = render(scene, 630.0, size=(512, 384), backend=gl, options=RenderOptions(lod=False))
        assert mae(a, b) <= 0.5


def test_levels_are_sampled_one_per_frame_and_never_drawn_coarser_than_chosen():
    """The first frame samples the finest level only (part 3: the first frame does not wait
    for the coarse levels); each later frame samples one level a frame asked for."""
    paths = build_levels(_loops(7, 4), np.ones(4), key="t")
    chosen = np.arange(len(paths)) % paths.levels
    drawn = paths.drawable(chosen)
    assert sorted(paths._points) == [0] and (drawn == 0).all()
    steps = 0
    while paths.sample_one():
        steps += 1
        drawn = paths.drawable(chosen)
        assert (drawn <= chosen).all()
    assert steps == len(set(chosen.tolist()) - {0})
    assert np.array_equal(paths.drawable(chosen), chosen)


def test_gl_paths_split_dispatches_past_the_work_group_limit(tmp_path, gl, monkeypatch):
    """GL guarantees 65535 work groups per dispatch: more chunks than that holds are drawn in
    several dispatches (here with a limit of one group of 64 chunks), the same picture."""
    from engine.backends.gl import paths as gl_paths

    pts = lambda r: "".join(f'<point x="{x:.6f}" y="{y:.6f}" z="{z:.6f}"/>'  # noqa: E731
                            for x, y, z in _circle(r, 16))
    groups = "".join(f'<group><transform><translate time="9">{pts(2 + 0.4 * k)}</translate>'
                     "</transform></group>" for k in range(40))
    (tmp_path / "many.xml").write_text(
        '<world><camera><position x="0" y="30" z="25"/><lookAt x="0" y="0" z="0"/></camera>'
        f"{groups}</world>")
    scene = load_scene(tmp_path / "many.xml")
    frame = next(_path_views(scene, 1))
    target = backend_for(scene, "gl", 320, 240)
    target.draw(frame)
    whole = target.read_color()
    assert (whole > 200).all(axis=2).sum() > 2000
    monkeypatch.setattr(gl_paths, "_DISPATCH_GROUPS", 1)
    program = target._overlays.paths._program(False)
    runs, run = [], program.run
    monkeypatch.setattr(program, "run", lambda *a, **k: (runs.append(a), run(*a, **k))[1],
                        raising=False)
    target.draw(frame)
    per_level = [int((d.level == k).sum()) for d in frame.paths for k in np.unique(d.level)]
    assert max(per_level) > 64 and len(runs) == sum(-(-n // 64) for n in per_level)
    assert np.array_equal(target.read_color(), whole)


@settings(max_examples=80, deadline=None)
@given(n=st.integers(0, 3000), regions=st.integers(1, 5), group=st.sampled_from([1, 8, 64]))
def test_interleave_deals_whole_work_groups_from_each_run_in_turn(n, regions, group):
    """gl/paths.interleave: every chunk once; each work group from one run of the order, in
    the order's own order; consecutive work groups from different runs while they last."""
    from engine.backends.gl.paths import interleave

    order = np.random.default_rng(n).permutation(n)
    dealt = interleave(order, regions, group)
    assert sorted(dealt.tolist()) == sorted(order.tolist())
    if regions == 1 or n <= group:
        assert (dealt == order).all()
        return
    runs = np.array_split(order, regions)
    run_of = np.empty(n, np.int64)
    position = np.empty(n, np.int64)
    for k, run in enumerate(runs):
        run_of[run], position[run] = k, np.arange(len(run))
    # blocks are cut per run, so a run's last block may be short: walk them run by run
    blocks, i = [], 0
    while i < n:
        k = run_of[dealt[i]]
        j = i
        while j < n and j - i < group and run_of[dealt[j]] == k:
            j += 1
        blocks.append((k, dealt[i:j]))
        i = j
    for k, block in blocks:
        assert len(block) <= group and (np.diff(position[block]) == 1).all()  # consecutive
    first = [k for k, _ in blocks[:regions]]
    assert first == list(range(regions))  # one work group from each run in turn


def test_cpu_driver_threads_follow_lp_num_threads(gl, monkeypatch):
    import moderngl

    from engine.backends.gl.submit import cpu_driver_threads, is_cpu_driver

    ctx = moderngl.create_standalone_context(backend="egl")
    try:
        if not is_cpu_driver(ctx):
            assert cpu_driver_threads(ctx) == 1
            return
        monkeypatch.setenv("LP_NUM_THREADS", "3")
        assert cpu_driver_threads(ctx) == 3
        monkeypatch.setenv("LP_NUM_THREADS", "junk")
        assert cpu_driver_threads(ctx) >= 1
        monkeypatch.delenv("LP_NUM_THREADS")
        assert cpu_driver_threads(ctx) == len(os.sched_getaffinity(0))
    finally:
        ctx.release()


@pytest.mark.parametrize("count", [0, 1, 4014])
def test_paths_clip_matrices_are_the_products_with_the_camera_taken_out(count):
    """paths_clip_matrices, computed as one product of the transposes: P V (frame - eye) for
    every loop, to float32's rounding, and its transpose C-contiguous (the GPU's buffer)."""
    from types import SimpleNamespace

    from engine.core.depth import depth_projection

    rng = np.random.default_rng(count)
    frames = np.tile(np.eye(4), (count, 1, 1))
    frames[:, :3, :3] = rng.normal(size=(count, 3, 3))
    frames[:, :3, 3] = rng.uniform(-1e4, 1e4, (count, 3))
    eye = rng.uniform(-1e4, 1e4, 3)
    view = look_at(eye, eye + rng.normal(size=3))
    frame = SimpleNamespace(view=view, projection=perspective(60, 4 / 3, 0.5, 1e5),
                            camera_position=eye)
    got = paths_clip_matrices(frame, frames)
    rotation = view.copy()
    rotation[:3, 3] = 0.0
    local = frames.copy()
    local[:, :3, 3] -= eye
    want = depth_projection(frame.projection) @ rotation @ local
    assert got.shape == (count, 4, 4) and got.dtype == np.float32
    assert np.allclose(got, want, rtol=1e-6, atol=1e-6 * np.abs(want).max(initial=1.0))
    assert got.transpose(0, 2, 1).flags["C_CONTIGUOUS"]
