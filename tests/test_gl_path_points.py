"""The gl backend's path points as textures (gl/paths.py: a texel per vertex, POINTS_WIDTH to a
row): any row width draws the same pixels, and a level too big for this GL's textures is one
clear error."""

from __future__ import annotations

import numpy as np
import pytest

from engine.backends.gl import paths as gl_paths
from engine.core.errors import BackendError
from engine.core.frame import RenderOptions
from engine.ecs import load_scene
from engine.ecs.frame import build_frame
from engine.render.offscreen import backend_for
from tests.test_path_geometry import orbits  # noqa: F401 - the fixture

W, H = 320, 240


def _picture(scene_path, gl) -> np.ndarray:
    scene = load_scene(scene_path)
    scene.aspect = W / H
    scene.update(1.5)
    target = backend_for(scene, gl, W, H)
    target.draw(build_frame(scene, W, H, RenderOptions(axes=False)))
    return target.read_color()


@pytest.mark.parametrize("width", [1, 7, 64])
def test_any_row_width_draws_the_same_pixels(orbits, gl, monkeypatch, width):  # noqa: F811
    reference = _picture(orbits, gl)
    assert (reference > 200).all(axis=2).sum() > 500  # the paths are there
    monkeypatch.setattr(gl_paths, "POINTS_WIDTH", width)
    assert (_picture(orbits, gl) == reference).all()


def test_a_level_past_the_largest_texture_is_one_clear_error(orbits, gl,  # noqa: F811
                                                           monkeypatch):
    monkeypatch.setattr(gl_paths, "POINTS_WIDTH", 1)  # a row per vertex: hundreds of rows
    scene = load_scene(orbits)
    scene.aspect = W / H
    target = backend_for(scene, gl, W, H)
    target.ctx.info  # made once, then kept
    monkeypatch.setitem(target.ctx._info, "GL_MAX_TEXTURE_SIZE", 64)
    with pytest.raises(BackendError, match="more than this OpenGL's largest texture holds"):
        target.draw(build_frame(scene, W, H, RenderOptions(axes=False)))
