"""``generator solarSystem``: deterministic, complete, loadable, culling-friendly, safe."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from engine.core.frame import RenderOptions
from engine.core.steps import CurveTranslate, TimedRotate
from engine.ecs.scene import load_scene
from engine.io.scene_write import scene_text
from engine.io.scene_xml import read_scene
from engine.render.offscreen import render
from generator.cli import main
from generator.solar import SolarOptions, build_scene, solar_command
from generator.solar import command as solar
from generator.solar.bodies import MOONS, PLANETS, YEAR_S, other_models
from generator.solar.layout import kepler_points

from .scenecheck import count_models, iter_models, plain

SMALL = 200
MODEL_FILES = {"sphere.3d", "asteroid.3d", "ring.3d", "comet.3d", "tail.3d"}


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """One generated folder with a small belt, shared by the read-only tests."""
    folder = tmp_path_factory.mktemp("solar") / "small"
    solar_command([str(folder), "--asteroids", str(SMALL)])
    return folder


def _files(folder) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _planet_orbit(desc, name):
    """The orbit step of the group whose subtree holds the model ``name``."""
    def holds(group):
        return any(m.name == name for m in group.models) or any(holds(c) for c in group.children)
    group = next(g for g in desc.groups if holds(g))
    return group.steps[0]


def test_same_seed_same_bytes_and_other_files_are_kept(small, tmp_path):
    again = tmp_path / "again"
    again.mkdir()
    (again / "notes.txt").write_text("mine")
    solar_command([str(again), "--asteroids", str(SMALL)])
    files = _files(again)
    assert files.pop("notes.txt") == b"mine"
    assert files == _files(small)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]   # no temporary left


def test_seed_and_scales_change_the_scene_but_not_its_shape(tmp_path):
    def text(**kw):
        scene, _ = build_scene(tmp_path / "s.xml", SolarOptions(asteroids=50, **kw))
        return scene_text(scene.build())
    base = text()
    assert text() == base and text(seed=11) != base
    frozen = build_scene(tmp_path / "s.xml", SolarOptions(asteroids=50, time=0))[0].build()
    steps = [s for g in _walk(frozen.groups) for s in g.steps]
    assert not any(isinstance(s, (TimedRotate, CurveTranslate)) for s in steps)
    slow = build_scene(tmp_path / "s.xml", SolarOptions(asteroids=50, time=2))[0].build()
    normal = build_scene(tmp_path / "s.xml", SolarOptions(asteroids=50))[0].build()
    assert _planet_orbit(slow, "Earth").period == 2 * _planet_orbit(normal, "Earth").period


def _walk(groups):
    for g in groups:
        yield g
        yield from _walk(g.children)


def test_the_file_is_the_builders_description(small):
    built, _ = build_scene(small / "scene.xml", SolarOptions(asteroids=SMALL))
    assert plain(read_scene(small / "scene.xml")) == plain(built.build())


def test_every_body_is_named_and_counted(small):
    desc = read_scene(small / "scene.xml", strict=True)
    names = [m.name for m in iter_models(desc)]
    assert all(names) and len(names) == len(set(names))
    assert count_models(desc) == SMALL + other_models()
    expected = {"Sun", "Saturn's rings", "Comet", "Comet tail", *(p.name for p in PLANETS),
                *(m.name for m in MOONS)}
    assert expected <= set(names)
    assert {"Moon", "Phobos", "Deimos", "Io", "Europa", "Ganymede", "Titan"} <= set(names)
    belt = [n for n in names if n.startswith(("Asteroid ", "KBO "))]
    assert len(belt) == SMALL
    assert {m.file.path for m in iter_models(desc)} == MODEL_FILES
    textures = {m.texture.path for m in iter_models(desc) if m.texture is not None}
    assert textures <= {p.name for p in small.iterdir()}
    with Image.open(small / "earth.png") as earth:
        assert earth.size == solar.PLANET_SIZE and earth.mode == "RGB"


def test_real_relative_periods_and_an_emissive_sun(small):
    desc = read_scene(small / "scene.xml")
    earth = _planet_orbit(desc, "Earth")
    assert isinstance(earth, CurveTranslate) and earth.period == YEAR_S and not earth.align
    for planet in PLANETS:
        assert _planet_orbit(desc, planet.name).period == pytest.approx(planet.years * YEAR_S, 1e-6)
    sun = next(m for m in iter_models(desc) if m.name == "Sun")
    assert sun.material.emissive == (1.0, 1.0, 1.0)
    assert [(light.kind, tuple(light.position)) for light in desc.lights] == [
        ("point", (0.0, 0.0, 0.0))]
    comet = _planet_orbit(desc, "Comet")
    assert comet.outward and len(comet.points) >= 64  # the tail away from the Sun


def test_belts_are_sector_groups_under_turning_bands(small):
    desc = read_scene(small / "scene.xml")
    belts = [g for g in desc.groups if any(m.name.startswith(("Asteroid", "KBO"))
                                           for s in _walk([g]) for m in s.models)]
    assert len(belts) == 2
    sectors = 0
    for belt in belts:
        assert not belt.steps and not belt.models
        for band in belt.children:
            assert [type(s) for s in band.steps] == [TimedRotate]
            for sector in band.children:
                sectors += 1
                assert not sector.steps and not sector.models
                for body in sector.children:    # static: only the band turns
                    assert len(body.models) == 1 and not any(isinstance(s, (TimedRotate,
                                                             CurveTranslate)) for s in body.steps)
    assert sectors > 20


def test_loader_reads_it_back_and_it_moves_and_culls(small):
    scene = load_scene(small / "scene.xml")
    assert scene.total_models == SMALL + other_models()
    rows = [i for i in range(scene.total_models)
            if scene.name_of.get(int(scene.arrays.model_entity[i])) == "Earth"]
    scene.update(0.0)
    before = scene.model_world(np.array(rows))[0][:3, 3].copy()
    scene.update(YEAR_S / 4)
    after = scene.model_world(np.array(rows))[0][:3, 3]
    assert np.linalg.norm(after - before) > 500      # a quarter orbit of radius ~550
    assert 0 < scene.drawn_models < scene.total_models


def test_soft_render_shows_a_bright_sun(small):
    scene = load_scene(small / "scene.xml")
    image = render(scene, 0.0, (96, 72), RenderOptions(axes=False, curves=False)).astype(int)
    r, b = image[..., 0], image[..., 2]
    sun = (r > 180) & (r > b + 60)
    assert 10 < sun.sum() < image.shape[0] * image.shape[1] // 4


def test_kepler_points_are_an_ellipse_with_the_sun_at_a_focus():
    a, e = 100.0, 0.6
    pts = kepler_points(a, e, 64, 0.0, inclination_deg=20.0, node=1.0, periapsis=2.0)
    r = np.linalg.norm(pts, axis=1)
    assert r.min() == pytest.approx(a * (1 - e)) and r.max() == pytest.approx(a * (1 + e))
    other_focus = -2 * a * e * pts[0] / r[0]            # pts[0] is the perihelion
    assert np.allclose(r + np.linalg.norm(pts - other_focus, axis=1), 2 * a)
    # Equal times, equal areas (Kepler's second law): the triangles with the focus agree to the
    # chord's error, small at 64 points.
    areas = 0.5 * np.linalg.norm(np.cross(pts, np.roll(pts, -1, axis=0)), axis=1)
    assert areas.std() / areas.mean() < 0.01


def test_default_size_has_the_originals_4016_models(tmp_path, capsys):
    folder = tmp_path / "solar"
    assert main(["solarSystem", "1", "1", "1", "1", str(folder)]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"wrote {folder}: 4016 models") and out.count("\n") == 1
    assert count_models(read_scene(folder / "scene.xml")) == 4016


def test_help_and_list_mention_it(capsys):
    assert main(["--help"]) == 0
    assert "generator solarSystem [SUN ROCKY GAS TIME] DIR" in capsys.readouterr().out
    assert main(["list"]) == 0 and "\nsolarSystem\n" in capsys.readouterr().out
    assert main(["solarSystem", "--help"]) == 0 and "--asteroids N" in capsys.readouterr().out


@pytest.mark.parametrize("args, message", [
    ([], "solarSystem takes DIR or SUN ROCKY GAS TIME DIR, got 0 arguments"),
    (["1", "2", "{out}"], "got 3 arguments"),
    (["x", "1", "1", "1", "{out}"], "solarSystem: sun must be a number, got 'x'"),
    (["0", "1", "1", "1", "{out}"], "solarSystem: sun must be > 0, got 0"),
    (["1", "1", "nan", "1", "{out}"], "gas must be a finite number"),
    (["1", "1", "1", "-1", "{out}"], "time must be >= 0, got -1"),
    (["1", "1e300", "1", "1", "{out}"], "rocky must be at most 1000, got 1e300"),
    (["{out}", "--seed", "abc"], "--seed takes an integer from 0 to"),
    (["{out}", "--seed"], "--seed needs a value"),
    (["{out}", "--asteroids=-5"], "--asteroids takes an integer from 0 to 200000, got '-5'"),
    (["{out}", "--belt", "5"], "unknown option '--belt'"),
    (["{tmp}/missing/out"], "folder {tmp}/missing does not exist"),
    (["{tmp}/file"], "it is a file, not a folder"),
])
def test_bad_arguments_exit_2_with_one_line(tmp_path, capsys, args, message):
    (tmp_path / "file").write_text("x")
    before = sorted(tmp_path.iterdir())
    fill = {"out": str(tmp_path / "out"), "tmp": str(tmp_path)}
    code = main(["solarSystem", *(a.format(**fill) for a in args)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and message.format(**fill) in err
    assert sorted(tmp_path.iterdir()) == before


def test_an_interrupted_run_leaves_nothing(tmp_path, monkeypatch):
    def stop(*_):
        raise KeyboardInterrupt
    monkeypatch.setattr(solar, "_textures", stop)
    with pytest.raises(KeyboardInterrupt):
        solar_command([str(tmp_path / "out")])
    assert list(tmp_path.iterdir()) == []
