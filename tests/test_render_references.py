"""The soft backend against the teacher's reference screenshots and the original engine's renders.

The teacher scenes are rebuilt with models from our own generator (engine.render.reference), as
the scene comments say they were made; the original engine's renders are compared with the
scenes as shipped (the original drew its own model files).  Skips without ../shared.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from engine.ecs import load_scene
from engine.render import metrics
from engine.render.offscreen import render
from engine.render.reference import TEACHER_LOOK, regenerate_scene, screenshot_of

# scene -> (MAE bound, chamfer bound or None); the targets
TEACHER_BOUNDS = {
    **{f"test_1_{i}": (3.0, 1.0) for i in range(1, 6)},
    **{f"test_2_{i}": (3.0, 1.0) for i in range(1, 5)},
    "test_3_2": (3.0, 1.0),
    "test_4_1": (1.0, None), "test_4_2": (1.0, None), "test_4_3": (1.0, None),
    "test_4_4": (1.5, None), "test_4_5": (2.5, None),
    "test_4_6": (9.0, None),
}
#: The teacher's fixed-function look (reference.TEACHER_LOOK) gets bounds of its own just above
#: what it reaches (soft / gl: 4_3 0.45 / 0.50, 4_4 0.31 / 0.41, 4_5 0.31 / 0.41, 4_6 with the
#: generator's own models 7.97 / 7.99), each below what the default look reaches there, so the
#: test fails if either half of the look stops working; 4_1 and 4_2 (flat faces, a directional
#: light) are the same in both looks.
TEACHER_LOOK_BOUNDS = {"test_4_1": 0.1, "test_4_2": 0.1, "test_4_3": 0.6, "test_4_4": 0.5,
                       "test_4_5": 0.5, "test_4_6": 8.5}
#: Per-pixel Phong with trilinear mipmaps (the defaults) on 4_6: the teacher's aliased grass
#: and teapot cannot be matched by filtered textures (docs/REFERENCES.md); this guards 11.3.
DEFAULT_LOOK_4_6 = 12.0


def _paths(shared, name):
    phase = name.split("_")[1]
    xml = shared / "seed-tests" / "scenes" / f"test_files_phase_{phase}" / f"{name}.xml"
    return (xml, *screenshot_of(xml))


@pytest.fixture(scope="module")
def scratch(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("teacher")


def _backends():
    from engine.backends import backend_class

    return ["soft"] + (["gl"] if backend_class("gl").availability()[0] else [])


def _cases():
    """(scene, look): every scene with the default look, phase 4 with the teacher's too."""
    return [(name, look) for name in sorted(TEACHER_BOUNDS)
            for look in (("default", "teacher") if name.startswith("test_4") else ("default",))]


@pytest.mark.parametrize("backend", _backends())
@pytest.mark.parametrize("name, look", _cases())
def test_teacher_reference(shared, scratch, name, look, backend):
    xml, png, ref_name = _paths(shared, name)
    reference, valid = metrics.load_reference(png, ref_name, return_valid=True)
    mask = metrics.corner_mask(*reference.shape[:2]) & valid
    scene = load_scene(regenerate_scene(xml, scratch, shared / "seed-tests" / "models"))
    image = render(scene, 0.0, backend=backend,
                   options=TEACHER_LOOK if look == "teacher" else None)
    figures = metrics.compare(image, reference, mask)
    max_mae, max_chamfer = TEACHER_BOUNDS[name]
    if look == "teacher":
        max_mae = TEACHER_LOOK_BOUNDS[name]
    elif name == "test_4_6":
        max_mae = DEFAULT_LOOK_4_6
    print(f"{name} ({backend}, {look} look): MAE {figures['mae']:.2f}, "
          f"chamfer {figures['chamfer']:.2f}")
    assert figures["mae"] <= max_mae
    if max_chamfer is not None:
        assert figures["chamfer"] <= max_chamfer


@pytest.mark.parametrize("name", [f"test_4_{i}" for i in range(1, 6)])
def test_original_engine_renders(shared, name):
    xml, _, _ = _paths(shared, name)
    original = np.asarray(Image.open(shared / "seed-tests" / "original-renders"
                                     / f"prof_{name}.png").convert("RGB"))
    image = render(load_scene(xml), 0.0)
    assert metrics.mae(image, original, metrics.corner_mask(512, 512)) <= 1.0


def test_animated_teacher_scene_at_its_capture_time(shared, scratch):
    """test_3_1 animates everything (its parent group spins every 3 s, the teapot loops in 10 s),
    and the screenshot's time is unknown: find the time that explains it best -- coarsely at
    128x128 over the 30 s period of the whole scene, then to 0.01 s -- and compare there."""
    xml, png, ref_name = _paths(shared, "test_3_1")
    reference = metrics.load_reference(png, ref_name)
    mask = metrics.corner_mask(512, 512)
    scene = load_scene(regenerate_scene(xml, scratch, shared / "seed-tests" / "models"))
    small = metrics.foreground(reference).reshape(128, 4, 128, 4).any(axis=(1, 3))

    def mismatch(t):
        image = render(scene, t, size=(128, 128))
        return int((metrics.foreground(image) != small).sum())

    coarse = min(np.arange(0.0, 30.0, 0.1), key=mismatch)
    best = min(np.arange(coarse - 0.1, coarse + 0.1, 0.01),
               key=lambda t: metrics.compare(render(scene, t), reference, mask)["chamfer"])
    figures = metrics.compare(render(scene, best), reference, mask)
    print(f"test_3_1 at t = {best:.2f} s: MAE {figures['mae']:.2f}, chamfer {figures['chamfer']:.2f}")
    assert figures["mae"] <= 3.0 and figures["chamfer"] <= 1.0
