"""Huge finite numbers (1e308 is valid XML): no raw numpy RuntimeWarning, directions normalised
without overflow, a camera that cannot make an image is one warning and a framed picture, and
soft and gl agree wherever both draw."""

from __future__ import annotations

import logging
import warnings

import numpy as np
import pytest

from engine.core.normals import directions
from engine.ecs import load_scene
from engine.render import metrics
from engine.render.offscreen import render
from generator.cli import main as generator_main
from tests.glcheck import gl_usable

LIGHT = "<light type='point' posX='1' posY='2' posZ='3'/>"
CAMERA = "<position x='0' y='2' z='4'/><lookAt x='0' y='0' z='0'/>"


def scene_file(folder, camera=CAMERA, light=LIGHT, material="", name="s.xml"):
    if not (folder / "box.3d").exists():
        assert generator_main(["box", "1", "1", str(folder / "box.3d")]) == 0
    cam = f"<camera>{camera}</camera>" if camera is not None else ""
    (folder / name).write_text(f"<world><window width='64' height='64'/>{cam}<lights>{light}"
                               f"</lights><group><models><model file='box.3d'>{material}</model>"
                               "</models></group></world>")
    return folder / name


def draw(path, backends=("soft", "gl")):
    """{backend: image}, with every RuntimeWarning an error."""
    out = {}
    for backend in backends:
        if backend == "gl" and not gl_usable():
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            scene = load_scene(path)
            try:
                out[backend] = render(scene, 0.0, backend=backend)
            finally:
                scene.close()
    return out


def test_directions_of_any_finite_length():
    unit, valid = directions([[1e200, 1e200, 0], [1e-300, 0, 0], [0, 0, 0], [np.inf, 0, 0],
                              [-1e308, 1e308, 1e308]])
    assert valid.tolist() == [True, True, False, False, True]
    assert np.allclose(unit[0], [2**-0.5, 2**-0.5, 0]) and np.allclose(unit[1], [1, 0, 0])
    assert np.allclose(unit[4], np.array([-1, 1, 1]) / 3**0.5)
    assert (unit[2:4] == 0).all()


def test_a_1e200_direction_lights_as_its_unit_direction(tmp_path):
    huge = draw(scene_file(tmp_path, light="<light type='directional' dirX='1e200' "
                           "dirY='1e200' dirZ='0'/>", name="huge.xml"))
    unit = draw(scene_file(tmp_path, light="<light type='directional' dirX='1' dirY='1' "
                           "dirZ='0'/>", name="unit.xml"))
    for backend, image in huge.items():
        assert image.max() > 100  # lit, not dark
        assert np.array_equal(image, unit[backend])


def test_1e308_colours_shininess_and_light_positions_draw_alike(tmp_path):
    images = draw(scene_file(
        tmp_path, light="<light type='point' posX='1e308' posY='1e308' posZ='3'/>",
        material="<color><diffuse R='1e308' G='0' B='0'/><specular R='1e308' G='1e308' "
                 "B='1e308'/><shininess value='1e308'/></color>"))
    assert images["soft"].max() == 255
    if "gl" in images:
        assert metrics.mae(images["soft"], images["gl"]) <= 1.0


@pytest.mark.parametrize("camera, why", [
    ("<position x='1e308' y='2' z='4'/><lookAt x='0' y='0' z='0'/>", "overflows float64"),
    (CAMERA + "<projection fov='60' near='1e-300' far='1e308'/>", "float32 depth"),
])
def test_a_camera_that_cannot_make_an_image_is_one_warning_and_a_framed_picture(
        tmp_path, caplog, camera, why):
    with caplog.at_level(logging.WARNING):
        images = draw(scene_file(tmp_path, camera=camera))
    said = [r.getMessage() for r in caplog.records if "cannot make an image" in r.getMessage()]
    assert len(set(said)) == 1 and why in said[0] and "framing the scene instead" in said[0]
    framed = draw(scene_file(tmp_path, camera=None, name="framed.xml"))
    for backend, image in images.items():
        assert image.max() > 100 and np.array_equal(image, framed[backend])
    if "gl" in images:
        assert metrics.mae(images["soft"], images["gl"]) <= 1.0


def test_a_field_of_view_too_narrow_for_its_tangent_is_the_framing_camera(tmp_path, caplog):
    """Found by the long fuzz run: fov='5e-324' made 1 / tan(0) a ZeroDivisionError."""
    with caplog.at_level(logging.WARNING):
        images = draw(scene_file(tmp_path, camera=CAMERA + "<projection fov='5e-324' near='1' "
                                 "far='50'/>"))
    assert any("a field of view of 4.94066e-324 degrees is too narrow" in r.getMessage()
               for r in caplog.records)
    assert images["soft"].max() > 100


def test_a_transform_that_overflows_is_one_warning_and_not_drawn(tmp_path, caplog):
    """Found by the long fuzz run: scales of 1e308 in a row printed numpy's overflow warnings
    from the transform and bounds kernels, every frame."""
    assert generator_main(["box", "1", "1", str(tmp_path / "box.3d")]) == 0
    rest = ("<group><models><model file='box.3d'/></models></group></world>")
    head = (f"<world><window width='64' height='64'/><camera>{CAMERA}</camera><lights>{LIGHT}"
            "</lights>")
    (tmp_path / "huge.xml").write_text(
        head + "<group><transform><scale x='1e308' y='1e308' z='1e308'/></transform><group>"
        "<transform><scale x='1e308' y='1' z='1'/></transform><models><model file='box.3d'/>"
        "</models></group></group>" + rest)
    (tmp_path / "plain.xml").write_text(head + rest)
    with caplog.at_level(logging.WARNING):
        images = draw(tmp_path / "huge.xml")
    said = {r.getMessage() for r in caplog.records if "overflows float64" in r.getMessage()}
    assert len(said) == 1 and "huge.xml:1:" in said.pop()
    for backend, image in draw(tmp_path / "plain.xml").items():
        assert np.array_equal(images[backend], image)
