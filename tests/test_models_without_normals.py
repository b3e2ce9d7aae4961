"""A model file without normals is lit with smooth area-weighted normals (the original did the
same, SEED_FEATURES E21), in both backends -- not an ambient-only grey silhouette."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from engine.ecs import load_scene
from engine.render import metrics
from engine.render.offscreen import render
from generator.registry import default_registry
from tests.glcheck import gl_usable

BACKENDS = ["soft"] + (["gl"] if gl_usable() else [])


def _obj_without_normals(mesh) -> str:
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in mesh.positions]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.indices]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_sphere_without_normals_looks_like_the_one_with_them(tmp_path, backend):
    sphere = default_registry().get("sphere")(radius=1.0, slices=48, stacks=24)
    from engine.io import write_3d

    write_3d(tmp_path / "with.3d", sphere)
    (tmp_path / "without.obj").write_text(_obj_without_normals(sphere))
    images = {}
    for name in ("with.3d", "without.obj"):
        (tmp_path / "s.xml").write_text(
            "<world><window width='96' height='96'/><camera><position x='0' y='0' z='4'/>"
            "<lookAt x='0' y='0' z='0'/></camera><lights><light type='directional' dirX='1' "
            f"dirY='1' dirZ='1'/></lights><group><models><model file='{name}'/></models></group>"
            "</world>")
        images[name] = render(load_scene(tmp_path / "s.xml"), 0.0, backend=backend)
    lit = images["without.obj"].astype(int)
    ball = lit.max(axis=2) > 0
    assert np.ptp(lit[ball][:, 0]) > 150  # shaded from bright to dark, not one flat grey
    assert metrics.mae(images["with.3d"], images["without.obj"]) <= 1.0


@pytest.mark.parametrize("model", ["bunny", "cow", "homer"])
def test_the_original_projects_models_without_normals_render_lit_as_the_original(shared, model):
    """The seed project's bunny, cow and homer have no vn lines: against the original engine's
    own renders of their scenes (which computed smooth normals), and shaded, not flat."""
    scene = load_scene(shared / "seed-project" / "scenes" / f"{model}.xml")
    reference = np.asarray(Image.open(shared / "seed-tests" / "original-renders"
                                      / f"group_{model}.png").convert("RGB"))
    for backend in BACKENDS:
        image = render(scene, 0.0, reference.shape[1::-1], backend=backend)
        mask = metrics.corner_mask(*reference.shape[:2])
        assert metrics.mae(image, reference, mask) <= 2.0, (model, backend)
        body = image.astype(int)[(image.max(axis=2) > 40) & mask]
        assert body[:, 0].std() > 8, f"{model} looks flat ({backend})"
