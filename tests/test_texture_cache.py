"""The texture cache (engine/io/texture_cache.py): a hit gives exactly the image and the mip
levels decoding and filtering give, without decoding; nothing on disk -- changed content, a
damaged, foreign or oddly shaped entry, an unusable folder -- can make a texture wrong or a
load fail."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from engine.core import mipmaps
from engine.io import assets, texture_cache
from engine.io.disk_cache import crc32
from engine.io.scene_desc import AssetRef
from tests.cachecheck import foreign_entries_are_not_read


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    """The cache on, in a folder of its own; no entry of an earlier test waiting."""
    place = tmp_path / "textures"
    monkeypatch.setenv("CGENGINE_TEXTURE_CACHE", str(place))
    texture_cache._pending.clear()
    yield place
    texture_cache._pending.clear()


def _image(folder: Path, name: str = "t.png", size=(37, 21), seed: int = 0) -> Path:
    """An odd-sized RGBA image (its mip chain takes the 3-tap filter) of random texels."""
    rng = np.random.default_rng(seed)
    path = folder / name
    Image.fromarray(rng.integers(0, 256, (size[1], size[0], 4), dtype=np.uint8)).save(path)
    return path


def _load(path: Path):
    """An AssetCache's texture of ``path``, prefetched (the path the cache serves), and its
    levels."""
    store = assets.AssetCache()
    store._plain[os.path.realpath(path)] = path
    store.prefetch_textures()
    store.finish()
    _, image = store.texture(AssetRef(path.name, path.parent))
    return image, mipmaps.mip_levels(image)


def _entries(place: Path) -> list[Path]:
    return sorted(place.glob("*.texture")) if place.is_dir() else []


def test_a_hit_gives_the_decoded_image_and_its_levels_without_decoding(cache, tmp_path,
                                                                       monkeypatch):
    path = _image(tmp_path)
    image, levels = _load(path)
    assert not _entries(cache)  # written at exit, not on the way to the first frame
    texture_cache.flush()
    (entry,) = _entries(cache)
    assert entry.stat().st_mode & 0o777 == 0o600 and cache.stat().st_mode & 0o777 == 0o700
    monkeypatch.setattr(assets, "read_texture", lambda *a: pytest.fail("decoded again"))
    monkeypatch.setattr(mipmaps, "_make_levels", lambda *a: pytest.fail("filtered again"))
    again, again_levels = _load(path)
    assert again.dtype == np.uint8 and again.shape == image.shape and (again == image).all()
    assert not again.flags.writeable
    assert len(again_levels) == len(levels) == len(mipmaps.mip_sizes(37, 21))
    for got, want in zip(again_levels, levels):
        assert got.shape == want.shape and (got == want).all()


def test_changed_content_is_a_miss_and_the_same_bytes_elsewhere_a_hit(cache, tmp_path):
    path = _image(tmp_path)
    _load(path)
    texture_cache.flush()
    copy = tmp_path / "elsewhere"
    copy.mkdir()
    (copy / "t.png").write_bytes(path.read_bytes())
    assert texture_cache.lookup(texture_cache.key_of(copy / "t.png")) is not None
    _image(tmp_path, seed=1)  # the same name, other texels
    assert texture_cache.lookup(texture_cache.key_of(path)) is None
    fresh, _ = _load(path)
    assert (fresh == assets.read_texture(path)).all()


@pytest.mark.parametrize("damage", ["truncate", "flip", "header", "shape", "longer"])
def test_a_damaged_entry_is_removed_and_the_image_decoded_again(cache, tmp_path, damage):
    path = _image(tmp_path)
    image, _ = _load(path)
    texture_cache.flush()
    (entry,) = _entries(cache)
    blob = bytearray(entry.read_bytes())
    magic = len(texture_cache._MAGIC)
    if damage == "truncate":
        blob = blob[:len(blob) // 2]
    elif damage == "flip":
        blob[-1] ^= 0x40
    elif damage in ("header", "shape", "longer"):  # a well-formed entry of a wrong payload
        payload = bytes(blob[magic + 4:])
        size = int.from_bytes(payload[:4], "little")
        listed = json.loads(payload[4:4 + size])
        swapped = json.loads(payload[4:4 + size])
        swapped["arrays"][1][2] = swapped["arrays"][1][2][1::-1] + [3]  # (h, w) of level 1 swapped
        assert listed != swapped
        header = {"header": b"{not json", "shape": json.dumps(swapped).encode(),
                  "longer": payload[4:4 + size]}[damage]
        body = payload[4 + size:] + (b"\0" if damage == "longer" else b"")
        payload = len(header).to_bytes(4, "little") + header + body
        blob = bytearray(texture_cache._MAGIC + crc32(payload) + payload)
    entry.write_bytes(bytes(blob))
    again, _ = _load(path)
    assert (again == image).all()
    assert not entry.exists()  # removed, and written anew at exit
    texture_cache.flush()
    assert len(_entries(cache)) == 1


def test_foreign_folders_files_and_links_are_not_read(cache, tmp_path):
    path = _image(tmp_path)
    _load(path)
    texture_cache.flush()
    (entry,) = _entries(cache)
    foreign_entries_are_not_read(cache, entry, texture_cache.lookup, tmp_path)


def test_off_writes_nothing_and_an_unwritable_folder_is_no_error(tmp_path, monkeypatch):
    texture_cache._pending.clear()
    monkeypatch.setenv("CGENGINE_TEXTURE_CACHE", "off")
    path = _image(tmp_path)
    image, _ = _load(path)
    assert texture_cache.folder() is None and not texture_cache._pending
    blocked = tmp_path / "file-not-folder"
    blocked.write_text("")
    monkeypatch.setenv("CGENGINE_TEXTURE_CACHE", str(blocked / "textures"))
    again, _ = _load(path)
    texture_cache.flush()  # cannot make the folder: logged, nothing raised
    assert (again == image).all() and not texture_cache._pending


def test_the_cache_keeps_its_size_the_least_recently_used_going_first(cache, tmp_path,
                                                                     monkeypatch):
    paths = [_image(tmp_path, name=f"t{k}.png", seed=k) for k in range(4)]
    for path in paths[:3]:
        _load(path)
    texture_cache.flush()
    entries = {e.name: e.stat().st_size for e in _entries(cache)}
    assert len(entries) == 3
    one = max(entries.values())
    first = texture_cache.key_of(paths[0]) + ".texture"
    os.utime(cache / first, (1, 1))  # the oldest
    monkeypatch.setattr(texture_cache, "MAX_BYTES", 3 * one)
    _load(paths[3])
    texture_cache.flush()
    names = {e.name for e in _entries(cache)}
    assert len(names) == 3 and first not in names
    monkeypatch.setattr(texture_cache, "MAX_ENTRIES", 1)
    _load(paths[0])
    texture_cache.flush()
    assert [e.name for e in _entries(cache)] == [first]


@pytest.mark.parametrize("backend", ["soft", "gl"])
def test_a_scene_renders_the_same_pixels_from_the_cache(cache, tmp_path, backend, request,
                                                         monkeypatch):
    """End to end: a textured scene loaded with the cache empty, then again from it (nothing
    decoded), draws the same pixels on both backends."""
    if backend == "gl":
        request.getfixturevalue("gl")
    from engine.ecs.scene import load_scene
    from engine.io import write_3d
    from engine.render.offscreen import render
    from generator.registry import default_registry

    write_3d(tmp_path / "ball.3d", default_registry().get("sphere")(radius=1, slices=24,
                                                                   stacks=12))
    _image(tmp_path, name="skin.png", size=(64, 33), seed=4)
    (tmp_path / "s.xml").write_text(
        "<world><window width='96' height='72'/><camera><position x='0' y='0.6' z='3.2'/>"
        "<lookAt x='0' y='0' z='0'/></camera><lights><light type='directional' dirX='1' "
        "dirY='1' dirZ='1'/></lights><group><models><model file='ball.3d'>"
        "<texture file='skin.png'/></model></models></group></world>")
    first = render(load_scene(tmp_path / "s.xml"), 0.0, (96, 72), backend=backend)
    texture_cache.flush()
    assert len(_entries(cache)) == 1
    monkeypatch.setattr(assets, "read_texture", lambda *a: pytest.fail("decoded again"))
    again = render(load_scene(tmp_path / "s.xml"), 0.0, (96, 72), backend=backend)
    assert (again == first).all() and (first != first[0, 0]).any(axis=2).sum() > 500


def test_a_fifo_in_place_of_an_image_is_not_waited_on(cache, tmp_path):
    """The key is read only from a regular file: a FIFO gets no key (and the decoder refuses
    it), at once."""
    os.mkfifo(tmp_path / "pipe.png")
    assert texture_cache.key_of(tmp_path / "pipe.png") is None
    assert texture_cache.key_of(tmp_path / "missing.png") is None


def test_without_file_owners_the_caches_are_not_used(cache, tmp_path, monkeypatch):
    """Where os.getuid does not exist (no owner to trust), nothing is read or written, and
    nothing fails."""
    from engine.io import disk_cache

    path = _image(tmp_path)
    image, _ = _load(path)
    texture_cache.flush()
    assert len(_entries(cache)) == 1
    monkeypatch.delattr(os, "getuid")
    assert not disk_cache.private(str(cache))
    assert texture_cache.lookup(texture_cache.key_of(path)) is None
    again, _ = _load(path)
    texture_cache.flush()  # not written: the folder cannot be trusted here
    assert (again == image).all()


def test_the_budget_reads_a_kept_images_size_from_its_entry_without_pillow(cache, tmp_path):
    """Once an image is kept, the memory budget's size of it comes from the entry's header:
    Pillow is not imported on the way to the first frame (25-40 ms of the solar system's)."""
    import subprocess
    import sys

    path = _image(tmp_path, size=(37, 21))
    _load(path)
    texture_cache.flush()
    code = ("import sys; from engine.io.budget import texture_pixels; "
            f"print(texture_pixels({str(path)!r}), 'PIL.Image' in sys.modules)")
    env = dict(os.environ, CGENGINE_TEXTURE_CACHE=str(cache))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, env=env)
    assert out.stdout.split() == ["(777,", "777)", "False"], out.stderr


@pytest.mark.parametrize("damage", ["magic", "size", "json", "channels", "short"])
def test_a_damaged_entry_header_leaves_the_budget_to_the_images_own(cache, tmp_path, damage):
    from engine.io.budget import texture_pixels

    path = _image(tmp_path, size=(37, 21))
    _load(path)
    texture_cache.flush()
    (entry,) = _entries(cache)
    blob = bytearray(entry.read_bytes())
    at = len(texture_cache._MAGIC) + 4  # the payload: header size, JSON header, arrays
    size = int.from_bytes(blob[at:at + 4], "little")
    if damage == "magic":
        blob[0] ^= 1
    elif damage == "size":
        blob[at:at + 4] = (1 << 30).to_bytes(4, "little")
    elif damage == "json":
        blob[at + 4] = ord("}")
    elif damage == "channels":  # a smaller claim than the image: the file's own header wins
        blob[at + 4:at + 4 + size] = b"[[2, 3, 3]]".ljust(size)
    else:
        blob = blob[:at + 2]
    entry.write_bytes(bytes(blob))
    assert texture_cache.kept_pixels(path) is None
    assert texture_pixels(path) == (777, 777)


def test_each_image_file_is_hashed_once_a_process(cache, tmp_path, monkeypatch):
    import hashlib

    hashed = []
    digest = hashlib.file_digest
    monkeypatch.setattr(hashlib, "file_digest", lambda *a: hashed.append(1) or digest(*a))
    path = _image(tmp_path, name="once.png")
    key = texture_cache.key_of(path)
    assert texture_cache.key_of(path) == key and len(hashed) == 1
    _image(tmp_path, name="once.png", seed=5)  # rewritten: hashed again, another key
    assert texture_cache.key_of(path) != key and len(hashed) == 2
