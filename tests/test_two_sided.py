"""Two-sided surfaces (the Möbius strip, the Klein bottle, the ring) look the same with culling
on and off, in both backends: each side shows its own lit layer.  With culling off both layers
used to be drawn at one depth: stripes on gl (z-fighting), dark on soft (the back layer won)."""

from __future__ import annotations

import numpy as np
import pytest

from engine.core.frame import RenderOptions
from engine.core.mesh import is_two_sided
from engine.ecs import load_scene
from engine.io import write_3d
from engine.render import metrics
from engine.render.offscreen import render
from generator.registry import default_registry
from tests.glcheck import gl_usable

SHAPES = {"mobiusStrip": dict(radius=1, width=0.6, twists=1, slices=48, stacks=4),
          "kleinBottle": dict(radius=0.5, slices=32, stacks=32),
          "ring": dict(inner_radius=0.5, outer_radius=1, slices=32)}


def test_the_two_sided_primitives_are_detected_and_the_closed_ones_are_not():
    registry = default_registry()
    for name, kwargs in SHAPES.items():
        assert is_two_sided(registry.get(name)(**kwargs)), name
    for name, kwargs in {"sphere": dict(radius=1, slices=12, stacks=6),
                         "plane": dict(length=1, divisions=2),
                         "torus": dict(major_radius=1, minor_radius=0.3, slices=12, sides=8),
                         "box": dict(length=1, divisions=1)}.items():
        assert not is_two_sided(registry.get(name)(**kwargs)), name


@pytest.mark.parametrize("name", SHAPES)
def test_each_side_shows_its_own_layer_with_culling_on_or_off(tmp_path, name):
    write_3d(tmp_path / "shape.3d", default_registry().get(name)(**SHAPES[name]))
    (tmp_path / "s.xml").write_text(
        "<world><window width='96' height='96'/><camera><position x='1.5' y='2.5' z='3'/>"
        "<lookAt x='0' y='0' z='0'/></camera><lights><light type='point' posX='2' posY='4' "
        "posZ='3'/></lights><group><models><model file='shape.3d'><color><diffuse R='200' "
        "G='120' B='60'/></color></model></models></group></world>")
    scene = load_scene(tmp_path / "s.xml")
    images = {}
    for backend in ("soft", "gl") if gl_usable() else ("soft",):
        for cull in (True, False):
            images[backend, cull] = render(scene, 0.0, options=RenderOptions(cull_back=cull,
                                                                             axes=False),
                                           backend=backend)
    scene.close()
    lit = images["soft", True]
    assert (lit.max(axis=2) > 60).sum() > 500  # the shape is there, lit
    for (backend, cull), image in images.items():
        assert metrics.mae(image, images[backend, True]) <= 0.05, (backend, cull)
        assert metrics.mae(image, lit) <= 1.0, (backend, cull)


def test_position_ids_are_equal_exactly_for_equal_positions():
    from engine.core.mesh import position_ids

    rng = np.random.default_rng(3)
    p = rng.integers(-3, 4, (5000, 3)).astype(float)  # a small lattice: many repeats
    ids = position_ids(p)
    same = np.unique(p, axis=0, return_inverse=True)[1].reshape(-1)
    # the same partition of the rows as the exact row-wise unique
    assert len(np.unique(ids)) == len(np.unique(same))
    assert np.array_equal(np.unique(np.stack([ids, same], 1), axis=0)[:, 0],
                          np.unique(ids))
    assert position_ids(np.array([[0.0, -0.0, 1.0], [-0.0, 0.0, 1.0]]))[0] == \
        position_ids(np.array([[0.0, -0.0, 1.0], [-0.0, 0.0, 1.0]]))[1]
    huge = np.array([[1e308, 1e308, 1e308], [1e308, 1e308, 1e308], [1.0, 2.0, 3.0]])
    ids = position_ids(huge)  # the key overflows: the exact path decides
    assert ids[0] == ids[1] != ids[2]


def test_a_mesh_with_some_twins_but_not_all_is_not_two_sided():
    from engine.core.mesh import MeshData, is_two_sided

    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=float)
    both = np.array([[0, 1, 2], [0, 2, 1], [1, 3, 2], [1, 2, 3]])
    assert is_two_sided(MeshData(p, both))
    assert not is_two_sided(MeshData(p, np.array([[0, 1, 2], [0, 2, 1], [1, 3, 2], [3, 2, 1]])))
