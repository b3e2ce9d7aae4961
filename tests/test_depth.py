"""The depth strategy (engine.core.depth): reversed Z into float32, in both backends.

With near = 1e-3 and far = 1e7, GL's standard depth cannot tell apart two surfaces 1000 units
away unless they are ~30 units apart; reversed Z orders surfaces 1e-4 of their distance apart
at every distance from 1 to 1e6.  gl tests fail (not skip) in CI without a context.
"""

from __future__ import annotations


import numpy as np
import pytest

from engine.core.camera import perspective
from engine.core.depth import CLEAR_DEPTH, depth_projection
from engine.core.frame import RenderOptions
from engine.ecs import load_scene
from engine.io import write_3d
from engine.render.offscreen import render_frame
from generator.registry import default_registry
from tests.glcheck import gl_usable

DISTANCES = (1.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6)
GAP = 1e-4  # of the distance


def _backends():
    return ["soft", "gl"] if gl_usable() else ["soft"]


def _group(y: float, size: float, rgb) -> str:
    r, g, b = (int(255 * c) for c in rgb)
    return (f"<group><transform><translate x='0' y='{y!r}' z='0'/><scale x='{size!r}' y='1' "
            f"z='{size!r}'/></transform><models><model file='p.3d'><color><diffuse R='0' G='0' "
            f"B='0'/><ambient R='0' G='0' B='0'/><emissive R='{r}' G='{g}' B='{b}'/></color>"
            "</model></models></group>")


@pytest.fixture
def stacked(tmp_path):
    """Scenes looking straight down at a small red square just above a big green one, at
    distance d (near 1e-3, far 1e7), with the red drawn first or last."""
    write_3d(tmp_path / "p.3d", default_registry().get("plane")(length=2, divisions=1))

    def make(d: float, red_first: bool):
        red, green = _group(-d, 0.2 * d, (1, 0, 0)), _group(-d * (1 + GAP), 1.0 * d, (0, 1, 0))
        body = red + green if red_first else green + red
        path = tmp_path / f"s_{d:g}_{int(red_first)}.xml"
        path.write_text(
            "<world><window width='32' height='32'/><camera><position x='0' y='0' z='0'/>"
            "<lookAt x='0' y='-1' z='0'/><up x='0' y='0' z='-1'/><projection fov='60' "
            f"near='0.001' far='10000000'/></camera><lights><light type='point' posX='0' "
            f"posY='0' posZ='0'/></lights>{body}</world>")
        return load_scene(path)
    return make


@pytest.mark.parametrize("backend", _backends())
def test_near_1e_3_far_1e7_keeps_surfaces_1e_4_apart_ordered(stacked, backend):
    options = RenderOptions(axes=False, curves=False)
    for d in DISTANCES:
        for red_first in (True, False):
            target = render_frame(stacked(d, red_first), 0.0, (32, 32), options, backend)
            image, depth = target.read_color(), target.read_depth()
            assert tuple(image[16, 16]) == (255, 0, 0), (d, red_first)   # the nearer one
            assert tuple(image[16, 1]) == (0, 255, 0), (d, red_first)    # the far one around it
            assert depth[16, 16] > depth[16, 1] > CLEAR_DEPTH, d          # nearer is larger
            assert depth[0, 0] == CLEAR_DEPTH or tuple(image[0, 0]) == (0, 255, 0)


@pytest.mark.parametrize("backend", _backends())
def test_depth_buffer_means_the_same_in_both_backends(stacked, backend):
    """1 at the near plane, about near / distance far away, 0 where nothing is drawn."""
    scene = stacked(1e3, True)
    target = render_frame(scene, 0.0, (32, 32), RenderOptions(axes=False), backend)
    depth = target.read_depth()
    near, far, d = 1e-3, 1e7, 1e3
    assert depth.dtype == np.float32
    assert depth[16, 16] == pytest.approx(near * (far - d) / (d * (far - near)), rel=1e-5)


def test_depth_projection_maps_near_to_1_and_far_to_0():
    p = depth_projection(perspective(60.0, 1.0, 1e-3, 1e7))
    for z, expected in ((-1e-3, 1.0), (-1e7, 0.0), (-1.0, 1e-3 * (1e7 - 1) / (1e7 - 1e-3))):
        clip = p @ np.array([0.0, 0.0, z, 1.0])
        assert clip[2] / clip[3] == pytest.approx(expected, rel=1e-9, abs=1e-15)


def test_gl_without_clip_control_falls_back_to_standard_depth(stacked, monkeypatch):
    """Drivers without glClipControl (macOS's OpenGL 4.1) get GL's standard depth: still
    correct at short range, and read back in the same reversed convention."""
    if "gl" not in _backends():
        pytest.skip("no OpenGL context here")
    from engine.backends.gl import depth as gl_depth

    monkeypatch.setattr(gl_depth, "convention", lambda ctx: gl_depth.Standard())
    target = render_frame(stacked(1.0, False), 0.0, (32, 32), RenderOptions(axes=False), "gl")
    assert target.depth_mode.__class__ is gl_depth.Standard
    image, depth = target.read_color(), target.read_depth()
    assert tuple(image[16, 16]) == (255, 0, 0)
    assert depth[16, 16] > depth[16, 1] > 0.0
    assert depth[16, 16] == pytest.approx(1e-3 * (1e7 - 1) / (1e7 - 1e-3), rel=1e-3)
