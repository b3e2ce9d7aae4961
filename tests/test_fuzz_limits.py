"""Hostile inputs at the edges: DTDs and entities, files a scene does not name, huge textures and
image sizes over the memory budget.  Each is refused (or reduced) up front with one line, fast.

tests/test_scene_xml.py already refuses billion laughs, external entities and network DTDs in
``parse_scene``; here the same attacks go through ``engine validate`` and file-backed includes,
with an audit hook recording every file the process opens.
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
import struct
import sys
import time
import tracemalloc
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from engine.cli import main as engine_main
from engine.core.errors import BudgetError, FormatError, UsageError
from engine.ecs import load_scene
from engine.io import write_3d
from engine.io.assets import MAX_TEXTURE_SIDE, read_texture
from engine.render.offscreen import MEMORY_BUDGET, check_budget, render_animation
from generator.cli import main as generator_main
from generator.registry import default_registry

# --------------------------------------------------------------------------- what is opened

_OPENED: list[str] | None = None


def _audit(event: str, args) -> None:
    if event == "open" and _OPENED is not None and isinstance(args[0], (str, bytes)):
        _OPENED.append(os.path.realpath(os.fsdecode(args[0])))


sys.addaudithook(_audit)   # for the whole session: it only records inside opened_files()


@contextlib.contextmanager
def opened_files():
    """The real paths of every file opened (by Python code, Pillow included) in the block."""
    global _OPENED
    _OPENED = seen = []
    try:
        yield seen
    finally:
        _OPENED = None


def _drop_cli_log_handlers() -> None:
    root = logging.getLogger()
    for handler in [h for h in root.handlers if getattr(h, "_engine_cli", False)]:
        root.removeHandler(handler)


def engine(capsys, *argv) -> tuple[int, str, str]:
    _drop_cli_log_handlers()   # `engine` keeps its first handler, bound to an older capsys stream
    try:
        code = engine_main([str(a) for a in argv])
    finally:
        _drop_cli_log_handlers()
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def error_line(err: str) -> str:
    """The one error line (`engine render --backend auto` also says which backend it uses)."""
    lines = [line for line in err.splitlines()
             if line.startswith("engine: ") and not line.startswith("engine: using the ")]
    assert len(lines) == 1, err
    return lines[0]


def ball(folder: Path) -> Path:
    write_3d(folder / "ball.3d", default_registry().get("sphere")(radius=1, slices=8, stacks=4))
    return folder / "ball.3d"


# --------------------------------------------------------------------------- DTDs and entities

ATTACKS = {
    "billion laughs": '<?xml version="1.0"?>\n<!DOCTYPE w [<!ENTITY a "aaaaaaaaaa">'
                      + "".join(f'<!ENTITY {c}{i} "{("&" + (c + str(i - 1) if i else "a") + ";") * 10}">'
                                for c in "b" for i in range(1, 9))
                      + ']>\n<world><group><models><model file="&b8;"/></models></group></world>',
    "external entity": '<!DOCTYPE world [<!ENTITY x SYSTEM "file://{secret}">]>\n'
                       '<world><group><models><model file="&x;"/></models></group></world>',
    "parameter entity": '<!DOCTYPE world [<!ENTITY % p SYSTEM "file://{secret}"> %p;]>\n'
                        "<world/>",
    "external DTD": '<!DOCTYPE world SYSTEM "file://{secret}">\n<world/>',
    "network DTD": '<!DOCTYPE world PUBLIC "-//x//y" "http://203.0.113.1/evil.dtd">\n<world/>',
    "DOCTYPE after comments": "<!-- <group> -->\n<?pi x?>\n<!DOCTYPE world "
                              '[<!ENTITY x SYSTEM "file://{secret}">]><world>&x;</world>',
}


@pytest.mark.parametrize("name", sorted(ATTACKS))
@pytest.mark.parametrize("where", ["scene", "include"])
def test_dtds_and_entities_are_refused_through_the_command_line(tmp_path, capsys, name, where):
    secret = tmp_path / "secret.xml"
    secret.write_text('<!ENTITY y "leaked">')
    attack = ATTACKS[name].replace("{secret}", str(secret))
    scene = tmp_path / "scene.xml"
    if where == "scene":
        scene.write_text(attack)
    else:
        (tmp_path / "inc.xml").write_text(attack)
        scene.write_text('<world><group file="inc.xml"/></world>')
    start = time.perf_counter()
    with opened_files() as opened:
        code, _, err = engine(capsys, "validate", scene)
    assert time.perf_counter() - start < 2
    assert code == 2 and "DTDs and entities are not allowed" in error_line(err)
    assert "leaked" not in err and "aaaa" not in err
    assert str(secret) not in opened


def test_undeclared_entities_and_xinclude_read_nothing(tmp_path, capsys):
    secret = tmp_path / "secret.xml"
    secret.write_text("<world><group><models><model file='ball.3d'/></models></group></world>")
    ball(tmp_path)
    scene = tmp_path / "scene.xml"
    scene.write_text('<world><group><models><model file="&x;"/></models></group></world>')
    code, _, err = engine(capsys, "validate", scene)
    assert code == 2 and "malformed XML" in error_line(err) and "'x'" in err
    scene.write_text('<world xmlns:xi="http://www.w3.org/2001/XInclude">'
                     f'<xi:include href="{secret}"/><group><xi:include href="secret.xml"/>'
                     "</group></world>")
    with opened_files() as opened:
        code, out, err = engine(capsys, "validate", scene)
    assert code == 0 and "0 models" in out and "unknown element" in err
    assert str(secret) not in opened


def test_a_scene_reads_exactly_the_files_it_names(tmp_path, capsys):
    """Decoys -- file attributes where the schema has none, an include outside <xmls>, a model
    inside an unknown element, a player group on an orbital camera -- are never opened."""
    ball(tmp_path)
    Image.new("RGB", (4, 4), (1, 2, 3)).save(tmp_path / "t.png")
    (tmp_path / "inc.xml").write_text("<world><group><models><model file='ball.3d'/></models>"
                                      "</group></world>")
    decoys = [tmp_path / f"decoy{i}.xml" for i in range(5)]
    for decoy in decoys:
        decoy.write_text("<world/>")
    scene = tmp_path / "scene.xml"
    scene.write_text(
        '<world file="decoy0.xml"><camera><position x="0" y="0" z="5"/><lookAt x="0" y="0" '
        'z="0"/><group file="decoy1.xml"/></camera><xml file="decoy2.xml"/>'
        '<group><models><model file="ball.3d"><texture file="t.png"/></model>'
        '<stuff><model file="decoy3.xml"/></stuff></models><lights file="decoy4.xml"/></group>'
        '<xmls><xml file="inc.xml"/></xmls></world>')
    load_scene(scene).close()                       # imports and caches warmed up
    with opened_files() as opened:
        load_scene(scene).close()
    named = {os.path.realpath(tmp_path / n) for n in ("scene.xml", "inc.xml", "ball.3d", "t.png")}
    assert named == {p for p in opened if p.startswith(os.path.realpath(tmp_path))}
    assert sorted(opened).count(os.path.realpath(tmp_path / "ball.3d")) == 1  # read once


def test_devices_and_folders_named_by_a_scene_are_refused_without_reading(tmp_path, capsys):
    ball(tmp_path)
    for body, fragment in [
        ('<xmls><xml file="/dev/zero"/></xmls>', "'/dev/zero' is not a regular file"),
        ('<group file="."/>', "is not a regular file"),
        ('<group><models><model file="/dev/zero"/></models></group>',
         "file '/dev/zero' cannot be read (/dev/zero: a character device"),
        ('<group><models><model file="."/></models></group>', ": a directory; tried:"),
    ]:
        (tmp_path / "scene.xml").write_text(f"<world>{body}</world>")
        tracemalloc.start()
        code, _, err = engine(capsys, "validate", tmp_path / "scene.xml")
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert code == 2 and fragment in error_line(err), err
        assert peak < 32 * 2**20, f"{body}: {peak / 2**20:.0f} MiB"
    (tmp_path / "scene.xml").write_text('<world><group><models><model file="ball.3d">'
                                        '<texture file="/dev/zero"/></model></models></group>'
                                        "</world>")
    code, _, err = engine(capsys, "validate", tmp_path / "scene.xml")
    assert code == 0 and "using the fallback texture" in err


def test_includes_are_read_without_a_buffer_of_the_size_limit(tmp_path):
    """Found by the fuzz tests: every include was read with read(256 MiB + 1), which makes a
    256 MiB buffer however small the file."""
    from engine.io.xml_safe import read_xml_bytes

    path = tmp_path / "small.xml"
    path.write_text("<world/>")
    tracemalloc.start()
    assert read_xml_bytes(path) == b"<world/>"
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 4 * 2**20


# --------------------------------------------------------------------------- huge textures


def _png_header(width: int, height: int) -> bytes:
    """A PNG that claims width x height (a few bytes on disk, a bomb if decoded)."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + \
            struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2,
                                                               0, 0, 0))
            + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b""))


def _textured_scene(folder: Path, texture: str) -> Path:
    ball(folder)
    scene = folder / "scene.xml"
    scene.write_text(f'<world><group><models><model file="ball.3d"><texture file="{texture}"/>'
                     "</model></models></group></world>")
    return scene


def test_a_texture_over_the_backend_limit_is_downscaled_with_a_warning(tmp_path, caplog):
    img = Image.new("RGB", (12000, 4000), (10, 200, 30))
    img.paste((250, 0, 0), (0, 0, 6000, 2000))             # the top-left quarter is red
    img.save(tmp_path / "huge.png", compress_level=1)      # solid areas: 0.6 MB on disk
    with caplog.at_level(logging.WARNING, "engine.io"):
        scene = load_scene(_textured_scene(tmp_path, "huge.png"))
    image = scene.textures.images[0]
    assert image.shape == (2731, MAX_TEXTURE_SIDE, 4)       # aspect ratio kept
    assert (image[-1, 0] == (250, 0, 0, 255)).all()        # bottom row first: the top is last
    assert (image[0, -1] == (10, 200, 30, 255)).all()
    assert "is 12000x4000" in caplog.text and "downscaled to 8192x2731" in caplog.text
    scene.close()


def test_a_huge_jpeg_is_decoded_at_a_reduced_scale(tmp_path, caplog):
    Image.new("RGB", (16400, 60), (0, 0, 255)).save(tmp_path / "wide.jpg")
    with caplog.at_level(logging.WARNING, "engine.io"):
        image = read_texture(tmp_path / "wide.jpg")
    assert image.shape == (30, MAX_TEXTURE_SIDE, 4) and "downscaled" in caplog.text
    assert abs(int(image[15, 100, 2]) - 255) < 8


@pytest.mark.parametrize("size", [(12000, 12000), (30000, 30000), (65535, 65535)])
def test_a_texture_too_large_to_decode_is_a_warning_and_the_checker(tmp_path, capsys, size):
    """A 30000x30000 PNG header raised Pillow's DecompressionBombError through the loader."""
    (tmp_path / "bomb.png").write_bytes(_png_header(*size))
    start = time.perf_counter()
    code, out, err = engine(capsys, "validate", _textured_scene(tmp_path, "bomb.png"))
    assert time.perf_counter() - start < 2
    assert code == 0 and "valid (1 groups, 1 models" in out
    assert "too large to decode" in err and "using the fallback texture" in err
    with pytest.raises(FormatError, match="too large to decode"):
        read_texture(tmp_path / "bomb.png")


# --------------------------------------------------------------------------- image sizes


@pytest.fixture
def small_scene(tmp_path) -> Path:
    ball(tmp_path)
    scene = tmp_path / "scene.xml"
    scene.write_text("<world><window width='40' height='30'/><camera><position x='0' y='0' "
                     "z='5'/><lookAt x='0' y='0' z='0'/></camera><group><models>"
                     "<model file='ball.3d'/></models></group></world>")
    return scene


@pytest.mark.parametrize("backend", ["soft", "auto"])
@pytest.mark.parametrize("size", ["100000x100000", "20000x20000", "99999999999999999999x9"])
def test_an_image_over_the_memory_budget_is_refused_up_front(small_scene, tmp_path, capsys,
                                                             backend, size):
    start = time.perf_counter()
    code, _, err = engine(capsys, "render", small_scene, "-o", tmp_path / "out.png",
                          "--size", size, "--backend", backend)
    assert time.perf_counter() - start < 5
    line = error_line(err)
    assert code == 2 and f"a {size} image would need about" in line and "GiB of memory" in line
    assert "budget 4 GiB" in line and not (tmp_path / "out.png").exists()


def test_a_scene_window_over_the_budget_is_refused_too(tmp_path, capsys):
    ball(tmp_path)
    (tmp_path / "s.xml").write_text("<world><window width='100000' height='100000'/><group>"
                                    "<models><model file='ball.3d'/></models></group></world>")
    code, _, err = engine(capsys, "render", tmp_path / "s.xml", "-o", tmp_path / "o.png",
                          "--backend", "soft")
    assert code == 2 and "a 100000x100000 image would need" in error_line(err)


def test_an_animation_over_the_budget_is_refused_before_its_first_frame(small_scene, tmp_path,
                                                                       capsys):
    start = time.perf_counter()
    code, _, err = engine(capsys, "render", small_scene, "-o", tmp_path / "a.gif", "--size",
                          "2000x2000", "--frames", "600", "--backend", "soft")
    assert time.perf_counter() - start < 5
    assert code == 2 and "600 frames held for the animation" in error_line(err)
    assert "frames_%04d.png" in err and list(tmp_path.glob("a*")) == []


def test_budget_estimates():
    check_budget("soft", 4096, 4096)                       # 2.5 GiB
    check_budget("gl", 12000, 12000)                       # 3.8 GiB
    with pytest.raises(BudgetError, match=r"about 7\.0 GiB"):  # it peaked at 7.1 GB
        check_budget("gl", 16384, 16384)
    with pytest.raises(BudgetError, match=r"textures \(403 Mpixels\) would need about 4\.5 GiB"):
        check_budget("gl", 256, 256, texture_pixels=6 * 8192**2)
    with pytest.raises(BudgetError, match="60 frames held"):  # 2 bytes a pixel held (GIF)
        check_budget("soft", 4096, 4096, frames_held=60)
    check_budget("soft", 4096, 4096, frames_held=60, animation="WEBP")  # 1: 3.4 GiB
    assert MEMORY_BUDGET == 4 * 2**30


@pytest.mark.parametrize("argv, message", [
    (["-o", "a%d%d.png", "--frames", "2"], "a frame pattern holds one frame number"),
    (["-o", "100%.gif"], "a frame pattern holds one frame number"),
    (["-o", "f_%s.png", "--frames", "2"], "a frame pattern holds one frame number"),
    (["-o", "a.gif", "--frames", "2", "--fps", "1e-300"], "fps must be at least"),
    (["-o", "a.webp", "--frames", "2", "--fps", "0.001"], "fps must be at least"),
    (["-o", "a.xyz"], "cannot write images as '.xyz'"),
    (["-o", "f_%02d.xyz", "--frames", "2"], "cannot write images as '.xyz'"),
    (["-o", "a.xbm"], "cannot write mode RGB as XBM"),
])
def test_bad_output_names_are_one_line_and_write_nothing(small_scene, tmp_path, capsys,
                                                         monkeypatch, argv, message):
    """Found here: these raised TypeError, ValueError, OverflowError or KeyError."""
    monkeypatch.chdir(tmp_path)
    code, _, err = engine(capsys, "render", small_scene, "--backend", "soft", *argv)
    assert code == 2 and message in error_line(err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ball.3d", "scene.xml"]


def test_frame_patterns_apply_to_the_file_name_only(small_scene, tmp_path):
    folder = tmp_path / "100%"
    folder.mkdir()
    scene = load_scene(small_scene)
    assert render_animation(scene, folder / "f_%%_%02d.png", 2, 10.0, size=(8, 6)) == 2
    assert sorted(p.name for p in folder.iterdir()) == ["f_%_00.png", "f_%_01.png"]
    with pytest.raises(UsageError, match="frames >= 1 and fps > 0"):
        render_animation(scene, folder / "a.gif", 0, 10.0)
    scene.close()
    assert np.asarray(Image.open(folder / "f_%_01.png")).shape == (6, 8, 3)


@pytest.fixture(scope="module")
def six_8k_textures(tmp_path_factory):
    """Six 8192 x 8192 PNGs of 0.2 MB each: 1.5 GB decoded, far more in a backend's copies."""
    folder = tmp_path_factory.mktemp("textures")
    Image.fromarray(np.zeros((8192, 8192, 3), np.uint8)).save(folder / "t0.png")
    for i in range(1, 6):
        shutil.copy(folder / "t0.png", folder / f"t{i}.png")
    assert generator_main(["box", "1", "1", str(folder / "box.3d")]) == 0
    models = "".join(f"<model file='box.3d'><texture file='t{i}.png'/></model>" for i in range(6))
    (folder / "s.xml").write_text(f"<world><window width='256' height='256'/><lights><light "
                                  f"type='point' posX='1' posY='2' posZ='3'/></lights><group>"
                                  f"<models>{models}</models></group></world>")
    return folder / "s.xml"


@pytest.mark.parametrize("backend", ["soft", "gl"])
def test_textures_over_the_budget_are_refused_before_they_are_decoded(six_8k_textures, backend,
                                                                       capsys):
    tracemalloc.start()
    start = time.perf_counter()
    code, _, err = engine(capsys, "render", six_8k_textures, "-o",
                          six_8k_textures.parent / "out.png", "--backend", backend)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert code == 2, err
    assert f"loading and drawing with the {backend} backend would need about" in error_line(err)
    assert "6 textures of 403 Mpixels" in error_line(err)
    assert peak < 64 * 2**20 and time.perf_counter() - start < 5  # nothing was decoded
    assert not (six_8k_textures.parent / "out.png").exists()


def test_a_model_whose_parsing_is_over_the_budget_is_refused_unread(tmp_path, capsys):
    from engine.io.budget import MODEL_KEPT_PER_BYTE, parse_bytes

    size = 900 * 2**20  # sparse; under the reader's 1 GiB cap, over the budget once parsed
    with open(tmp_path / "big.3d", "wb") as handle:
        handle.truncate(size)
    (tmp_path / "s.xml").write_text("<world><group><models><model file='big.3d'/></models>"
                                    "</group></world>")
    start = time.perf_counter()
    code, _, err = engine(capsys, "validate", tmp_path / "s.xml")
    need = (parse_bytes(size) + size * MODEL_KEPT_PER_BYTE) / 2**30  # by the reader it needs
    assert code == 2 and f"loading would need about {need:.1f} GiB" in error_line(err)
    assert "1 model of 900 MiB" in error_line(err) and time.perf_counter() - start < 5
