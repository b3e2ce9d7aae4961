"""The solar system opens on the README's view: its own camera and start time, no axes, all
eight planets in the picture, and the comet's tail pointing away from the Sun at every time."""

from __future__ import annotations

import numpy as np
import pytest

from engine.ecs.scene import load_scene
from engine.render.offscreen import render_frame
from generator.solar import SolarOptions, build_scene, solar_command
from generator.solar.bodies import PLANETS
from generator.solar.view import OPENING_TIME, WINDOW


def _generate(tmp_path, *args):
    folder = tmp_path / "solar"
    tmp_path.mkdir(parents=True, exist_ok=True)
    solar_command([*args, str(folder), "--asteroids", "200"])
    return load_scene(folder / "scene.xml")


@pytest.fixture(scope="module")
def quickstart(tmp_path_factory):
    """The Quickstart's scene (``generator solarSystem 1 6 5 1``), with a small belt."""
    return _generate(tmp_path_factory.mktemp("quickstart"), "1", "6", "5", "1")


def _rows_of(scene, name):
    return np.array([i for i in range(scene.total_models)
                     if scene.name_of.get(int(scene.arrays.model_entity[i])) == name])


@pytest.mark.parametrize("args", [None, ("1", "1", "1", "1", "--seed", "3"),
                                  ("1", "6", "5", "2.5", "--seed", "77")])
def test_the_opening_view_shows_all_eight_planets_whole(tmp_path, quickstart, args):
    """The Quickstart's scene, the original's sizes with another seed, another clock."""
    scene = quickstart if args is None else _generate(tmp_path, *args)
    assert scene.window == WINDOW and scene.desc.axes is False
    ids = render_frame(scene, scene.desc.start_time).read_ids()
    border = np.zeros(ids.shape, bool)
    border[[0, -1], :], border[:, [0, -1]] = True, True
    entity_of = {name: entity for entity, name in scene.name_of.items()}
    for planet in PLANETS:
        seen = ids == entity_of[planet.name]
        assert seen.sum() >= 2, f"{planet.name} is not in the picture ({args})"
        assert not (seen & border).any(), f"{planet.name} is cut by the edge ({args})"


def test_it_opens_at_the_readme_time_scaled_with_the_clock(quickstart, tmp_path):
    assert quickstart.desc.start_time == OPENING_TIME
    for scale, start in ((2.0, 2 * OPENING_TIME), (0.0, 0.0)):
        desc = build_scene(tmp_path / "scene.xml", SolarOptions(time=scale, asteroids=10))[0].desc
        assert desc.start_time == start and desc.axes is False


@pytest.mark.parametrize("frozen", [False, True])
def test_the_comet_tail_points_away_from_the_sun_at_every_time(tmp_path, quickstart, frozen):
    scene = _generate(tmp_path, "1", "1", "1", "0") if frozen else quickstart
    nucleus, tail = _rows_of(scene, "Comet"), _rows_of(scene, "Comet tail")
    for t in np.linspace(0.0, 400.0, 17):
        scene.update(float(t))
        head = scene.model_world(nucleus)[0][:3, 3]
        world = scene.model_world(tail)[0]
        apex = (world @ [0.0, 1.0, 0.0, 1.0])[:3]  # the cone's apex, on the nucleus
        end = world[:3, 3]                          # the middle of its wide end
        assert np.linalg.norm(apex - head) < 1e-6 * np.linalg.norm(head)
        away = (end - head) / np.linalg.norm(end - head)
        assert away @ (head / np.linalg.norm(head)) > 0.9999, f"t = {t}"
