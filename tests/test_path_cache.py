"""The path cache (engine/io/path_cache.py): a scene's path chunks and finest level read back
are the ones building them gives, and draw the same pixels; nothing on disk -- other loops, a
damaged or lying entry, an unusable folder -- can make a path wrong or a load fail."""

from __future__ import annotations

import numpy as np
import pytest

from engine.core import paths as core_paths
from engine.core.frame import RenderOptions
from engine.ecs.frame import build_frame
from engine.ecs.scene import load_scene
from engine.io import path_cache, write_3d
from engine.io.disk_cache import crc32
from engine.render.offscreen import backend_for
from generator.registry import default_registry
from tests.cachecheck import damage

FIELDS = ("seg_chunk", "chunk_loop", "first", "count", "error", "centre", "radius",
          "loop_centre")


def _belt(folder, loops: int = 420, tilt: float = 0.0):
    """A lit ball amid ``loops`` static circular orbits of 12 points each (over MIN_SEGMENTS
    segments in all), seen from above at an angle."""
    write_3d(folder / "ball.3d", default_registry().get("sphere")(radius=1, slices=8, stacks=4))
    rng = np.random.default_rng(3)
    groups = []
    for k in range(loops):
        r, phase = 10 + 8 * rng.random(), rng.random() * 2 * np.pi
        a = phase + np.arange(12) * 2 * np.pi / 12
        pts = "".join(f'<point x="{r * np.cos(t):.5f}" y="{tilt * np.sin(t):.5f}" '
                      f'z="{r * np.sin(t):.5f}"/>' for t in a)
        groups.append(f'<group><transform><translate time="{20 + k % 7}">{pts}</translate>'
                      f'</transform></group>')
    (folder / "belt.xml").write_text(
        '<world><window width="160" height="120"/><camera><position x="0" y="25" z="30"/>'
        '<lookAt x="0" y="0" z="0"/><projection fov="60" near="0.5" far="500"/></camera>'
        '<lights><light type="point" posx="0" posy="10" posz="0"/></lights><group><models>'
        f'<model file="ball.3d"/></models>{"".join(groups)}</group></world>')
    return folder / "belt.xml"


@pytest.fixture
def cache(tmp_path, monkeypatch):
    place = tmp_path / "paths"
    monkeypatch.setenv("CGENGINE_PATH_CACHE", str(place))
    path_cache._pending.clear()
    yield place
    path_cache._pending.clear()


def _drawn(scene_path, progressive: bool = True):
    """(the scene's PathLevels, its first frame on the soft backend): as a window draws it, the
    finest level sampled first; ``progressive`` False as engine render draws it, every level
    its chunks want sampled first."""
    scene = load_scene(scene_path)
    scene.aspect = 160 / 120
    scene.update(0.0)
    frame = build_frame(scene, 160, 120, RenderOptions(axes=False, progressive=progressive))
    target = backend_for(scene, "soft", 160, 120)
    target.draw(frame)
    return frame.paths[0].paths, target.read_color()


def _entries(place):
    return sorted(place.glob("*.paths")) if place.is_dir() else []


def test_a_hit_gives_the_built_chunks_and_finest_level_and_the_same_pixels(cache, tmp_path,
                                                                            monkeypatch):
    scene = _belt(tmp_path)
    built, image = _drawn(scene)
    assert sum(len(p) for p in built.pieces[:1]) >= path_cache.MIN_SEGMENTS
    finest = len(built._points[0])
    assert not _entries(cache)  # written at exit, not on the way to the first frame
    path_cache.flush()
    (entry,) = _entries(cache)
    assert entry.stat().st_mode & 0o777 == 0o600
    monkeypatch.setattr(core_paths, "build_levels", lambda *a, **k: pytest.fail("built again"))
    sampled, horner = [], core_paths._horner
    monkeypatch.setattr(core_paths, "_horner", lambda c, o, t: sampled.append(len(o)) or
                        horner(c, o, t))
    again, image_again = _drawn(scene)
    assert finest not in sampled  # the finest level read back
    for name in FIELDS:
        assert (getattr(again, name) == getattr(built, name)).all(), name
    assert all((a == b).all() for a, b in zip(again.pieces, built.pieces))
    assert len(again.pieces) == len(built.pieces)
    assert (again.points(0) == built.points(0)).all()
    assert (image_again == image).all() and (image > 200).all(axis=2).sum() > 500


def test_other_loops_are_a_miss_and_an_unsampled_finest_level_is_kept_later(cache, tmp_path):
    from engine.io.disk_cache import read_entry, unpack_arrays

    def kept():
        (entry,) = _entries(cache)
        blob = read_entry(str(entry), path_cache._MAGIC, crc32)
        return {name for name, _ in unpack_arrays(blob)[0]}

    scene = _belt(tmp_path)
    built, image = _drawn(scene)
    built._points.pop(0)  # as if never drawn: the entry holds no points
    path_cache.flush()
    assert "points0" not in kept()
    again, image_again = _drawn(scene)  # a hit; this run samples the finest level itself
    assert (again._points[0] == built.points(0)).all() and (image_again == image).all()
    path_cache.flush()
    assert "points0" in kept()  # the entry completed
    other = tmp_path / "other"
    other.mkdir()
    tilted = _belt(other, tilt=0.5)
    before = len(_entries(cache))
    _drawn(tilted)
    path_cache.flush()
    assert len(_entries(cache)) == before + 1  # a miss, kept anew


def _forge(entry, change):
    """The entry rewritten with ``change(arrays dict)`` applied, a good digest around it."""
    from engine.io.disk_cache import pack_arrays, unpack_arrays

    blob = entry.read_bytes()[len(path_cache._MAGIC) + 4:]
    arrays = {name: a.copy() for name, a in unpack_arrays(blob)[0]}
    change(arrays)
    payload = pack_arrays(list(arrays.items()))
    entry.write_bytes(path_cache._MAGIC + crc32(payload) + payload)


LIES = {
    "loop out of range": lambda a: a["chunk_loop"].__setitem__(-1, 10**6),
    "chunk out of range": lambda a: a["seg_chunk"].__setitem__(0, -1),
    "errors shrink": lambda a: a["error"].__setitem__((0, -1), -1.0),
    "nan centre": lambda a: a["centre"].__setitem__((0, 0), np.nan),
    "no chord": lambda a: a["count"].__setitem__((0, 0), 1),
    "few points": lambda a: a.__setitem__("points0", a["points0"][:-3]),
    "float32": lambda a: a.__setitem__("radius", a["radius"].astype(np.float32)),
    "missing": lambda a: a.pop("first"),
    "no levels": lambda a: [a.pop(k) for k in list(a) if k.startswith("pieces")],
    "short pieces": lambda a: a.__setitem__("pieces1", a["pieces1"][:-1]),
}


@pytest.mark.parametrize("lie", ["truncate", "flip", *LIES])
def test_a_damaged_or_lying_entry_is_removed_and_the_paths_built_again(cache, tmp_path, lie):
    scene = _belt(tmp_path)
    built, image = _drawn(scene)
    path_cache.flush()
    (entry,) = _entries(cache)
    if lie in ("truncate", "flip"):
        damage(entry, lie)
    else:
        _forge(entry, LIES[lie])
    again, image_again = _drawn(scene)
    assert not entry.exists()  # removed, and written anew at exit
    assert (again.first == built.first).all() and (image_again == image).all()
    path_cache.flush()
    assert len(_entries(cache)) == 1


def test_few_segments_off_and_an_unwritable_folder_keep_nothing(tmp_path, monkeypatch):
    path_cache._pending.clear()
    monkeypatch.setenv("CGENGINE_PATH_CACHE", str(tmp_path / "paths"))
    _drawn(_belt(tmp_path, loops=20))  # 240 segments: built in no time, not kept
    assert not path_cache._pending
    monkeypatch.setenv("CGENGINE_PATH_CACHE", "off")
    other = tmp_path / "big"
    other.mkdir()
    scene = _belt(other)
    _, image = _drawn(scene)
    assert not path_cache._pending
    blocked = tmp_path / "file-not-folder"
    blocked.write_text("")
    monkeypatch.setenv("CGENGINE_PATH_CACHE", str(blocked / "paths"))
    _, again = _drawn(scene)
    path_cache.flush()  # cannot make the folder: logged at debug level, nothing raised
    assert (again == image).all()


def test_only_the_latest_scenes_paths_wait_for_exit(cache, tmp_path):
    _drawn(_belt(tmp_path))
    assert len(path_cache._pending) == 1 and not _entries(cache)
    other = tmp_path / "other"
    other.mkdir()
    _drawn(_belt(other, tilt=0.3))
    assert len(path_cache._pending) == 1 and len(_entries(cache)) == 1


def _level_entries(place):
    return sorted(p for p in _entries(place) if "-" in p.stem)


def test_coarser_levels_are_kept_each_in_an_entry_and_read_instead_of_sampled(cache, tmp_path,
                                                                              monkeypatch):
    scene = _belt(tmp_path)
    built, image = _drawn(scene, progressive=False)
    coarser = sorted(k for k in built._points if k)
    assert coarser  # this view wants coarser levels than the finest
    path_cache.flush()
    assert [p.stem.rsplit("-", 1)[1] for p in _level_entries(cache)] == [str(k) for k in coarser]
    sampled, horner = [], core_paths._horner
    monkeypatch.setattr(core_paths, "_horner", lambda c, o, t: sampled.append(len(o)) or
                        horner(c, o, t))
    again, image_again = _drawn(scene, progressive=False)
    assert not sampled  # every level read back
    for k in coarser:
        assert (again.points(k) == built.points(k)).all()
    assert (image_again == image).all() and (image > 200).all(axis=2).sum() > 300
    stamps = {p: p.stat().st_mtime_ns for p in _entries(cache)}
    path_cache.flush()
    assert {p: p.stat().st_mtime_ns for p in _entries(cache)} == stamps  # nothing written again


LEVEL_LIES = {
    "few points": lambda a: a.__setitem__("points", a["points"][:-1]),
    "nan": lambda a: a["points"].__setitem__((0, 0), np.nan),
    "float32": lambda a: a.__setitem__("points", a["points"].astype(np.float32)),
    "another array": lambda a: a.__setitem__("extra", np.zeros(3)),
}


@pytest.mark.parametrize("lie", ["truncate", "flip", *LEVEL_LIES])
def test_a_damaged_or_lying_level_entry_is_removed_and_the_level_sampled(cache, tmp_path, lie):
    scene = _belt(tmp_path)
    built, image = _drawn(scene, progressive=False)
    path_cache.flush()
    entry = _level_entries(cache)[0]
    if lie in ("truncate", "flip"):
        damage(entry, lie)
    else:
        _forge(entry, LEVEL_LIES[lie])
    level = int(entry.stem.rsplit("-", 1)[1])
    again, image_again = _drawn(scene, progressive=False)
    assert not entry.exists()  # removed, and written anew at exit
    assert (again.points(level) == built.points(level)).all() and (image_again == image).all()
    path_cache.flush()
    assert entry.exists()
