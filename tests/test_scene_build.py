"""The scene-building API and the XML writer: scenes survive write -> read unchanged."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from engine.core.errors import UsageError
from engine.core.steps import CurveTranslate, Rotate, Scale, TimedRotate, TimedScale, Translate
from engine.io.scene_build import SceneBuilder, material
from engine.io.scene_desc import (
    AssetRef, CameraDesc, GroupDesc, LightDesc, MaterialDesc, ModelDesc, SceneDesc,
)
from engine.io.scene_write import colour_text, number_text, scene_text, write_scene
from engine.io.scene_xml import parse_scene, read_scene

from .conftest import SHARED
from .scenecheck import plain

SQUARE = [(1, 0, 0), (0, 0, -1), (-1, 0, 0), (0, 0, 1)]


def full_scene(path) -> SceneBuilder:
    scene = SceneBuilder(path, window=(800, 600))
    scene.camera((10, 8.5, -3), (0, 1, 0), up=(0, 1, 0.25), fov=45, near=0.5, far=900, kind="free")
    scene.point_light((0, 5, 0)).directional_light((1, 1, 1)).spot_light((2, 3, 4), (0, -1, 0), 25)
    root = scene.group().translate(1, 2, 3).rotate(30, 0, 0, 1).scale(2)
    root.timed_rotate(12.5, 0, 1, 0, clockwise=True).curve_translate(7, SQUARE, align=True)
    root.timed_scale(3, [(1, 1, 1), (2, 1, 1), (1, 2, 1), (1, 1, 2)])
    root.model("sphere.3d", name="Sun & <friends>", texture="sun.png",
               material=material(diffuse=(255, 255, 255), ambient=(51, 51, 51),
                                 emissive=(255, 200, 0.5), shininess=12.5))
    root.model("../models/box.3d")
    child = root.group().translate(-0.1, 1e-7, 1e20).scale(1, 0.5, 2)
    child.model("sub dir/a\tb\nc.3d", name='quote " and tab\t')
    child.group()                       # an empty group
    return scene


def test_built_scene_reads_back_the_same(tmp_path):
    scene = full_scene(tmp_path / "scene.xml")
    path = scene.write(comment="made by -- the test")
    back = read_scene(path, strict=True)
    assert plain(back) == plain(scene.build())
    assert back.warnings == []
    text = path.read_text()
    assert text.startswith("<!-- made by - - the test -->\n<world>")
    assert '<scale x="2" y="2" z="2"/>' in text        # 2.0 written as 2
    assert text.count("<transform>") == 2


def test_third_person_player_and_defaults(tmp_path):
    scene = SceneBuilder(tmp_path / "s.xml")
    scene.camera((5, 5, 5), (0, 0, 0), kind="thirdperson")
    with pytest.raises(UsageError, match="needs a player"):
        scene.build()
    scene.player().scale(2).translate(-0.5, 0, 0).model("homer.obj")
    scene.group().model("plane.3d", material=material())    # the default: no <color> written
    back = read_scene(scene.write())
    assert plain(back) == plain(scene.build())
    assert back.camera.player is not None and "<color>" not in (tmp_path / "s.xml").read_text()


def test_no_camera_and_no_lights_round_trip(tmp_path):
    scene = SceneBuilder(tmp_path / "s.xml", window=(3, 4))
    scene.group().model("a.3d")
    back = read_scene(scene.write())
    assert back.camera is None and back.lights == [] and back.window == (3, 4)
    assert plain(back) == plain(scene.build())


def test_paths_are_rebased_when_written_elsewhere(tmp_path):
    scene = full_scene(tmp_path / "a" / "scene.xml")
    (tmp_path / "b" / "deeper").mkdir(parents=True)
    out = write_scene(scene.build(), tmp_path / "b" / "deeper" / "copy.xml")
    back = read_scene(out)
    assert plain(back) == plain(scene.build())          # the same files, by other relative paths
    assert back.groups[0].models[0].file.path == "../../a/sphere.3d"


@pytest.mark.parametrize("call, message", [
    (lambda g: g.translate(float("nan")), "translate must be finite numbers"),
    (lambda g: g.rotate(10, 0, 0, 0), "rotate axis must not be"),
    (lambda g: g.timed_rotate(0), "rotate time must be > 0 seconds, got 0"),
    (lambda g: g.curve_translate(5, SQUARE[:3]), "at least 4 points"),
    (lambda g: g.curve_translate(5, [1, 2, 3, 4]), r"points must be \(N, 3\)"),
    (lambda g: g.timed_scale(-1, SQUARE), "scale time must be > 0"),
    (lambda g: g.model(" "), "model file is empty"),
    (lambda g: g.model("a.3d", name="bell\x07"), "U\\+0007, which XML cannot hold"),
    (lambda g: g.model("a.3d", material=material(diffuse=(1, 2))), "diffuse takes 3 numbers"),
])
def test_builder_refuses_what_the_reader_would(tmp_path, call, message):
    with pytest.raises(UsageError, match=message):
        call(SceneBuilder(tmp_path / "s.xml").group())


@pytest.mark.parametrize("call, message", [
    (lambda s: s.window(0, 10), "window width must be a positive integer"),
    (lambda s: s.camera((0, 0, 1), (0, 0, 0), fov=180), "fov must be between 0 and 180"),
    (lambda s: s.camera((0, 0, 1), (0, 0, 0), near=5, far=5), "0 < near < far"),
    (lambda s: s.camera((0, 0, 1), (0, 0, 0), up=(0, 0, 0)), "camera up must not be"),
    (lambda s: s.camera((0, 0, 1), (0, 0, 0), kind="fly"), "camera kind must be one of"),
    (lambda s: s.player(), "only a camera of kind"),
    (lambda s: s.directional_light((0, 0, 0)), "light direction must not be"),
    (lambda s: s.spot_light((0, 0, 0), (0, 1, 0), cutoff=0), r"cutoff must be in \(0, 180\]"),
])
def test_scene_builder_refusals(tmp_path, call, message):
    with pytest.raises(UsageError, match=message):
        call(SceneBuilder(tmp_path / "s.xml"))


def test_writer_refuses_a_description_the_reader_would_refuse(tmp_path):
    desc = SceneDesc(path=tmp_path / "s.xml")
    desc.groups.append(GroupDesc(steps=(Translate((0, np.inf, 0)),)))
    with pytest.raises(UsageError, match="translate y must be a finite number"):
        scene_text(desc)
    desc.groups[0] = GroupDesc(steps=(CurveTranslate(1.0, SQUARE[:2]),))
    with pytest.raises(UsageError, match="at least 4 points"):
        scene_text(desc)
    assert not (tmp_path / "s.xml").exists()


def test_numbers_and_colours_are_exact():
    for v in (0.1, -0.0, 1e-300, 123456789.125, 2.0**60, 5e-324):
        assert float(number_text(v)) == v
    assert number_text(80.0) == "80" and number_text(0.5) == "0.5"
    for v in [x / 255 for x in (0, 1, 51, 200, 254.5, 255, 1000, 0.1)]:
        assert float(colour_text(v)) / 255 == v
    assert colour_text(51 / 255) == "51"


# ---------------------------------------------------------------------- the project's scenes

def _shared_scenes():
    found = sorted(p for tree in ("seed-tests", "seed-project")
                   for p in (SHARED / tree).rglob("*.xml"))
    return found or [None]


@pytest.mark.parametrize("path", _shared_scenes(),
                         ids=lambda p: "none" if p is None else f"{p.parent.name}/{p.name}")
def test_every_shared_scene_round_trips(tmp_path, path):
    if path is None:
        pytest.skip(f"no reference scenes under {SHARED}")
    first = read_scene(path)
    out = write_scene(first, tmp_path / "copy.xml")
    second = read_scene(out)
    assert plain(second) == plain(first)
    assert len(second.warnings) <= len(first.warnings)


# ---------------------------------------------------------------------- random small trees

_num = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)
_vec = st.tuples(_num, _num, _num)
_axis = _vec.filter(any)
_period = st.floats(1e-3, 1e4, allow_nan=False)
_points = st.lists(_vec, min_size=4, max_size=6)
_step = st.one_of(
    _vec.map(Translate), _vec.map(Scale), st.builds(Rotate, _num, _axis),
    st.builds(TimedRotate, _period, _axis, st.booleans()),
    st.builds(CurveTranslate, _period, _points, st.booleans()),
    st.builds(TimedScale, _period, _points),
)
_text = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"),
                max_size=8).filter(lambda s: all(c in "\t\n\r" or c >= " " for c in s)
                                   and "\ufffe" not in s and "\uffff" not in s)
_colour = st.tuples(*[st.floats(0, 1000, allow_nan=False).map(lambda x: x / 255)] * 3)
_material = st.builds(MaterialDesc, _colour, _colour, _colour, _colour, _num)


def _model(base):
    return st.builds(lambda f, n, t, m: ModelDesc(AssetRef(f, base), n,
                                                 None if t is None else AssetRef(t, base), m),
                     _text.filter(str.strip), _text, st.none() | _text.filter(str.strip), _material)


def _groups(base):
    leaf = st.builds(lambda s, m: GroupDesc(tuple(s), m), st.lists(_step, max_size=3),
                     st.lists(_model(base), max_size=2))
    return st.recursive(leaf, lambda kids: st.builds(
        lambda s, m, c: GroupDesc(tuple(s), m, c), st.lists(_step, max_size=3),
        st.lists(_model(base), max_size=2), st.lists(kids, max_size=3)), max_leaves=6)


_camera = st.builds(
    lambda p, at, u, fov, near, extra, kind: CameraDesc(np.array(p), np.array(at), np.array(u),
                                                        fov, near, near + extra, kind),
    _vec, _vec, _axis, st.floats(0.01, 179.9), st.floats(1e-3, 10), st.floats(1e-3, 1e4),
    st.sampled_from(["orbital", "free"]))
_light = st.one_of(
    st.builds(lambda p: LightDesc("point", position=np.array(p)), _vec),
    st.builds(lambda d: LightDesc("directional", direction=np.array(d)), _axis),
    st.builds(lambda p, d, c: LightDesc("spot", np.array(p), np.array(d), c), _vec, _axis,
              st.floats(0.01, 180)),
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_random_trees_round_trip(tmp_path_factory, data):
    folder = tmp_path_factory.getbasetemp()
    desc = SceneDesc(path=folder / "random.xml", camera=data.draw(_camera),
                     lights=data.draw(st.lists(_light, max_size=3)),
                     groups=data.draw(st.lists(_groups(folder), max_size=3)))
    back = parse_scene(scene_text(desc), folder / "random.xml", strict=True)
    assert plain(back) == plain(desc)


def test_a_built_scene_loads_directly_and_from_its_file(tmp_path):
    from engine.ecs import Scene
    from engine.io import write_3d
    from generator import default_registry

    write_3d(tmp_path / "ball.3d", default_registry().get("sphere")(radius=1, slices=8, stacks=4))
    scene = SceneBuilder(tmp_path / "scene.xml", window=(64, 48))
    scene.camera((0, 0, 10), (0, 0, 0)).point_light((5, 5, 5))
    scene.group().translate(1, 0, 0).timed_rotate(4).model("ball.3d", name="ball")
    direct = Scene(scene.build())
    from_file = Scene(read_scene(scene.write()))
    for built in (direct, from_file):
        built.update(1.0)
        assert built.total_models == 1 and built.drawn_models == 1
    assert np.array_equal(direct.model_world(), from_file.model_world())
