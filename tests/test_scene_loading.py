"""Whole scenes from XML: every reference scene loads, files are read once, bad scenes say why,
and the engine info / validate commands."""

from __future__ import annotations

import logging

import numpy as np
import pytest

import engine.io.assets as assets
from engine.cli import main as engine_main
from engine.core.errors import FormatError
from engine.ecs import Texture, load_scene
from engine.io import write_3d
from generator.registry import default_registry


def _scenes(shared):
    return sorted((shared / "seed-tests" / "scenes").glob("*/*.xml")) + \
        sorted((shared / "seed-project" / "scenes").glob("*.xml"))


def test_every_reference_scene_loads(shared):
    scenes = _scenes(shared)
    assert len(scenes) >= 30
    for path in scenes:
        scene = load_scene(path)
        scene.update(1.234)
        assert scene.total_models > 0, path
        assert np.isfinite(scene.arrays.world).all() and np.isfinite(scene.arrays.spheres).all()
        scene.close()


def test_solar_system_reads_each_file_once(shared, monkeypatch):
    reads = {"models": [], "textures": []}
    real_obj, real_tex = assets.read_obj, assets.read_texture
    monkeypatch.setattr(assets, "read_obj", lambda p: reads["models"].append(p) or real_obj(p))
    monkeypatch.setattr(assets, "read_texture", lambda p: reads["textures"].append(p) or real_tex(p))
    scene = load_scene(shared / "seed-project" / "solar-system" / "scene.xml")
    assert scene.total_models == 4016
    assert len(reads["models"]) == len(set(reads["models"])) == 3
    assert len(reads["textures"]) == len(set(reads["textures"])) == 12
    assert len(scene.meshes) == 3 and len(scene.textures) == 12
    scene.update(0.0)
    assert 0 < scene.drawn_models < scene.total_models  # the default camera culls part of it


def _scene_file(tmp_path, body: str, model: bool = True) -> str:
    if model:
        write_3d(tmp_path / "ball.3d", default_registry().get("sphere")(radius=1, slices=8, stacks=4))
    path = tmp_path / "scene.xml"
    path.write_text(f"<world><window width='64' height='64'/><camera><position x='0' y='0' z='10'/>"
                    f"<lookAt x='0' y='0' z='0'/></camera>{body}</world>")
    return str(path)


def test_missing_model_is_a_warning_the_model_skipped_and_an_error_when_strict(tmp_path, caplog,
                                                                               capsys):
    """As a missing texture: the scene loads without the model, the warning names the element
    and the paths tried (once per file, however many models use it), the summary counts it."""
    from engine.cli import main as engine_main

    path = _scene_file(tmp_path, "<group><models>\n<model file='nope.3d'/><model file='ball.3d'/>"
                                 "<model file='nope.3d'/></models></group>")
    scene = load_scene(path, assets=[tmp_path / "extra"])
    assert scene.total_models == 1 and scene.skipped_models == 2
    said = [r.getMessage() for r in caplog.records if "nope.3d" in r.getMessage()]
    assert len(said) == 1 and said[0].startswith(f"{path}:2:1: file 'nope.3d' not found (tried: ")
    assert str(tmp_path / "nope.3d") in said[0] and str(tmp_path / "extra" / "nope.3d") in said[0]
    assert said[0].endswith("; the model is skipped")
    with pytest.raises(FormatError) as info:
        load_scene(path, assets=[tmp_path / "extra"], strict=True)
    assert str(info.value).startswith(f"{path}:2:1: file 'nope.3d' not found")
    assert engine_main(["render", path, "-o", str(tmp_path / "o.png"), "--backend", "soft"]) == 0
    assert "1/1 models drawn, 2 models skipped (file missing) (soft backend)" in \
        capsys.readouterr().out
    assert engine_main(["validate", path, "--strict"]) == 2


def test_search_folders_find_assets(tmp_path):
    (tmp_path / "lib").mkdir()
    write_3d(tmp_path / "lib" / "thing.3d", default_registry().get("plane")(length=1, divisions=1))
    path = _scene_file(tmp_path, "<group><models><model file='thing.3d'/></models></group>")
    assert load_scene(path, assets=[tmp_path / "lib"]).total_models == 1


def test_missing_texture_is_a_warning_and_a_checker(tmp_path, caplog):
    path = _scene_file(tmp_path, "<group><models><model file='ball.3d'><texture file='gone.png'/>"
                       "</model><model file='ball.3d'><texture file='gone.png'/></model>"
                       "</models></group>")
    scene = load_scene(path)
    handles = {t.handle for _, t in scene.query(Texture)}
    assert len(handles) == 1
    image = scene.textures.images[handles.pop()]
    assert image.shape[2] == 4 and {tuple(p) for p in image.reshape(-1, 4)} == {
        (255, 0, 255, 255), (0, 0, 0, 255)}
    warnings = [r.getMessage() for r in caplog.records if "gone.png" in r.getMessage()]
    assert len(warnings) == 1 and "fallback texture" in warnings[0]


def test_textures_are_decoded_bottom_row_first(tmp_path):
    from PIL import Image

    img = np.zeros((2, 1, 3), dtype=np.uint8)
    img[0] = (255, 0, 0)  # top row red
    Image.fromarray(img).save(tmp_path / "t.png")
    path = _scene_file(tmp_path, "<group><models><model file='ball.3d'><texture file='t.png'/>"
                       "</model></models></group>")
    scene = load_scene(path)
    image = scene.textures.images[0]
    assert tuple(image[1, 0]) == (255, 0, 0, 255) and tuple(image[0, 0]) == (0, 0, 0, 255)


def test_broken_model_file_names_its_line(tmp_path):
    (tmp_path / "bad.3d").write_text("v 0 0 0\nv 1 0 0\nf 1 2 3\n")
    path = _scene_file(tmp_path, "<group><models><model file='bad.3d'/></models></group>", model=False)
    with pytest.raises(FormatError, match=r"bad\.3d:3: face refers to vertex 3"):
        load_scene(path)


# --------------------------------------------------------------------------- the CLI


def run(capsys, *argv):
    code = engine_main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_info_reports_the_scene(tmp_path, capsys):
    path = _scene_file(tmp_path, "<lights><light type='point' posX='1' posY='2' posZ='3'/></lights>"
                       "<group><transform><rotate time='4' x='0' y='1' z='0'/></transform>"
                       "<models><model file='ball.3d' name='b'/><model file='ball.3d'/></models>"
                       "</group><group><bogus/></group>")
    code, out, err = run(capsys, "info", path)
    assert code == 0
    assert "window: 64x64" in out and "camera: orbital at (0, 0, 10)" in out
    assert "lights: 1\n  point at (1, 2, 3)" in out
    assert "entities: 2 groups, 2 models, 1 lights" in out
    assert "meshes: 1 files, 48 distinct triangles, 96 triangles drawn" in out
    assert "animated groups: 1 (timed rotations 1" in out
    assert "warnings: 1" in out and "bogus" in out and "bogus" in err


def test_validate_exit_codes(tmp_path, capsys):
    good = _scene_file(tmp_path, "<group><models><model file='ball.3d'/></models></group>")
    code, out, _ = run(capsys, "validate", good)
    assert code == 0 and "valid (1 groups, 1 models, 0 warnings)" in out
    (tmp_path / "bad.xml").write_text("<world><group><transform><translate x='MERCURY'/>")
    code, _, err = run(capsys, "validate", str(tmp_path / "bad.xml"))
    assert code == 2 and err.count("\n") == 1 and "bad.xml:1:" in err and "Traceback" not in err
    code, _, err = run(capsys, "validate", str(tmp_path / "missing.xml"))
    assert code == 2 and "missing.xml" in err


def test_strict_turns_warnings_into_errors(tmp_path, capsys):
    path = _scene_file(tmp_path, "<group><bogus/><models><model file='ball.3d'/></models></group>")
    assert run(capsys, "validate", path)[0] == 0
    code, _, err = run(capsys, "validate", "--strict", path)
    assert code == 2 and "bogus" in err


def test_engine_help_lists_the_commands(capsys):
    assert engine_main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "info" in out and "validate" in out and "render" in out and "backends" in out
    assert run(capsys)[0] == 2


def test_strict_makes_build_time_warnings_errors_too(tmp_path, capsys):
    """--strict promises warnings as errors: a missing texture (found while building, not
    while reading the XML) is one too, with its position."""
    from engine.cli import main
    from engine.io import write_3d
    from generator.registry import default_registry

    write_3d(tmp_path / "s.3d", default_registry().get("sphere")(radius=1, slices=8, stacks=4))
    scene = tmp_path / "t.xml"
    scene.write_text("<world><window width='8' height='8'/><camera><position x='0' y='0' z='5'/>"
                     "<lookAt x='0' y='0' z='0'/></camera><group><models><model file='s.3d'>"
                     "<texture file='nope.png'/></model></models></group></world>")
    assert main(["validate", str(scene)]) == 0
    assert "nope.png" in capsys.readouterr().err
    assert main(["validate", "--strict", str(scene)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "t.xml:1:" in err[0] and "nope.png" in err[0] and "--strict" in err[0]


def test_lights_come_in_file_order(tmp_path):
    from engine.ecs import load_scene

    kinds = ["spot", "point", "directional", "point", "spot"]
    lights = "".join(f"<light type='{k}' posX='{i}' dirX='1'/>" for i, k in enumerate(kinds))
    (tmp_path / "s.xml").write_text(
        "<world><window width='8' height='8'/><camera><position x='0' y='0' z='5'/><lookAt "
        f"x='0' y='0' z='0'/></camera><lights>{lights}</lights></world>")
    scene = load_scene(tmp_path / "s.xml")
    assert [light.kind for light in scene.lights()] == kinds
    assert [light.position[0] for light in scene.lights() if light.kind != "directional"] == \
        [0, 1, 3, 4]


def test_loading_runs_no_garbage_collection_and_restores_the_collector(tmp_path):
    """Loading makes hundreds of thousands of objects that stay; the cyclic collector set off
    by those allocations walked them again and again (0.15 s of the solar system's first
    frame).  It is paused while a scene loads, left as it was found, and paused even when
    loading fails."""
    import gc

    from engine.core.memory import collector_paused

    folder = tmp_path
    write_3d(folder / "ball.3d", default_registry().get("sphere")(radius=1, slices=8, stacks=4))
    groups = "".join(f'<group><transform><translate x="{i}" y="0" z="0"/></transform>'
                     '<models><model file="ball.3d"/></models></group>' for i in range(3000))
    (folder / "many.xml").write_text(f"<world>{groups}</world>")
    scene_file, missing = folder / "many.xml", folder / "missing.xml"
    runs = []

    def count(phase, info):
        if phase == "start":
            runs.append(info["generation"])

    gc.collect()  # allocation counts from zero
    gc.callbacks.append(count)
    try:
        assert gc.isenabled()
        load_scene(scene_file)
        assert runs == [] and gc.isenabled()
        with pytest.raises(FormatError):
            load_scene(missing)
        assert gc.isenabled()
        gc.disable()
        with collector_paused():
            pass
        assert not gc.isenabled()  # a collector the caller had off stays off
        gc.enable()
        from engine.ecs.scene import _load_scene

        _load_scene(scene_file, None, False, None, True)  # the control: unpaused, it runs
        assert runs
    finally:
        gc.enable()
        gc.callbacks.remove(count)


def test_textures_are_decoded_and_mipmapped_beside_the_building(tmp_path, caplog):
    """AssetCache.prefetch_textures: the images and their mip levels are what loading them in
    line gives, a broken image is still the same warning and the fallback, and no thread of
    the prefetch outlives load_scene."""
    import threading

    from PIL import Image

    from engine.core import mipmaps
    from engine.io.assets import read_texture

    write_3d(tmp_path / "ball.3d", default_registry().get("sphere")(radius=1, slices=8, stacks=4))
    rng = np.random.default_rng(5)
    for k, size in enumerate(((64, 32), (33, 17), (5, 120))):
        Image.fromarray(rng.integers(0, 256, (*size[::-1], 3), np.uint8)).save(
            tmp_path / f"t{k}.png")
    (tmp_path / "broken.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 40)
    models = "".join(f"<model file='ball.3d'><texture file='{name}'/></model>"
                     for name in ("t0.png", "t1.png", "t2.png", "broken.png", "t0.png"))
    (tmp_path / "s.xml").write_text(f"<world><group><models>{models}</models></group></world>")
    with caplog.at_level(logging.WARNING, logger="engine.io"):
        scene = load_scene(tmp_path / "s.xml")
    assert not [t for t in threading.enumerate() if t.name.startswith("textures")]
    said = [r.getMessage() for r in caplog.records if "broken.png" in r.getMessage()]
    assert len(said) == 1 and "using the fallback texture" in said[0]
    images = scene.textures.images
    assert len(images) == 4  # three images and the fallback, each once
    for k in range(3):
        image = images[k]
        expected = read_texture(tmp_path / f"t{k}.png")
        assert np.array_equal(image, expected) and not image.flags.writeable
        ahead = mipmaps.mip_levels(image)  # made on the prefetch thread
        fresh = mipmaps._make_levels(expected)
        assert mipmaps._KNOWN[id(image)][0]() is image
        assert len(ahead) == len(fresh) and all(np.array_equal(a, b)
                                                for a, b in zip(ahead, fresh))
    checked = load_scene(tmp_path / "s.xml", mipmaps=False)  # not drawn: no levels made
    assert all(id(image) not in mipmaps._KNOWN for image in checked.textures.images)
