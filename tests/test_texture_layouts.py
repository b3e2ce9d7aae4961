"""One texture convention on every primitive: seen from outside, a texture reads unmirrored, t up
on side faces, flat faces as in a cube-map cross (README, "Texture layouts").  Plugins included:
every registered primitive must be listed here, and docs/PLUGINS.md's example is run too."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from engine.io import write_3d
from engine.render.offscreen import render
from engine.ecs import load_scene
from generator.registry import default_registry
from tests.uvcheck import face_directions, mirrored_count, texture_axes

REGISTRY = default_registry()
DOCS = Path(__file__).resolve().parents[1] / "docs" / "PLUGINS.md"
X, Y, Z = np.eye(3)


def _tessellations(name, teapot):
    """Arguments of ``name`` at a coarse, a medium and a fine tessellation."""
    levels = (1, 2, 5)
    table = {
        "plane": lambda k: dict(length=2.0, divisions=k),
        "box": lambda k: dict(length=2.0, divisions=k),
        "sphere": lambda k: dict(radius=1.5, slices=4 * k + 3, stacks=2 * k + 1),
        "cone": lambda k: dict(radius=1.0, height=2.0, slices=4 * k + 3, stacks=k),
        "cylinder": lambda k: dict(radius=1.0, height=2.0, slices=4 * k + 3, stacks=k),
        "torus": lambda k: dict(major_radius=2.0, minor_radius=0.5, slices=4 * k + 3,
                                sides=3 * k + 2),
        "mobiusStrip": lambda k: dict(radius=3.0, width=1.0, twists=k, slices=16 * k, stacks=k),
        "kleinBottle": lambda k: dict(radius=1.0, slices=8 * k, stacks=6 * k),
        "gear": lambda k: dict(major=2.5, minor=1.0, tooth_height=0.5, height=1.0, teeth=4 * k,
                               stacks=k),
        "ring": lambda k: dict(inner_radius=1.2, outer_radius=2.0, slices=6 * k + 3),
        "patch": lambda k: dict(patch_file=str(teapot), tessellation=2 * k),
    }
    variants = [{}]
    if name in ("box", "cylinder"):
        variants = [dict(multi_textured=False), dict(multi_textured=True)]
    return [dict(table[name](k), **v) for k in levels for v in variants]


def _docs_star():
    """The example plugin of docs/PLUGINS.md, run as written."""
    code = re.search(r"```python\n(# my_shapes/star.py.*?)```", DOCS.read_text(), re.S).group(1)
    namespace: dict = {}
    exec(compile(code, str(DOCS), "exec"), namespace)  # noqa: S102 - our own documentation
    return namespace["star"]


def test_every_registered_primitive_is_listed():
    assert {p.name for p in REGISTRY} <= set(_names())


def _names():
    return ["plane", "box", "sphere", "cone", "cylinder", "torus", "mobiusStrip", "kleinBottle",
            "gear", "ring", "patch"]


def _meshes(name, teapot):
    for kwargs in _tessellations(name, teapot):
        yield kwargs, REGISTRY.get(name)(**kwargs)


@pytest.mark.parametrize("name", _names())
def test_no_triangle_reads_mirrored_from_outside(name, teapot):
    """Counted over every triangle of non-zero area in space and in texture space (the
    two-sided surfaces' second layers included: each layer is seen from its own side)."""
    for kwargs, mesh in _meshes(name, teapot):
        mirrored, counted = mirrored_count(mesh)
        assert counted > 0.9 * mesh.triangle_count or name == "patch", (name, kwargs, counted)
        assert mirrored == 0, f"{name} {kwargs}: {mirrored} of {counted} triangles mirrored"


def test_the_documented_plugin_example_reads_right():
    star = _docs_star()
    mesh = star(radius=1.0, points=5)
    assert mirrored_count(mesh) == (0, 10)


@pytest.mark.parametrize("name", ["plane", "box", "cone", "cylinder", "torus", "patch"])
def test_the_original_layouts_stay_reachable_and_differ(name, teapot):
    """``uv="original"`` (``--uv original``) gives the original generator's layout: the same
    positions, other texcoords (mirrored or turned somewhere)."""
    kwargs = _tessellations(name, teapot)[-1]
    ours, theirs = REGISTRY.get(name)(**kwargs), REGISTRY.get(name)(uv="original", **kwargs)
    assert np.array_equal(ours.positions, theirs.positions)
    assert np.array_equal(ours.indices, theirs.indices)
    assert not np.allclose(ours.texcoords, theirs.texcoords)


@pytest.mark.parametrize("name", ["box", "cone", "cylinder", "gear", "sphere"])
def test_up_in_the_texture_is_plus_y_on_side_faces(name, teapot):
    for kwargs, mesh in _meshes(name, teapot):
        normal = face_directions(mesh)
        _, up = texture_axes(mesh)
        side = (np.abs(normal[:, 1]) < 0.5) & np.any(up != 0, axis=1)
        assert side.sum() > 0
        assert up[side, 1].min() > 0.3, f"{name} {kwargs}: t runs downwards on a side face"


@pytest.mark.parametrize("name", ["plane", "box", "cone", "cylinder", "gear"])
def test_flat_faces_follow_the_cube_map_rule(name, teapot):
    """Looking up: s along +X, t along -Z (seen from above, the front at the bottom); looking
    down: s along +X, t along +Z (seen from below, the front at the top)."""
    for kwargs, mesh in _meshes(name, teapot):
        normal = face_directions(mesh)
        right, up = texture_axes(mesh)
        for facing, t_dir in ((1, -Z), (-1, Z)):
            flat = normal[:, 1] * facing > 0.999
            if (name, facing) in (("plane", -1), ("cone", 1)):
                continue  # the plane has no bottom face, the cone no top
            assert flat.any(), (name, facing)
            assert np.allclose(right[flat], X, atol=1e-9), (name, kwargs, facing)
            assert np.allclose(up[flat], t_dir, atol=1e-9), (name, kwargs, facing)


def test_the_cross_layout_folds_like_a_net():
    """Edges the 4x3 cross keeps joined (front-left, front-right, right-back, front-top,
    front-bottom) meet at the same texcoords on both faces."""
    mesh = REGISTRY.get("box")(length=2.0, divisions=3, multi_textured=True)
    faces = {"front": Z, "back": -Z, "right": X, "left": -X, "top": Y, "bottom": -Y}
    joined = [("front", "left"), ("front", "right"), ("right", "back"), ("front", "top"),
              ("front", "bottom")]
    for a, b in joined:
        on = {}
        for name in (a, b):
            rows = np.all(np.isclose(mesh.normals, faces[name]), axis=1)
            on[name] = (mesh.positions[rows], mesh.texcoords[rows])
        (pa, ta), (pb, tb) = on[a], on[b]
        d = np.linalg.norm(pa[:, None] - pb[None], axis=2)
        ia, ib = np.nonzero(d < 1e-12)
        assert len(ia) == 4, (a, b)  # the shared edge's divisions + 1 vertices
        assert np.allclose(ta[ia], tb[ib]), f"{a} and {b} do not meet in the cross"


# ------------------------------------------------------------------- what a camera sees

#: A test card: four coloured quadrants.  Seen unmirrored and upright, red is top left, green
#: top right, blue bottom left, white bottom right.
QUADRANTS = {"red": (255, 0, 0), "green": (0, 255, 0), "blue": (0, 0, 255),
             "white": (255, 255, 255)}


def _card(size=64):
    img = np.zeros((size, size, 3), np.uint8)
    h = size // 2
    img[:h, :h], img[:h, h:] = QUADRANTS["red"], QUADRANTS["green"]
    img[h:, :h], img[h:, h:] = QUADRANTS["blue"], QUADRANTS["white"]
    return img


def _cross_card(cell=32):
    """A 4x3 cross, every cell a test card."""
    img = np.zeros((3 * cell, 4 * cell, 3), np.uint8)
    card = _card(cell)
    for row in range(3):
        for col in range(4):
            img[row * cell:(row + 1) * cell, col * cell:(col + 1) * cell] = card
    return img


#: Where the camera stands (outside the face) and its up vector, per face of the unit box.
VIEWS = {"front": (Z, Y), "back": (-Z, Y), "right": (X, Y), "left": (-X, Y),
         "top": (Y, -Z), "bottom": (-Y, Z)}


def _seen(tmp_path, model_args, texture, where, up, size=64):
    from PIL import Image

    write_3d(tmp_path / "m.3d", REGISTRY.get(model_args[0])(**model_args[1]))
    Image.fromarray(texture).save(tmp_path / "card.png")
    eye = 3.0 * where
    (tmp_path / "s.xml").write_text(
        f"<world><window width='{size}' height='{size}'/><camera>"
        f"<position x='{eye[0]}' y='{eye[1]}' z='{eye[2]}'/><lookAt x='0' y='0' z='0'/>"
        f"<up x='{up[0]}' y='{up[1]}' z='{up[2]}'/><projection fov='30' near='0.1' far='20'/>"
        f"</camera><lights><light type='directional' dirX='{where[0]}' dirY='{where[1]}' "
        f"dirZ='{where[2]}'/></lights><group><models><model file='m.3d'>"
        "<texture file='card.png'/><color><diffuse R='255' G='255' B='255'/>"
        "<ambient R='255' G='255' B='255'/></color></model></models></group></world>")
    scene = load_scene(tmp_path / "s.xml")
    from engine.core.frame import RenderOptions

    return render(scene, 0.0, backend="soft", options=RenderOptions(axes=False))


def _quadrant_colours(image):
    """The dominant colour name at the four quarter points of the image's central box."""
    n = image.shape[0]
    out = {}
    for label, (row, col) in {"top left": (0.4, 0.4), "top right": (0.4, 0.6),
                              "bottom left": (0.6, 0.4), "bottom right": (0.6, 0.6)}.items():
        pixel = image[int(row * n), int(col * n)].astype(int)
        out[label] = min(QUADRANTS, key=lambda c: np.abs(pixel - QUADRANTS[c]).sum())
    return out


UPRIGHT = {"top left": "red", "top right": "green", "bottom left": "blue",
           "bottom right": "white"}


@pytest.mark.parametrize("multi", [False, True])
@pytest.mark.parametrize("face", VIEWS)
def test_a_test_card_reads_upright_on_every_face_of_the_box(tmp_path, face, multi):
    where, up = VIEWS[face]
    texture = _cross_card() if multi else _card()
    image = _seen(tmp_path, ("box", dict(length=1.0, divisions=2, multi_textured=multi)),
                  texture, where, up)
    assert _quadrant_colours(image) == UPRIGHT, f"{face} face"


def test_a_test_card_reads_upright_on_the_plane_from_above(tmp_path):
    image = _seen(tmp_path, ("plane", dict(length=1.0, divisions=3)), _card(), Y, -Z)
    assert _quadrant_colours(image) == UPRIGHT
