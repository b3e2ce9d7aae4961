"""Levels of detail while the camera moves (issue 16 part 2): frames drawn the window's way
(RenderOptions.progressive) choose a mesh's levels by their measured distance to it
(engine.core.surface_error), measured a slice per moving frame; a view at rest, the first
frame and renders keep each level's bound.  The moving picture stays within a small MAE of
full detail."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import engine.ecs.frame as frame_module
from engine.bench import _orbit
from engine.core.frame import RenderOptions
from engine.ecs import load_scene
from engine.ecs.frame import build_frame
from engine.io import write_3d
from engine.render.metrics import mae
from engine.render.offscreen import render
from generator.registry import default_registry

SIZE = 256
WINDOW = RenderOptions(axes=False, curves=False, progressive=True)


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    """25 unit spheres of 960 triangles 3 apart, 20 units away: about 15 pixels a unit, where
    a level's bound (0.16 for 464 triangles) is 2.5 pixels and its measured error 0.3."""
    folder = tmp_path_factory.mktemp("grid")
    write_3d(folder / "sphere.3d", default_registry().get("sphere")(radius=1, slices=32,
                                                                     stacks=16))
    balls = "".join(f'<group><transform><translate x="{3 * (k % 5 - 2)}" y="0" '
                    f'z="{3 * (k // 5 - 2)}"/></transform><models><model file="sphere.3d">'
                    '<color><diffuse R="200" G="120" B="60"/></color></model></models></group>'
                    for k in range(25))
    (folder / "grid.xml").write_text(
        f'<world><window width="{SIZE}" height="{SIZE}"/><camera><position x="12" y="12" '
        'z="12"/><lookAt x="0" y="0" z="0"/><projection fov="45" near="1" far="100"/>'
        '</camera><lights><light type="directional" dirX="1" dirY="2" dirZ="1.5"/></lights>'
        f'<group>{balls}</group></world>')
    return folder / "grid.xml"


def _meshes(frame) -> set[int]:
    return {int(b.mesh) for b in frame.batches}


def _frames(scene, options, turns):
    scene.aspect = 1.0
    for k, turn in enumerate(turns):
        _orbit(scene.camera, turn)
        scene.update(0.0)
        yield build_frame(scene, SIZE, SIZE, options)


def test_moving_frames_choose_measured_levels_and_a_view_at_rest_its_bounds(grid,
                                                                            monkeypatch):
    monkeypatch.setattr(frame_module, "MEASURE_PAIRS", 10 ** 7)  # all of it in one frame
    scene = load_scene(grid)
    first, moving, resting = _frames(scene, WINDOW, [0.0, 0.5, 0.0])
    base = {h for h in scene.meshes.base_handles() if scene.meshes.lods.get(h)}
    assert _meshes(first) == base            # nothing measured before the camera moves
    assert _meshes(moving) - base             # coarser levels while it moves ...
    assert _meshes(resting) == base           # ... and full detail again once it stops
    (chain,) = [scene.meshes.lods[h] for h in base]
    assert len(scene.meshes.measured) == len(chain)
    for handle, bound in chain:
        assert 0 < scene.meshes.measured[handle] <= bound / 2  # 0.021 of 0.16 ... 0.38 of 1.04
    drawn = sum(scene.meshes.meshes[b.mesh].triangle_count * len(b.models)
                for b in moving.batches)
    assert drawn < 0.5 * sum(scene.meshes.meshes[b.mesh].triangle_count * len(b.models)
                             for b in first.batches)


def test_a_moving_frame_spends_a_slice_of_measuring(grid):
    scene = load_scene(grid)
    frames = _frames(scene, WINDOW, [0.0] + [0.5] * 200)
    next(frames)
    (base,) = [h for h in scene.meshes.base_handles() if scene.meshes.lods.get(h)]
    levels = len(scene.meshes.lods[base])
    done, seen = [], 0
    for frame in frames:
        work = scene.meshes._measuring
        done.append(len(scene.meshes.measured) + (work.pairs_done / work.pairs if work else 0))
        seen += 1
        if len(scene.meshes.measured) == levels:
            break
    assert len(scene.meshes.measured) == levels
    assert seen > 10  # spread over frames, not one stall
    assert all(b >= a for a, b in zip(done, done[1:]))


def test_renders_and_full_detail_never_use_measured_levels(grid, monkeypatch):
    monkeypatch.setattr(frame_module, "MEASURE_PAIRS", 10 ** 7)
    scene = load_scene(grid)
    list(_frames(scene, WINDOW, [0.0, 0.5]))  # measured now
    assert scene.meshes.measured
    base = {h for h in scene.meshes.base_handles() if scene.meshes.lods.get(h)}
    for options in (RenderOptions(axes=False, curves=False),
                    dataclasses.replace(WINDOW, lod=False)):
        for frame in _frames(scene, options, [0.5, 0.5]):
            assert _meshes(frame) == base


def test_the_moving_picture_is_close_to_full_detail(grid, monkeypatch):
    monkeypatch.setattr(frame_module, "MEASURE_PAIRS", 10 ** 7)
    scene = load_scene(grid)
    scene.aspect = 1.0
    render(scene, 0.0, (SIZE, SIZE), WINDOW, backend="gl")
    _orbit(scene.camera, 0.5)
    moving = render(scene, 0.0, (SIZE, SIZE), WINDOW, backend="gl")
    assert scene.meshes.measured
    full = render(scene, 0.0, (SIZE, SIZE),
                  dataclasses.replace(WINDOW, lod=False), backend="gl")
    assert not np.array_equal(moving, full)  # other triangles ...
    assert mae(moving, full) < 0.6           # ... within the same half pixel: 0.2-0.3


def test_bench_says_how_many_levels_moving_frames_measured(grid):
    from engine.bench import bench, report

    turning = bench(grid, "gl", 60, (SIZE, SIZE), orbit_deg=0.5, readback=False)
    assert 0 < turning["lod_levels_measured"] <= turning["lod_levels"] == 4
    assert (f"{turning['lod_levels_measured']} of 4 levels chosen by their measured error"
            in report(turning, False))
    still = bench(grid, "gl", 5, (SIZE, SIZE), readback=False)
    assert still["lod_levels_measured"] == 0
    assert "measured error" not in report(still, False)


# --------------------------------------------------------------------------- the errors' cache


@pytest.fixture
def cached(tmp_path, monkeypatch):
    place = tmp_path / "lod"
    monkeypatch.setenv("CGENGINE_LOD_CACHE", str(place))
    monkeypatch.setattr(frame_module, "MEASURE_PAIRS", 10 ** 7)
    return place


def _measured(path):
    scene = load_scene(path)
    list(_frames(scene, WINDOW, [0.0, 0.5]))
    return scene


def test_measured_errors_are_kept_and_read_back(grid, cached, monkeypatch):
    from engine.io import lod_cache

    first = _measured(grid)
    assert not cached.exists()  # nothing written on the way to a frame
    lod_cache.flush()
    assert len(list(cached.glob("*.lod"))) == 1
    monkeypatch.setattr(frame_module, "MEASURE_PAIRS", 1)  # a slice could not measure it all
    again = _measured(grid)
    assert again.meshes.measured == first.meshes.measured
    assert again.meshes._measuring is None and not again.meshes._queue  # read, not measured


def test_a_short_run_keeps_the_levels_it_measured_and_the_next_goes_on(grid, cached,
                                                                       monkeypatch):
    from engine.io import lod_cache

    whole = _measured(grid).meshes.measured
    lod_cache._pending.clear()
    monkeypatch.setattr(frame_module, "MEASURE_PAIRS", 8192)
    short = load_scene(grid)
    for _ in _frames(short, WINDOW, [0.0] + [0.5] * 100):  # until a level or two is measured
        if short.meshes.measured:
            break
    assert 0 < len(short.meshes.measured) < 4
    lod_cache.flush()
    (entry,) = cached.glob("*.lod")
    key = entry.name[:-len(".lod")]
    assert len(lod_cache.lookup(key, 4)) == len(short.meshes.measured)
    monkeypatch.setattr(frame_module, "MEASURE_PAIRS", 10 ** 7)
    rest = _measured(grid)
    assert rest.meshes.measured == whole
    lod_cache.flush()
    assert len(lod_cache.lookup(key, 4)) == 4


def test_damaged_lying_or_foreign_entries_are_measured_anew(grid, cached, tmp_path):
    from tests.cachecheck import damage, foreign_entries_are_not_read
    from engine.io import lod_cache

    measured = _measured(grid).meshes
    expected = measured.measured
    lod_cache.flush()
    (entry,) = cached.glob("*.lod")
    key = entry.name[:-len(".lod")]
    good = entry.read_bytes()
    for how in ("truncate", "flip"):
        damage(entry, how)
        scene = _measured(grid)  # measured again, the same, and kept again
        assert scene.meshes.measured == expected and not entry.exists()
        lod_cache.flush()
        assert entry.read_bytes() == good
    for lie in ([], [0.1] * 5, [0.1, np.nan, 0.2, 0.3], [0.1, -0.2]):  # 4 levels
        lod_cache.keep(key, lie)
        lod_cache.flush()
        assert lod_cache.lookup(key, 4) is None
        entry.write_bytes(good)
    assert lod_cache.lookup(key, 4).tolist() == [measured._raw[h] for h in sorted(expected)]
    foreign_entries_are_not_read(cached, entry, lambda k: lod_cache.lookup(k, 4), tmp_path)


def test_no_cache_when_it_is_off(grid, tmp_path, monkeypatch):
    from engine.io import lod_cache

    monkeypatch.setenv("CGENGINE_LOD_CACHE", "off")
    monkeypatch.setattr(frame_module, "MEASURE_PAIRS", 10 ** 7)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert _measured(grid).meshes.measured
    lod_cache.flush()
    assert not any(tmp_path.rglob("*.lod"))


def test_meshes_too_large_to_measure_keep_their_bounds(grid, monkeypatch):
    import engine.ecs.stores as stores

    monkeypatch.setattr(frame_module, "MEASURE_PAIRS", 10 ** 7)
    monkeypatch.setattr(stores, "MEASURE_MAX_TRIANGLES", 959)  # the grid's spheres: 960
    scene = load_scene(grid)
    first, moving = _frames(scene, WINDOW, [0.0, 0.5])
    assert not scene.meshes.measured and not scene.meshes._queue
    assert _meshes(moving) == _meshes(first)
