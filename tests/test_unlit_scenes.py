"""Textured or coloured scenes without lights are not phase-1 wireframes: ``--polygon auto``
fills them, and each filled model shows its texture times its own colour (if the scene gave one)
at full brightness, as OpenGL does with lighting off -- in both backends.  Scenes with neither
(the teacher's phases 1-3) stay white wireframes."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from engine.core.frame import RenderOptions
from engine.ecs import load_scene
from engine.io import write_3d
from engine.render import metrics
from engine.render.offscreen import render
from generator.registry import default_registry
from tests.glcheck import gl_usable

HEAD = ("<world><window width='48' height='48'/><camera><position x='0' y='3' z='0.001'/>"
        "<lookAt x='0' y='0' z='0'/></camera>")
BACKENDS = ["soft"] + (["gl"] if gl_usable() else [])


@pytest.fixture
def folder(tmp_path):
    write_3d(tmp_path / "plane.3d", default_registry().get("plane")(length=2.0, divisions=2))
    image = np.zeros((8, 8, 3), np.uint8)
    image[:, :4], image[:, 4:] = (200, 120, 40), (40, 160, 220)  # left orange, right blue
    Image.fromarray(image).save(tmp_path / "two.png")
    Image.fromarray(np.full((4, 4, 3), 255, np.uint8)).save(tmp_path / "white.png")
    return tmp_path


def _render(folder, models: str, backend: str, lights: str = "", polygon: str = "auto"):
    (folder / "s.xml").write_text(f"{HEAD}{lights}<group><models>{models}</models></group>"
                                  "</world>")
    return render(load_scene(folder / "s.xml"), 0.0, options=RenderOptions(polygon=polygon,
                  axes=False), backend=backend).astype(int)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_textured_model_without_lights_shows_its_texture_at_full_brightness(folder, backend):
    image = _render(folder, "<model file='plane.3d'><texture file='two.png'/></model>", backend)
    # seen from above, +X to the right: the left half orange, the right half blue, as painted
    assert np.abs(image[24, 15] - (200, 120, 40)).max() <= 2
    assert np.abs(image[24, 33] - (40, 160, 220)).max() <= 2


@pytest.mark.parametrize("backend", BACKENDS)
def test_its_own_colour_tints_the_texture_and_colours_an_untextured_model(folder, backend):
    tinted = _render(folder, "<model file='plane.3d'><texture file='white.png'/><color>"
                             "<diffuse R='255' G='128' B='0'/></color></model>", backend)
    assert np.abs(tinted[24, 24] - (255, 128, 0)).max() <= 2
    for written in ("<model file='plane.3d'><color r='30' g='200' b='90'/></model>",
                    "<model file='plane.3d' color='#1ec85a'/>",
                    "<model file='plane.3d'/><color r='30' g='200' b='90'/>"):
        plain = _render(folder, written, backend)
        assert np.abs(plain[24, 24] - (30, 200, 90)).max() <= 2, written


@pytest.mark.parametrize("backend", BACKENDS)
def test_with_lights_the_same_model_is_lit_and_without_anything_it_is_a_wireframe(folder,
                                                                                   backend):
    light = "<lights><light type='directional' dirX='0' dirY='1' dirZ='0'/></lights>"
    lit = _render(folder, "<model file='plane.3d'><texture file='white.png'/></model>", backend,
                  light)
    assert np.abs(lit[24, 24] - (250, 250, 250)).max() <= 2  # diffuse 200 + ambient 50
    bare = _render(folder, "<model file='plane.3d'/>", backend)
    lines = (bare.min(axis=2) > 200).mean()
    assert 0.01 < lines < 0.5 and (bare.max(axis=2) == 0).mean() > 0.4  # white lines on black


def test_gl_and_soft_agree_on_an_unlit_textured_scene(folder):
    if len(BACKENDS) < 2:
        pytest.skip("no gl context")
    models = ("<model file='plane.3d'><texture file='two.png'/><color><diffuse R='255' G='200' "
              "B='255'/></color></model>")
    soft, gl = (_render(folder, models, b) for b in ("soft", "gl"))
    assert metrics.mae(soft.astype(np.uint8), gl.astype(np.uint8)) <= 1.0
