"""The example scenes in examples/: built from a clean clone, each loads, renders with the soft
backend and shows what it is there to show.

The scenes are copied into a temporary folder and examples/build.py writes their models and
textures there (what ``python examples/build.py`` does next to the scenes), so the tests need
nothing generated beforehand and never touch the checkout.  Renders are 160x120, the scenes'
640x480 shrunk, so the framing is the one a user sees.
"""

from __future__ import annotations

import importlib.util
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from engine.cli import main as engine_main
from engine.core.frame import RenderOptions
from engine.ecs import load_scene
from engine.ecs.cameras import Inputs, ThirdPersonController, controller_for
from engine.render.offscreen import render, render_frame

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCENES = sorted(p.stem for p in EXAMPLES.glob("*.xml"))
SIZE = (160, 120)
BLACK = (0, 0, 0)


def _build_module():
    spec = importlib.util.spec_from_file_location("examples_build", EXAMPLES / "build.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def build():
    return _build_module()


@pytest.fixture(scope="module")
def built(tmp_path_factory, build) -> Path:
    """A copy of the scenes with everything build.py writes, built from nothing."""
    folder = tmp_path_factory.mktemp("examples")
    for xml in EXAMPLES.glob("*.xml"):
        shutil.copy(xml, folder)
    shutil.copytree(EXAMPLES / "parts", folder / "parts")  # what the scenes include
    written = build.build(folder)
    assert len(written) == len(build.MODELS) + len(build.TEXTURES)
    return folder


# ---------------------------------------------------------------------- helpers


def load(built: Path, name: str):
    scene = load_scene(built / f"{name}.xml")
    assert scene.warnings == []
    return scene


def project(scene, point, size=SIZE) -> tuple[int, int]:
    """The pixel (x, y), from the top-left, where a world point lands in a render of ``size``."""
    w, h = size
    clip = scene.clip_from_world(w / h) @ np.append(np.asarray(point, float), 1.0)
    assert clip[3] > 0, "behind the camera"
    ndc = clip[:3] / clip[3]
    x, y = int((ndc[0] + 1) / 2 * w), int((1 - ndc[1]) / 2 * h)
    assert 0 <= x < w and 0 <= y < h, f"{point} is off screen at ({x}, {y})"
    return x, y


def entities(scene, name: str) -> list[int]:
    found = [e for e, n in scene.name_of.items() if n == name]
    assert found, f"no model named {name!r}"
    return found


def world_of(scene, name: str) -> np.ndarray:
    """The world matrix (4, 4) of the (first) model called ``name``, after the last update."""
    row = list(scene.arrays.model_entity).index(entities(scene, name)[0])
    return scene.model_world(np.array([row]))[0]


def to_world(matrix: np.ndarray, local) -> np.ndarray:
    return (matrix @ np.append(np.asarray(local, float), 1.0))[:3]


def mask_of(scene, ids: np.ndarray, name: str) -> np.ndarray:
    return np.isin(ids, entities(scene, name))


def pixels(image, mask) -> np.ndarray:
    return image[mask].astype(int)


def translate(x, y, z):
    m = np.eye(4)
    m[:3, 3] = x, y, z
    return m


def rotate(degrees, axis):
    """Rotation about the X, Y or Z axis ('x', 'y', 'z'), counter-clockwise seen from +axis."""
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    m = np.eye(4)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def scale(x, y, z):
    return np.diag([x, y, z, 1.0])


# ---------------------------------------------------------------------- building, validating


def test_build_skips_what_is_up_to_date_and_rewrites_the_rest(built, build):
    assert build.build(built) == []                       # a second run writes nothing
    model = built / "models" / build.model_name("box 1 1")
    texture = built / "textures" / "checker.png"
    good_model, good_texture = model.read_bytes(), texture.read_bytes()
    model.write_text("# box 2 1\n")                       # another command's model
    texture.write_bytes(b"not a png")
    assert sorted(build.build(built)) == sorted([model, texture])
    assert model.read_bytes() == good_model and texture.read_bytes() == good_texture


def test_generated_files_are_ignored_by_git():
    root, git = EXAMPLES.parent, shutil.which("git")
    if git is None or not (root / ".git").exists():
        pytest.skip("not a git checkout")

    def ignored(path: str) -> bool:
        return subprocess.run([git, "check-ignore", "-q", path], cwd=root).returncode == 0

    assert ignored("examples/models/box_1_1.3d") and ignored("examples/textures/checker.png")
    assert not any(ignored(f"examples/{name}") for name in
                   ("build.py", "README.md", ".gitignore", "primitives.xml"))


@pytest.mark.parametrize("name", SCENES)
def test_engine_validates_every_example_strictly(built, name, capsys):
    assert engine_main(["validate", "--strict", str(built / f"{name}.xml")]) == 0
    out = capsys.readouterr().out
    assert ": valid (" in out and "0 warnings" in out


def test_engine_info_describes_an_example(built, capsys):
    assert engine_main(["info", str(built / "light_spot.xml")]) == 0
    out = capsys.readouterr().out.lower()
    assert "spot" in out


def test_readme_has_a_view_and_a_render_command_for_every_scene():
    readme = (EXAMPLES / "README.md").read_text()
    for name in SCENES:
        assert f"engine run examples/{name}.xml" in readme, name
        assert f"engine render examples/{name}.xml -o " in readme, name


# ---------------------------------------------------------------------- the scenes


def test_primitives_are_an_unlit_white_wireframe(built):
    scene = load(built, "primitives")
    assert scene.lights() == []
    size = (320, 240)                                     # at 160x120 the sphere's lines touch
    image = render(scene, 0.0, size, RenderOptions(axes=False))
    drawn = image.any(axis=-1)
    assert (image[drawn] == 255).all()                    # white lines only: nothing shaded
    # the same scene filled gives each primitive's silhouette: the wireframe covers only a part
    filled = render_frame(scene, 0.0, size, RenderOptions(polygon="fill", axes=False)).read_ids()
    models = [int(e) for e in scene.arrays.model_entity]
    assert len(models) == 6
    for entity in models:
        inside = filled == entity
        assert inside.sum() > 60, entity
        assert 0.1 < drawn[inside].mean() < 0.85, (entity, drawn[inside].mean())
    with_axes = render(scene, 0.0, size)                  # the default adds the coloured axes
    assert {(255, 0, 0), (0, 255, 0), (0, 0, 255)} <= {tuple(p) for p in with_axes.reshape(-1, 3)}


def test_hierarchy_composes_nested_transforms_in_order(built):
    scene = load(built, "hierarchy")
    scene.update(0.0)
    shoulder = translate(0, 0.4, 0) @ rotate(30, "y") @ rotate(-25, "z")
    elbow = shoulder @ translate(0, 2, 0) @ rotate(-80, "z")
    wrist = elbow @ translate(0, 1.6, 0) @ rotate(45, "y") @ scale(0.5, 0.5, 0.5)
    assert np.allclose(world_of(scene, "elbow"), elbow @ scale(0.3, 0.3, 0.3))
    assert np.allclose(world_of(scene, "wrist"), wrist @ scale(0.45, 0.45, 0.45))
    finger = world_of(scene, "finger")
    assert np.allclose(finger, wrist @ translate(0.6, 1, 0) @ scale(0.3, 1.6, 0.5))
    assert np.allclose(np.linalg.norm(finger[:3, :3], axis=0), [0.15, 0.8, 0.25])  # wrist scale
    assert np.allclose(np.linalg.norm(world_of(scene, "forearm")[:3, :3], axis=0),
                       [0.28, 1.6, 0.28])                 # the upper arm's scale is not passed on

    backend = render_frame(scene, 0.0, SIZE)
    ids = backend.read_ids()
    for name, local in [("base", (0, 0.5, 0.6)), ("upper arm", (0, 0, 0)), ("elbow", (0, 0, 0)),
                        ("forearm", (0, 0, 0)), ("wrist", (0, 0, 0))]:
        x, y = project(scene, to_world(world_of(scene, name), local))
        assert scene.pick(x, y, ids).name == name, (name, x, y)


def test_animation_turns_and_flies_along_its_aligned_path(built):
    scene = load(built, "animation")
    before, after = render(scene, 0.0, SIZE), render(scene, 1.0, SIZE)
    assert (before != after).any(axis=-1).sum() > 200

    bar = translate(0, 1, 0) @ scale(2.4, 0.15, 0.3)
    for t in (0.0, 1.0, 2.5):                             # a full turn every 4 s
        scene.update(t)
        assert np.allclose(world_of(scene, "bar"), rotate(90 * t, "y") @ bar)

    points = np.array([[3, 0.5, 0], [2.1, 1.5, 2.1], [0, 0.5, 3], [-2.1, 1.5, 2.1],
                       [-3, 0.5, 0], [-2.1, 1.5, -2.1], [0, 0.5, -3], [2.1, 1.5, -2.1]])

    def flyer_at(t):
        scene.update(t)
        return world_of(scene, "flyer")

    for k, point in enumerate(points):                    # one control point a second
        centre = to_world(flyer_at(float(k)), (0, 0.5, 0))  # the cone's middle is on the path
        assert np.allclose(centre, point), (k, centre)
        assert np.allclose(flyer_at(k + 8.0), flyer_at(float(k)))  # round and round, every 8 s
    for t in (0.3, 2.7, 5.5):                             # its tip points where it goes
        h = 1e-4
        velocity = (to_world(flyer_at(t + h), (0, 0.5, 0))
                    - to_world(flyer_at(t - h), (0, 0.5, 0))) / (2 * h)
        m = flyer_at(t)
        tip = to_world(m, (0, 1, 0)) - to_world(m, (0, 0.5, 0))
        assert np.dot(tip, velocity) / np.linalg.norm(tip) / np.linalg.norm(velocity) > 0.9999

    for t in (1.0, 3.0, 6.0):                             # and it is drawn where it is
        ids = render_frame(scene, t, SIZE).read_ids()
        x, y = project(scene, to_world(flyer_at(t), (0, 0.5, 0)))
        assert scene.pick(x, y, ids).name == "flyer", t


@pytest.fixture(scope="module")
def light_renders(built):
    """{kind: (scene, image, ids)} of the three light scenes (the same stage, one light each),
    without the axes (lines keep the id of the surface under them)."""
    out = {}
    for kind in ("point", "directional", "spot"):
        scene = load(built, f"light_{kind}")
        assert [light.kind for light in scene.lights()] == [kind]
        backend = render_frame(scene, 0.0, SIZE, RenderOptions(axes=False))
        out[kind] = scene, backend.read_color(), backend.read_ids()
    return out


def test_light_types_light_the_floor_differently(light_renders):
    floor = {k: pixels(img, mask_of(s, ids, "floor")).sum(axis=1)
             for k, (s, img, ids) in light_renders.items()}
    assert np.ptp(floor["directional"]) <= 3              # the sun lights a plane evenly
    assert np.ptp(floor["point"]) > 150                   # a lamp: bright under it, dim away
    scene, image, ids = light_renders["point"]
    brightness = np.where(mask_of(scene, ids, "floor"), image.astype(int).sum(axis=-1), -1)
    rows, columns = np.nonzero(brightness == brightness.max())
    x, y = project(scene, (-0.9, 0, 1.2))                 # the floor point below the lamp
    assert abs(columns.mean() - x) <= 3 and abs(rows.mean() - y) <= 3
    x, y = project(scene, (-2.7, 0, 1.8))                 # a front corner of the floor
    seen = {k: tuple(img[y, x]) for k, (_, img, _) in light_renders.items()}
    assert len(set(seen.values())) == 3, seen             # one floor point, three colours
    assert seen["spot"] == BLACK


def test_spot_light_is_a_bright_disc_with_black_around_it(light_renders):
    scene, image, ids = light_renders["spot"]
    floor = mask_of(scene, ids, "floor")
    for inside in [(0, 0, 0.9), (0.9, 0, 0.4), (-0.9, 0, 0.4)]:   # within 18 degrees of the axis
        x, y = project(scene, inside)
        assert floor[y, x] and image[y, x].min() > 120, inside
    for outside in [(0, 0, 1.8), (2.2, 0, 1.2), (-0.9, 0, -1.5)]:
        x, y = project(scene, outside)
        assert floor[y, x] and tuple(image[y, x]) == BLACK, outside
    lit = floor & image.any(axis=-1)
    assert 0.05 < lit.sum() / floor.sum() < 0.5           # the disc is a part of the floor
    ys, xs = np.nonzero(lit)
    cx, cy = project(scene, (0, 0, 0))
    assert abs(xs.mean() - cx) < 3                        # centred under the spot


def test_materials_ambient_emissive_and_specular(light_renders):
    scene, image, ids = light_renders["spot"]
    # outside the spot's cone only ambient + emissive remain, exactly
    assert (pixels(image, mask_of(scene, ids, "matte")) == (30, 6, 6)).all()
    assert (pixels(image, mask_of(scene, ids, "glowing")) == (30, 150, 50)).all()
    for kind, (scene, image, ids) in light_renders.items():
        glowing = pixels(image, mask_of(scene, ids, "glowing"))
        assert (glowing >= (30, 150, 50)).all(), kind     # lit or not, it glows
        shiny = pixels(image, mask_of(scene, ids, "shiny"))
        assert shiny.min(axis=1).max() > 200, kind        # a white highlight on the blue ball
        matte = pixels(image, mask_of(scene, ids, "matte"))
        assert matte[:, 1].max() <= 6 + 45, kind          # never more than ambient + diffuse


def test_textures_show_their_layouts(built):
    scene = load(built, "textures")
    backend = render_frame(scene, 0.0, SIZE)
    image, ids = backend.read_color().astype(int), backend.read_ids()
    r, g, b = image[..., 0], image[..., 1], image[..., 2]

    checker = mask_of(scene, ids, "checker box")
    assert ((b > r + 40) & checker).sum() > 20            # blue squares
    assert ((r > 120) & (r >= b) & (g > 100) & checker).sum() > 20  # and cream ones

    die = world_of(scene, "die")
    # a point of each visible face away from its pips ((0.25, 0.75) of the face's cell) shows
    # that face's colour in the cross: front red (1), right green (2), top cyan (3)
    for local, channel in [((-0.35, 0.35, 0.7), [0]), ((0.7, 0.35, 0.35), [1]),
                           ((-0.35, 0.7, -0.35), [1, 2])]:
        x, y = project(scene, to_world(die, local))
        assert scene.pick(x, y, ids).name == "die"
        colour = image[y, x]
        others = np.delete(colour, channel)
        assert colour[channel].min() > 2 * others.max(), (local, colour)
    seen = pixels(image, mask_of(scene, ids, "die"))
    blue = (seen[:, 2] > 60) & (seen[:, 2] > 2 * seen[:, :2].max(axis=1))
    assert not blue.any()                                 # the back face (blue, 6) is hidden

    bricks = pixels(image, mask_of(scene, ids, "brick tower"))
    assert (bricks[:, 0] > 1.5 * bricks[:, 2]).mean() > 0.9   # red bricks (the mortar lines
    # are thinner than a pixel at this size: the mipmaps blend them in, as they should)

    can = world_of(scene, "tin can")
    x, y = project(scene, to_world(can, (0, 1.6, 0)))     # the lid: grey metal
    assert np.ptp(image[y, x]) < 20 and image[y, x].min() > 80
    x, y = project(scene, to_world(can, (0, 0.4, 0.7)))   # the side: the red label
    assert image[y, x, 0] > 3 * image[y, x, 1:].max()
    x, y = project(scene, to_world(can, (0, 0.8, 0.7)))   # and its cream stripe
    assert image[y, x].min() > 120


def test_picking_returns_the_model_names(built):
    scene = load(built, "picking")
    ids = render_frame(scene, 0.0, SIZE).read_ids()
    for name, local in [("red cube", (0, 0, 0)), ("green ball", (0, 0, 0)),
                        ("blue cone", (0, 0.3, 0)), ("gold ring", (1, 0, 0))]:
        x, y = project(scene, to_world(world_of(scene, name), local))
        assert scene.pick(x, y, ids).name == name
    x, y = project(scene, (0, 0, 1.8))                    # the floor has no name
    floor = scene.pick(x, y, ids)
    assert floor is not None and floor.name == ""
    assert scene.pick(2, 2, ids) is None                  # the sky: nothing
    x, y = project(scene, to_world(world_of(scene, "gold ring"), (0, 0, 0)))
    assert scene.pick(x, y, ids).name != "gold ring"      # through the ring's hole


def test_ring_is_the_plugin_primitive(built, build):
    from generator import default_registry

    assert "plugins.ring" in default_registry().get("ring").source
    header = (built / "models" / build.model_name("ring 1.35 2.4 96")).open().readline()
    assert header.strip() == "# ring 1.35 2.4 96"

    scene = load(built, "ring")
    backend = render_frame(scene, 0.0, SIZE)
    image, ids = backend.read_color().astype(int), backend.read_ids()
    rings = world_of(scene, "rings")
    shade = {}
    for radius in (1.5, 2.3):                              # dusty inside, pale outside
        x, y = project(scene, to_world(rings, (-radius, 0, 0)))
        assert scene.pick(x, y, ids).name == "rings"
        shade[radius] = image[y, x].sum()
    assert shade[2.3] > shade[1.5] + 60
    x, y = project(scene, to_world(rings, (0, 0, 0)))     # the planet fills the hole
    assert scene.pick(x, y, ids).name == "planet"


def test_third_person_camera_looks_at_and_follows_the_player(built):
    scene = load(built, "thirdperson")
    camera = scene.camera
    assert camera.kind == "thirdperson" and camera.player is not None
    controller = controller_for(camera)
    assert isinstance(controller, ThirdPersonController)
    scene.update(0.0)
    row = scene.arrays.row_of[camera.player]
    # the window's placement of the player is the scene's own: a still render is its first frame
    # (the player's root group has no steps of its own here)
    assert np.allclose(controller.player_matrix(), scene.arrays.world[row])
    backend = render_frame(scene, 0.0, SIZE)
    w, h = SIZE
    assert scene.pick(w // 2, h // 2, backend.read_ids()).name == "player"
    start, first = np.array(camera.look_at), backend.read_color()

    for _ in range(30):                                   # hold W for a second at 30 fps
        controller.update(1 / 30, Inputs({"w"}))
    scene.set_player_matrix(controller.player_matrix())
    backend = render_frame(scene, 1.0, SIZE)
    walked = scene.arrays.world[row][:3, 3]
    assert np.allclose(walked, camera.look_at)
    assert walked[2] - start[2] > 1.5 and np.allclose(walked[[0, 1]], start[[0, 1]])
    assert scene.pick(w // 2, h // 2, backend.read_ids()).name == "player"  # still centred
    assert (backend.read_color() != first).any(axis=-1).mean() > 0.2         # the world moved
