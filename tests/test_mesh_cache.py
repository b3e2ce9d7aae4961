"""The mesh cache (engine/io/mesh_cache.py): a hit gives exactly the mesh the parse gives, and
says its warnings again, without parsing; nothing on disk -- changed content, another name, a
damaged or lying entry, an unusable folder -- can make a model wrong or a load fail."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest

from engine.core.errors import FormatError
from engine.io import mesh_cache, obj_read, write_3d
from engine.io.disk_cache import crc32
from generator.registry import default_registry
from tests.cachecheck import damage as damaged
from tests.cachecheck import foreign_entries_are_not_read


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    """The cache on, in a folder of its own; no entry of an earlier test waiting."""
    place = tmp_path / "meshes"
    monkeypatch.setenv("CGENGINE_MESH_CACHE", str(place))
    mesh_cache._pending.clear()
    yield place
    mesh_cache._pending.clear()


def _model(folder: Path, name: str = "ball.3d", slices: int = 40, extra: str = "") -> Path:
    """A sphere's .3d file of more than MIN_BYTES (``extra`` lines appended)."""
    path = folder / name
    write_3d(path, default_registry().get("sphere")(radius=1, slices=slices, stacks=slices))
    if extra:
        with open(path, "a") as out:
            out.write(extra)
    assert path.stat().st_size >= mesh_cache.MIN_BYTES
    return path


def _entries(place: Path) -> list[Path]:
    return sorted(place.glob("*.mesh")) if place.is_dir() else []


def _same(a, b) -> None:
    for name in ("positions", "indices", "normals", "texcoords"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            assert x.dtype == y.dtype and x.shape == y.shape and (x == y).all(), name


def test_a_hit_gives_the_parsed_mesh_without_parsing(cache, tmp_path, monkeypatch):
    path = _model(tmp_path)
    mesh = obj_read.read_obj(path)
    assert not _entries(cache)  # written at exit, not on the way to the first frame
    mesh_cache.flush()
    (entry,) = _entries(cache)
    assert entry.stat().st_mode & 0o777 == 0o600 and cache.stat().st_mode & 0o777 == 0o700
    monkeypatch.setattr(obj_read, "parse_obj", lambda *a: pytest.fail("parsed again"))
    monkeypatch.setattr(obj_read, "scan", lambda *a: pytest.fail("scanned again"))
    again = obj_read.read_obj(path)
    _same(again, mesh)
    again.positions[0] += 1.0  # its own arrays: writable, and not another load's
    assert (obj_read.read_obj(path).positions[0] == mesh.positions[0]).all()


def test_the_parses_warnings_are_said_again_on_a_hit(cache, tmp_path, caplog):
    path = _model(tmp_path, extra="l 1 2\nnonsense here\n")
    with caplog.at_level(logging.WARNING, logger="engine.io"):
        obj_read.read_obj(path)
    said = [r.getMessage() for r in caplog.records]
    assert len(said) == 2 and all(str(path) in text for text in said)
    mesh_cache.flush()
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="engine.io"):
        obj_read.read_obj(path)
    assert [r.getMessage() for r in caplog.records] == said


def test_changed_content_or_another_name_is_a_miss(cache, tmp_path):
    path = _model(tmp_path)
    obj_read.read_obj(path)
    mesh_cache.flush()
    other = tmp_path / "other.3d"
    other.write_bytes(path.read_bytes())
    assert mesh_cache.lookup(mesh_cache.key_of(str(other), other.read_bytes())) is None
    _model(tmp_path, slices=41)  # the same name, another sphere
    fresh = obj_read.read_obj(path)
    assert mesh_cache.lookup(mesh_cache.key_of(str(path), path.read_bytes())) is None
    _same(fresh, obj_read.parse_obj(path.read_text(), str(path)))


def _rewrite(entry: Path, header: dict | None = None, body=None) -> None:
    """The entry made anew around another header or body, with a good digest."""
    import json

    payload = entry.read_bytes()[len(mesh_cache._MAGIC) + 4:]
    size = int.from_bytes(payload[:4], "little")
    old = json.loads(payload[4:4 + size])
    text = json.dumps(header if header is not None else old).encode()
    rest = body(payload[4 + size:], old) if body else payload[4 + size:]
    new = len(text).to_bytes(4, "little") + text + rest
    entry.write_bytes(mesh_cache._MAGIC + crc32(new) + new)


@pytest.mark.parametrize("damage", ["truncate", "flip", "dtype", "missing", "nan", "index",
                                    "longer", "warnings"])
def test_a_damaged_or_lying_entry_is_removed_and_the_file_parsed_again(cache, tmp_path, damage):
    path = _model(tmp_path)
    mesh = obj_read.read_obj(path)
    mesh_cache.flush()
    (entry,) = _entries(cache)
    if damage in ("truncate", "flip"):
        damaged(entry, damage)
    elif damage == "dtype":  # positions said to be float32: not MeshData's own type
        _rewrite(entry, {"arrays": [[n, "<f4" if n == "positions" else t, s]
                                    for n, t, s in _header(entry)["arrays"]], "warnings": []})
    elif damage == "missing":
        _rewrite(entry, {"arrays": [a for a in _header(entry)["arrays"] if a[0] != "indices"],
                         "warnings": []}, body=lambda rest, old: rest)
    elif damage == "nan":  # a good digest over a NaN: MeshData's own check refuses it
        _rewrite(entry, body=lambda rest, old: np.full(1, np.nan).tobytes() + rest[8:])
    elif damage == "index":  # the last index out of range
        _rewrite(entry, body=lambda rest, old: _last_index(rest, old, 10**9))
    elif damage == "longer":
        _rewrite(entry, body=lambda rest, old: rest + b"\0")
    else:
        _rewrite(entry, {"arrays": _header(entry)["arrays"], "warnings": [3]})
    again = obj_read.read_obj(path)
    _same(again, mesh)
    assert not entry.exists()  # removed, and written anew at exit
    mesh_cache.flush()
    assert len(_entries(cache)) == 1


def _header(entry: Path) -> dict:
    import json

    payload = entry.read_bytes()[len(mesh_cache._MAGIC) + 4:]
    return json.loads(payload[4:4 + int.from_bytes(payload[:4], "little")])


def _last_index(rest: bytes, header: dict, value: int) -> bytes:
    """``rest`` (the arrays) with the last index set to ``value``."""
    offset = 0
    for name, dtype, shape in header["arrays"]:
        count = int(np.prod(shape)) * np.dtype(dtype).itemsize
        if name == "indices":
            end = offset + count
            return rest[:end - 8] + np.array([value], "<i8").tobytes() + rest[end:]
        offset += count
    raise AssertionError("no indices")


def test_small_broken_and_foreign_files_are_never_kept(cache, tmp_path):
    small = tmp_path / "small.3d"
    write_3d(small, default_registry().get("box")(length=1, divisions=1))
    assert small.stat().st_size < mesh_cache.MIN_BYTES
    obj_read.read_obj(small)
    broken = _model(tmp_path, name="broken.3d", extra="f 1 2 999999\n")
    with pytest.raises(FormatError):
        obj_read.read_obj(broken)
    mesh_cache.flush()
    assert not _entries(cache)
    path = _model(tmp_path)
    obj_read.read_obj(path)
    mesh_cache.flush()
    (entry,) = _entries(cache)
    foreign_entries_are_not_read(cache, entry, mesh_cache.lookup, tmp_path)


def test_off_writes_nothing_and_an_unwritable_folder_is_no_error(tmp_path, monkeypatch):
    mesh_cache._pending.clear()
    monkeypatch.setenv("CGENGINE_MESH_CACHE", "off")
    path = _model(tmp_path)
    mesh = obj_read.read_obj(path)
    assert mesh_cache.folder() is None and not mesh_cache._pending
    blocked = tmp_path / "file-not-folder"
    blocked.write_text("")
    monkeypatch.setenv("CGENGINE_MESH_CACHE", str(blocked / "meshes"))
    again = obj_read.read_obj(path)
    mesh_cache.flush()  # cannot make the folder: logged at debug level, nothing raised
    _same(again, mesh)


@pytest.mark.parametrize("lie", ["object", "negative", "duplicate", "not-list", "big-header"])
def test_array_entries_round_trip_and_refuse_what_no_writer_makes(lie):
    import json

    from engine.io.disk_cache import pack_arrays, unpack_arrays

    arrays = [("a", np.arange(6, dtype="<i8").reshape(2, 3)), ("b", np.zeros((0, 3))),
              ("c", np.arange(4, dtype=np.uint8))]
    payload = pack_arrays(arrays, note=["x"])
    back, extra = unpack_arrays(payload)
    assert extra == {"note": ["x"]} and [n for n, _ in back] == ["a", "b", "c"]
    for (_, want), (_, got) in zip(arrays, back):
        assert got.dtype == want.dtype and got.shape == want.shape and (got == want).all()
    size = int.from_bytes(payload[:4], "little")
    header = json.loads(payload[4:4 + size])
    if lie == "object":
        header["arrays"][0][1] = "|O"
    elif lie == "negative":
        header["arrays"][1][2] = [-1, 3]
    elif lie == "duplicate":
        header["arrays"][2][0] = "a"
    elif lie == "not-list":
        header["arrays"] = {"a": 1}
    text = json.dumps(header).encode()
    if lie == "big-header":
        forged = (len(payload) * 2).to_bytes(4, "little") + payload[4:]
    else:
        forged = len(text).to_bytes(4, "little") + text + payload[4 + size:]
    with pytest.raises(ValueError):
        unpack_arrays(forged)


def test_meshes_waiting_for_exit_are_written_early_past_a_cap(cache, tmp_path, monkeypatch):
    first, second = _model(tmp_path, name="a.3d"), _model(tmp_path, name="b.3d", slices=41)
    size = mesh_cache._nbytes(obj_read.read_obj(first))
    monkeypatch.setattr(mesh_cache, "MAX_PENDING", size + 1)
    assert not _entries(cache) and len(mesh_cache._pending) == 1
    obj_read.read_obj(second)  # the two would pass the cap: the first is written now
    assert len(_entries(cache)) == 1 and len(mesh_cache._pending) == 1
    mesh_cache.flush()
    assert len(_entries(cache)) == 2
