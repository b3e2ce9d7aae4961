"""The parsed-scene cache (engine/io/scene_cache.py): a hit gives exactly what parsing gives,
and nothing on disk -- changed content, a damaged or foreign entry, an unusable folder -- can
make a read wrong or fail."""

from __future__ import annotations

import dataclasses
import logging
import os
from pathlib import Path

import numpy as np
import pytest

from engine.io import scene_cache
from engine.io.scene_xml import read_scene

WORLD = """<world><window width="64" height="48"/>
<camera><position x="0" y="5" z="20"/><lookAt x="0" y="0" z="0"/></camera>
<lights><light type="point" posX="1" posY="2" posZ="3" wobble="1"/></lights>
{groups}</world>"""
GROUP = """<group><transform><translate time="{t}" align="true"><point x="{x}" y="0" z="0"/>
<point x="0" y="0" z="{x}"/><point x="-{x}" y="0" z="0"/><point x="0" y="0" z="-{x}"/>
</translate><rotate angle="{a}" x="0" y="1" z="0"/><scale x="2" y="2" z="2"/></transform>
<models><model file="ball.3d"><texture file="t.png"/><color><diffuse R="10" G="20" B="{a}"/>
<shininess value="7"/></color></model></models><group><models><model file="moon.3d"/>
</models></group></group>"""


def _world(folder: Path, count: int = 3, name: str = "s.xml", seed: int = 1) -> Path:
    groups = "".join(GROUP.format(t=5 + k, x=seed + k, a=k % 90) for k in range(count))
    path = folder / name
    path.write_text(WORLD.format(groups=groups))
    return path


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    """The cache on, in a private folder of its own, for files of any size."""
    place = tmp_path / "cache"
    monkeypatch.setenv("CGENGINE_SCENE_CACHE", str(place))
    monkeypatch.setattr(scene_cache, "MIN_BYTES", 0)
    return place


def _same(a, b, where="desc") -> None:
    """Deep equality of two scene descriptions, arrays by value, dtype and writability."""
    assert type(a) is type(b), where
    if dataclasses.is_dataclass(a):
        for field in dataclasses.fields(a):
            _same(getattr(a, field.name), getattr(b, field.name), f"{where}.{field.name}")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and np.array_equal(a, b), where
        assert a.flags.writeable == b.flags.writeable, where
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{where}[{k}]")
    else:
        assert a == b, where


def _entries(place: Path) -> list[Path]:
    return sorted(place.glob("*.scene")) if place.exists() else []


def test_a_hit_is_the_parse_and_says_its_warnings_again(cache, tmp_path, caplog):
    path = _world(tmp_path)
    with caplog.at_level(logging.WARNING, logger="engine.io"):
        parsed = read_scene(path)
        said = [r.getMessage() for r in caplog.records]
    assert len(parsed.warnings) == 1 and "wobble" in parsed.warnings[0] and said
    assert not _entries(cache)  # written at exit, not on the way to the first frame
    scene_cache.flush()
    assert len(_entries(cache)) == 1
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="engine.io"):
        again = read_scene(path)
    assert [r.getMessage() for r in caplog.records] == said
    _same(parsed, again)
    assert again.groups[0].steps[0].points.flags.writeable is False  # built as parsed
    assert again is not parsed


def test_changed_bytes_a_new_name_or_strict_are_parsed_again(cache, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _world(tmp_path)
    read_scene("s.xml")
    scene_cache.flush()
    found = []
    real = scene_cache.lookup
    monkeypatch.setattr(scene_cache, "lookup",
                        lambda *args: found.append(real(*args)) or found[-1])
    _world(tmp_path, seed=4)  # one number differs
    assert read_scene("s.xml").groups[0].steps[0].points[0, 0] == 4.0
    read_scene("./s.xml")  # the description's paths are relative to the name as given
    with pytest.raises(Exception, match="strict"):
        read_scene("s.xml", strict=True)  # its warning is an error
    again = read_scene("s.xml")
    assert [desc is not None for desc in found] == [False, False, False, True]
    assert again.groups[0].steps[0].points[0, 0] == 4.0


def test_small_files_and_files_with_includes_are_not_kept(tmp_path, monkeypatch):
    place = tmp_path / "cache"
    monkeypatch.setenv("CGENGINE_SCENE_CACHE", str(place))
    read_scene(_world(tmp_path))  # a few KiB: under MIN_BYTES
    scene_cache.flush()
    assert not _entries(place)
    monkeypatch.setattr(scene_cache, "MIN_BYTES", 0)
    _world(tmp_path, name="part.xml")
    (tmp_path / "whole.xml").write_text(WORLD.format(groups='<group file="part.xml"/>'))
    assert len(read_scene(tmp_path / "whole.xml").files) == 2
    scene_cache.flush()
    assert not _entries(place)


@pytest.mark.parametrize("damage", ["truncated", "flipped", "garbage", "empty"])
def test_a_damaged_entry_is_parsed_again_and_replaced(cache, tmp_path, damage):
    path = _world(tmp_path)
    parsed = read_scene(path)
    scene_cache.flush()
    (entry,) = _entries(cache)
    blob = entry.read_bytes()
    entry.write_bytes({"truncated": blob[:len(blob) // 2],
                       "flipped": blob[:-20] + bytes([blob[-20] ^ 1]) + blob[-19:],
                       "garbage": b"cgengine-scene 1\n" + b"\x80" * 64,
                       "empty": b""}[damage])
    _same(read_scene(path), parsed)
    assert not _entries(cache)  # removed, and written again at exit
    scene_cache.flush()
    assert len(_entries(cache)) == 1
    _same(read_scene(path), parsed)


def test_a_folder_others_may_write_or_a_foreign_entry_is_not_read(cache, tmp_path,
                                                                  monkeypatch):
    path = _world(tmp_path)
    parsed = read_scene(path)
    scene_cache.flush()
    (entry,) = _entries(cache)
    loads = []
    monkeypatch.setattr(scene_cache.pickle, "loads", lambda *a: loads.append(1) or 1 / 0)
    cache.chmod(0o777)
    _same(read_scene(path), parsed)
    cache.chmod(0o700)
    target = tmp_path / "elsewhere.scene"
    target.write_bytes(entry.read_bytes())
    entry.unlink()
    entry.symlink_to(target)  # never followed
    _same(read_scene(path), parsed)
    assert loads == []


def test_an_unusable_cache_location_only_means_no_cache(tmp_path, monkeypatch):
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("x")
    monkeypatch.setattr(scene_cache, "MIN_BYTES", 0)
    for place in (blocker, blocker / "below", Path("/proc/no/such/place")):
        monkeypatch.setenv("CGENGINE_SCENE_CACHE", str(place))
        path = _world(tmp_path)
        assert len(read_scene(path).groups) == 3
        scene_cache.flush()  # logged at debug level, nothing raised
        assert len(read_scene(path).groups) == 3
    monkeypatch.setenv("CGENGINE_SCENE_CACHE", "off")
    assert scene_cache.folder() is None


def test_the_least_recently_used_entries_go_first(cache, tmp_path, monkeypatch):
    monkeypatch.setattr(scene_cache, "MAX_ENTRIES", 2)
    paths = [_world(tmp_path, name=f"s{k}.xml", seed=k + 1) for k in range(3)]
    key = {path: scene_cache._key(os.fspath(path), path.read_bytes(), False) + ".scene"
           for path in paths}
    for path in paths[:2]:
        read_scene(path)
        scene_cache.flush()
    for age, path in ((200, paths[0]), (100, paths[1])):
        entry = cache / key[path]
        os.utime(entry, (entry.stat().st_mtime - age,) * 2)
    assert read_scene(paths[0]) is not None  # a hit: now the most recently used
    read_scene(paths[2])
    scene_cache.flush()
    assert {entry.name for entry in _entries(cache)} == {key[paths[0]], key[paths[2]]}


def test_the_default_folder_follows_xdg(monkeypatch, tmp_path):
    monkeypatch.delenv("CGENGINE_SCENE_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert scene_cache.folder() == str(tmp_path / "cg-scene-engine" / "scenes")
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert scene_cache.folder() == str(tmp_path / "home" / ".cache" / "cg-scene-engine"
                                       / "scenes")


def test_ctrl_c_while_the_entry_is_written_drops_it_quietly(cache, tmp_path, monkeypatch):
    """At exit the entry is pickled (0.2 s for the solar system); Ctrl-C then leaves no entry,
    no temporary file and no traceback."""
    read_scene(_world(tmp_path))

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(scene_cache.hashlib, "blake2b",
                        lambda *a, real=scene_cache.hashlib.blake2b, **k:
                        interrupted() if a else real(*a, **k))
    scene_cache.flush()  # returns: nothing raised
    assert not _entries(cache) and not list(cache.glob(".*.tmp"))
    assert scene_cache._pending == []
