"""The XML world reader: tolerated variants, errors at file:line:col, safety, includes, strict
mode, defaults, every reference scene, and random mutations ending in SceneDesc or FormatError."""

from __future__ import annotations

import logging
import os
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from lxml import etree

from engine.core.errors import FormatError
from engine.core.steps import CurveTranslate, Rotate, Scale, TimedRotate, TimedScale, Translate
from engine.io.scene_desc import (
    DEFAULT_AMBIENT, DEFAULT_DIFFUSE, DEFAULT_FAR, DEFAULT_FOV, DEFAULT_NEAR, DEFAULT_SPOT_CUTOFF,
    DEFAULT_WINDOW, SceneDesc,
)
from engine.io.scene_xml import parse_scene, read_scene
from engine.io.xml_safe import MAX_XML_BYTES

CAMERA = ('<camera><position x="1" y="2" z="3"/><lookAt x="0" y="0" z="0"/>'
          '<up x="0" y="1" z="0"/><projection fov="45" near="0.5" far="100"/></camera>')
HEAD = '<world><window width="640" height="480"/>' + CAMERA
FOUR = '<point x="1"/><point y="1"/><point x="-1"/><point y="-1"/>'


def scene(body: str, head: str = HEAD, **kw) -> SceneDesc:
    return parse_scene(f"{head}{body}</world>", "s.xml", **kw)


def group(inner: str, **kw):
    return scene(f"<group>{inner}</group>", **kw).groups[0]


def steps(transform: str):
    return group(f"<transform>{transform}</transform>").steps


def error(text: str, path: str = "e.xml", **kw) -> str:
    with pytest.raises(FormatError) as info:
        parse_scene(text, path, **kw)
    return str(info.value)


# --------------------------------------------------------------------------- tolerated variants


def test_names_in_any_case():
    s = parse_scene('<WORLD><Window WIDTH="10" Height="20"/><Camera TYPE="Free">'
                    '<Position X="1" y="2" Z="3"/><LookAt x="4"/><UP y="2"/>'
                    '<Projection FOV="30"/></Camera><Lights><Light TYPE="Point" POSX="1" posy="2"'
                    ' PosZ="3"/></Lights><Group><Transform><Translate Time="2"><Point X="1"/>'
                    '<POINT y="1"/><point Z="1"/><point/></Translate></Transform><Models>'
                    '<Model FILE="m.3d"><Texture File="t.png"/><Color><Diffuse r="255"/>'
                    '</Color></Model></Models></Group></WORLD>', "c.xml")
    assert s.window == (10, 20) and s.warnings == []
    assert s.camera.kind == "free" and s.camera.fov_deg == 30
    assert s.camera.position.tolist() == [1, 2, 3] and s.camera.look_at.tolist() == [4, 0, 0]
    assert s.camera.up.tolist() == [0, 2, 0]
    assert s.lights[0].kind == "point" and s.lights[0].position.tolist() == [1, 2, 3]
    (curve,) = s.groups[0].steps
    assert isinstance(curve, CurveTranslate)
    assert curve.points.tolist() == [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 0]]
    model = s.groups[0].models[0]
    assert model.file.path == "m.3d" and model.texture.path == "t.png"
    assert model.material.diffuse[0] == 1.0


@pytest.mark.parametrize("written, kind", [
    ("point", "point"), ("POINT", "point"), ("directional", "directional"),
    ("Directional", "directional"), ("spot", "spot"), ("Spot", "spot"), ("spotlight", "spot"),
    ("SpotLight", "spot"), (" spot ", "spot"),
])
def test_light_types(written, kind):
    (light,) = scene(f'<lights><light type="{written}" posX="1" dirY="-2"/></lights>').lights
    assert light.kind == kind


def test_light_default_type_and_values():
    s = scene('<lights><light dirX="1" dirY="1" dirZ="1"/><light type="spot" posY="3" dirY="-1"/>'
              '<light type="spot" dirZ="1" cutoff="25"/></lights>')
    directional, spot, spot2 = s.lights
    assert directional.kind == "directional" and directional.direction.tolist() == [1, 1, 1]
    assert spot.position.tolist() == [0, 3, 0] and spot.direction.tolist() == [0, -1, 0]
    assert spot.cutoff_deg == DEFAULT_SPOT_CUTOFF and spot2.cutoff_deg == 25


@pytest.mark.parametrize("text, value", [
    ("true", True), ("True", True), ("TRUE", True), ("1", True), (" true ", True),
    ("false", False), ("False", False), ("FALSE", False), ("0", False),
])
def test_booleans(text, value):
    (curve, spin) = steps(f'<translate time="3" align="{text}">{FOUR}</translate>'
                          f'<rotate time="2" y="1" clockwise="{text}"/>')
    assert curve.align is value and spin.clockwise is value


@pytest.mark.parametrize("text", ["yes", "no", "2", "", "on"])
def test_other_booleans_are_errors_naming_the_attribute(text):
    msg = error(f'<world>\n<group><transform><rotate time="2" y="1" clockwise="{text}"/>'
                "</transform></group></world>")
    assert msg.startswith("e.xml:2:")
    assert '<rotate> attribute "clockwise" must be true or false' in msg


def test_whitespace_around_numbers_and_comments_anywhere():
    s = parse_scene('<!-- top --><world><!-- a --><window width=" 100 " height="\n50\t"/>'
                    '<group><transform><!-- b --><translate x=" 1.5 " y="\t-2 " z="3e1"/>'
                    '</transform><!-- c --></group></world><!-- end -->', "w.xml")
    assert s.window == (100, 50)
    assert s.groups[0].steps[0].offset.tolist() == [1.5, -2, 30]


def test_models_before_transform_and_several_top_level_groups():
    s = scene('<group><models><model file="a.3d"/></models><transform><scale x="2" y="2" z="2"/>'
              '</transform></group><group><models><model file="b.3d"/></models></group>'
              '<group/>')
    assert [len(g.models) for g in s.groups] == [1, 1, 0]
    assert isinstance(s.groups[0].steps[0], Scale) and s.groups[1].steps == ()


def test_several_transforms_and_steps_of_one_kind_in_document_order():
    g = group('<transform><translate x="1"/><rotate angle="90" y="1"/><translate y="2"/>'
              "</transform>"
              '<models><model file="m.3d"/></models>'
              '<transform><scale x="3"/><rotate time="4" z="1"/><scale y="5"/></transform>')
    kinds = [type(step) for step in g.steps]
    assert kinds == [Translate, Rotate, Translate, Scale, TimedRotate, Scale]
    assert g.steps[0].offset.tolist() == [1, 0, 0] and g.steps[2].offset.tolist() == [0, 2, 0]
    assert g.steps[3].factors.tolist() == [3, 1, 1] and g.steps[5].factors.tolist() == [1, 5, 1]
    assert g.steps[1].angle_deg == 90 and g.steps[4].period == 4


def test_timed_scale_is_a_loop_of_factors():
    (s,) = steps('<scale time="6"><point x="1" y="1" z="1"/><point x="2" y="2" z="2"/>'
                 '<point x="3"/><point/></scale>')
    assert isinstance(s, TimedScale) and s.period == 6
    assert s.points.tolist() == [[1, 1, 1], [2, 2, 2], [3, 1, 1], [1, 1, 1]]  # missing = 1


def test_timed_rotate_time_wins_over_angle():
    (r,) = steps('<rotate time="5" angle="30" x="1"/>')
    assert isinstance(r, TimedRotate) and r.period == 5 and r.clockwise is False


def test_curve_translate_defaults_and_align():
    (c,) = steps(f'<translate time="10">{FOUR}</translate>')
    assert c.align is False and c.period == 10 and c.points.shape == (4, 3)


def test_missing_window_and_camera_warn(caplog):
    with caplog.at_level(logging.WARNING, logger="engine.io"):
        s = parse_scene("<world>\n  <group/>\n</world>", "n.xml")
    assert s.window == DEFAULT_WINDOW and s.camera is None
    assert s.warnings == ["n.xml:1:1: no <window>: using 512x512",
                          "n.xml:1:1: no <camera>: the camera will frame the scene"]
    assert [r.getMessage() for r in caplog.records] == s.warnings


def test_window_without_attributes_warns_and_uses_512():
    s = scene("", head='<world><window height="300"/>' + CAMERA)
    assert s.window == (512, 300)
    assert s.warnings == ['s.xml:1:8: <window> has no "width": using 512']


@pytest.mark.parametrize("written", ["orbital", "ORBITAL", "free", "Free"])
def test_camera_types(written):
    s = scene("", head=f'<world><window width="1" height="1"/><camera type="{written}">'
                       '<position/><lookAt/></camera>')
    assert s.camera.kind == written.lower() and s.camera.player is None


@pytest.mark.parametrize("written", ["thirdperson", "third_person", "thirdPerson", "THIRDPERSON",
                                     "Third_Person"])
def test_third_person_camera_has_a_player(written, tmp_path):
    (tmp_path / "p").mkdir()
    path = tmp_path / "p" / "s.xml"
    path.write_text(f'<world><camera type="{written}"><position z="5"/><lookAt/>'
                    '<group><transform><scale x="2" y="2" z="2"/></transform>'
                    '<models><model file="homer.obj"/></models></group></camera></world>')
    s = read_scene(path)
    assert s.camera.kind == "thirdperson"
    assert isinstance(s.camera.player.steps[0], Scale)
    assert s.camera.player.models[0].file.base == tmp_path / "p"
    assert s.groups == []


def test_third_person_without_player_is_an_error():
    msg = error('<world>\n <camera type="thirdperson"><position/><lookAt/></camera></world>')
    assert msg.startswith("e.xml:2:2: ")
    assert "missing required element <group> (the player)" in msg


def test_player_group_on_an_orbital_camera_is_ignored_with_a_warning():
    s = scene("", head='<world><window width="1" height="1"/><camera><position/><lookAt/>'
                       '<group/></camera>')
    assert s.camera.player is None
    assert s.warnings == ['s.xml:1:66: <group> in <camera type="orbital"> (ignored: only '
                          'type="thirdperson" has a player)']


# --------------------------------------------------------------------------- defaults


def test_defaults():
    s = parse_scene('<world><camera><position/><lookAt/><projection near="2"/></camera>'
                    '<group><transform><translate y="1"/><scale x="2"/><rotate angle="9" y="1"/>'
                    '</transform><models><model file="m.3d"/></models></group></world>', "d.xml")
    cam = s.camera
    assert cam.kind == "orbital" and cam.up.tolist() == [0, 1, 0]
    assert cam.fov_deg == DEFAULT_FOV == 60 and cam.near == 2 and cam.far == DEFAULT_FAR
    t, sc, r = s.groups[0].steps
    assert t.offset.tolist() == [0, 1, 0] and sc.factors.tolist() == [2, 1, 1]
    assert r.axis.tolist() == [0, 1, 0]
    m = s.groups[0].models[0]
    assert m.name == "" and m.texture is None
    assert m.material.diffuse == DEFAULT_DIFFUSE == (200 / 255,) * 3
    assert m.material.ambient == DEFAULT_AMBIENT == (50 / 255,) * 3
    assert m.material.specular == m.material.emissive == (0, 0, 0) and m.material.shininess == 0


def test_camera_without_projection_or_up():
    s = parse_scene("<world><camera><position/><lookAt/></camera></world>", "x.xml")
    assert (s.camera.fov_deg, s.camera.near, s.camera.far) == (DEFAULT_FOV, DEFAULT_NEAR,
                                                               DEFAULT_FAR)
    assert s.camera.up.tolist() == [0, 1, 0]


def test_colours_divided_not_clamped_and_partial_components_keep_defaults():
    (m,) = group('<models><model file="m.3d" name="Sun"><color><diffuse R="510" G="0"/>'
                 '<specular B="255"/><emissive R="-51" G="51" B="102"/><shininess value="64"/>'
                 "</color></model></models>").models
    mat = m.material
    assert m.name == "Sun"
    assert mat.diffuse == (2.0, 0.0, 200 / 255)
    assert mat.ambient == DEFAULT_AMBIENT
    assert mat.specular == (0, 0, 1.0)
    assert mat.emissive == (-0.2, 0.2, 0.4)
    assert mat.shininess == 64


def test_asset_paths_are_as_written_relative_to_the_xml_folder(tmp_path):
    path = tmp_path / "scene.xml"
    path.write_text('<world><group><models>\n<model file="../models/a.3d"><texture '
                    'file="t/earth.jpg"/></model></models></group></world>')
    (m,) = read_scene(path).groups[0].models
    assert m.file.path == "../models/a.3d" and m.file.base == tmp_path
    assert m.texture.path == "t/earth.jpg" and m.texture.base == tmp_path
    assert (m.file.pos.line, m.file.pos.column) == (2, 1)
    assert str(m.texture.pos) == f"{path}:2:30"


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize("text, where, fragment", [
    ("<world>\n  <group>\n</world>", "3:9", "malformed XML: Opening and ending tag mismatch"),
    ("<world>\n<group x='1 />\n</world>", "3:1", "malformed XML: Unescaped '<'"),
    ("", "1:1", "malformed XML: Document is empty"),
    ("<world>&nbsp;</world>", "1:14", "Entity 'nbsp' not defined"),
    ("<scene/>", "1:1", "the root element must be <world>, got <scene>"),
])
def test_not_well_formed_and_wrong_root(text, where, fragment):
    msg = error(text)
    assert msg.startswith(f"e.xml:{where}: ") and fragment in msg


@pytest.mark.parametrize("value, what", [
    ("MERCURY", "must be a number, got 'MERCURY'"), ("nan", "must be a finite number"),
    ("NaN", "must be a finite number"), ("inf", "must be a finite number"),
    ("-Infinity", "must be a finite number"), ("1e999", "must be a finite number"),
    ("1_0", "must be a number"), ("", "must be a number"), ("1,5", "must be a number"),
])
def test_bad_numbers(value, what):
    msg = error(f'<world>\n<group>\n  <transform>\n    <translate y="2"\n      x="{value}"/>'
                "</transform></group></world>")
    assert msg.startswith("e.xml:5:7: ")          # the attribute, on the start tag's 2nd line
    assert f'<translate> attribute "x" {what}' in msg


def test_bad_number_in_a_curve_point_names_the_point():
    points = "\n".join(f'<point x="{i}" y="0" z="0"/>' for i in range(5))
    msg = error(f'<world><group><transform><translate time="2">\n{points}\n'
                '<point x="1" y="MERCURY" z="0"/></translate></transform></group></world>')
    assert msg.startswith("e.xml:7:14: ") and '<point> attribute "y" must be a number' in msg


@pytest.mark.parametrize("body, where, fragment", [
    ("<models><model name='x'/></models>", "2:16", '<model> is missing required attribute "file"'),
    ("<models><model file='m'><texture/></model></models>", "2:32",
     '<texture> is missing required attribute "file"'),
    ("<xmls><xml/></xmls>", "2:14", '<xml> is missing required attribute "file"'),
    ("<models><model file='  '/></models>", "2:23", '<model> attribute "file" is empty'),
    (f"<transform><translate time='2'>{FOUR[:-15]}</translate></transform>", "2:19",
     "needs at least 4 <point> elements (a closed Catmull-Rom curve), got 3"),
    ("<transform><scale time='2'><point/></scale></transform>", "2:19",
     "<scale time=\"2\"> needs at least 4 <point> elements"),
    ("<transform><rotate time='0' y='1'/></transform>", "2:27",
     '<rotate> attribute "time" must be non-zero seconds, got 0'),
    (f"<transform><translate time='0'>{FOUR}</translate></transform>", "2:30",
     '<translate> attribute "time" must be non-zero seconds, got 0'),
    ("<transform><scale time='-2' x='2'/></transform>", "2:26",
     '<scale> attribute "time" must be > 0 seconds, got -2'),
    ("<transform><rotate x='1'/></transform>", "2:19",
     '<rotate> is missing required attribute "angle"'),
    ("<transform><rotate angle='5' x='0' y='0' z='0'/></transform>", "2:19",
     "<rotate> axis (x, y, z) must not be (0, 0, 0)"),
    ("<transform><rotate time='5'/></transform>", "2:19", "axis (x, y, z) must not be"),
])
def test_group_errors(body, where, fragment):
    """(A negative time runs a rotation, a path or a scale loop backwards; a growing scale
    needs a positive one.)"""
    msg = error(f"<world>\n<group>{body}</group></world>")
    assert msg.startswith(f"e.xml:{where}: ") and fragment in msg


@pytest.mark.parametrize("projection, where, fragment", [
    ("near='0'", "2:41", '<projection> attribute "near" must be > 0, got 0'),
    ("near='-1'", "2:41", 'attribute "near" must be > 0, got -1'),
    ("near='5' far='5'", "2:50", 'attribute "far" must give far > near, got near=5 far=5'),
    ("near='2000'", "2:41", 'attribute "near" must give far > near, got near=2000 far=1000'),
    ("fov='0'", "2:41", 'attribute "fov" must be between 0 and 180 degrees'),
    ("fov='180'", "2:41", 'attribute "fov" must be between 0 and 180 degrees'),
    ("fov='-10'", "2:41", "got -10"),
])
def test_projection_errors(projection, where, fragment):
    msg = error(f"<world>\n<camera><position/><lookAt/><projection {projection}/></camera></world>")
    assert msg.startswith(f"e.xml:{where}: ") and fragment in msg


@pytest.mark.parametrize("attrs, where, fragment", [
    ("width='0' height='5'", "2:9", '<window> attribute "width" must be a positive integer'),
    ("width='5' height='-3'", "2:19", 'attribute "height" must be a positive integer'),
    ("width='12.5' height='5'", "2:9", "got '12.5'"),
    ("width='abc' height='5'", "2:9", "got 'abc'"),
])
def test_window_errors(attrs, where, fragment):
    msg = error(f"<world>\n<window {attrs}/></world>")
    assert msg.startswith(f"e.xml:{where}: ") and fragment in msg


def test_window_axis_switch_and_start_time_read_and_write_back():
    """<window axis="false" time="T">, as other engines' scenes write the first: the axes
    hidden, the clock starting at T s; the original's defaults otherwise (axes, t = 0)."""
    from engine.io.scene_write import scene_text

    plain = scene("")
    assert plain.axes is True and plain.start_time == 0.0
    desc = scene("", head='<world><window width="64" height="32" axis="False" time="-2.5"/>')
    assert desc.window == (64, 32) and desc.axes is False and desc.start_time == -2.5
    text = scene_text(desc)
    assert '<window width="64" height="32" axis="false" time="-2.5"/>' in text
    again = parse_scene(text, "again.xml")
    assert (again.axes, again.start_time) == (False, -2.5)
    assert '<window width="640" height="480"/>' in scene_text(plain)
    for attrs, fragment in (("axis='maybe'", '"axis" must be true or false'),
                            ("time='soon'", '"time" must be a number'),
                            ("time='inf'", '"time" must be a finite number')):
        msg = error(f"<world>\n<window width='5' height='5' {attrs}/></world>")
        assert msg.startswith("e.xml:2:") and fragment in msg, msg


def test_align_outward_reads_writes_and_turns_x_away_from_the_origin(tmp_path):
    from engine.ecs.scene import load_scene
    from engine.io import write_3d
    from engine.io.scene_write import scene_text
    from generator.registry import default_registry

    (step,) = steps(f'<translate time="4" align="Outward">{FOUR}</translate>')
    assert isinstance(step, CurveTranslate) and step.outward and not step.align
    text = scene_text(scene(f'<group><transform><translate time="4" align="outward">{FOUR}'
                            "</translate></transform></group>"))
    assert 'align="outward"' in text
    (again,) = parse_scene(text, "again.xml").groups[0].steps
    assert again.outward
    msg = error(f'<world>\n<group><transform><translate time="4" align="sideways">{FOUR}'
                "</translate></transform></group></world>")
    assert "must be true, false (or 1, 0) or outward, got 'sideways'" in msg
    # Where the loop is, the model's +X points from the origin to it, in a rotation (unit,
    # right-handed); a tangent-aligned twin on the same loop heads round it, not out.
    write_3d(tmp_path / "b.3d", default_registry().get("box")(length=0.1, divisions=1))
    lifted = FOUR.replace('"/>', '" z="0.5"/>')
    (tmp_path / "s.xml").write_text(
        f'{HEAD}<group><transform><translate time="4" align="outward">{lifted}</translate>'
        '</transform><models><model file="b.3d" name="out"/></models></group>'
        f'<group><transform><translate time="4" align="true">{lifted}</translate></transform>'
        '<models><model file="b.3d" name="round"/></models></group></world>')
    world = load_scene(tmp_path / "s.xml")
    rows = {world.name_of[int(e)]: i for i, e in enumerate(world.arrays.model_entity)}
    for t in np.linspace(0.0, 4.0, 9):
        world.update(float(t))
        outward, tangent = world.model_world(np.array([rows["out"], rows["round"]]))
        rotation, where = outward[:3, :3], outward[:3, 3]
        assert np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-9)
        assert np.linalg.det(rotation) == pytest.approx(1.0)
        assert np.allclose(rotation[:, 0], where / np.linalg.norm(where), atol=1e-9)
        assert abs(tangent[:3, 0] @ rotation[:, 0]) < 0.5


@pytest.mark.parametrize("text, where, fragment", [
    ('<world>\n<camera><lookAt/></camera></world>', "2:1",
     "<camera> is missing required element <position>"),
    ('<world>\n<camera><position/></camera></world>', "2:1",
     "<camera> is missing required element <lookAt>"),
    ('<world>\n<camera type="fps"><position/><lookAt/></camera></world>', "2:9",
     '<camera> attribute "type" must be orbital, free or thirdperson, got \'fps\''),
    ('<world>\n<camera><position/><lookAt/><up/></camera></world>', "2:29",
     "<up> must not be (0, 0, 0)"),
    ('<world><lights>\n <light type="laser"/></lights></world>', "2:9",
     '<light> attribute "type" must be point, directional, spot or spotlight'),
    ('<world><lights>\n <light dirX="0" dirY="0"/></lights></world>', "2:2",
     "direction (dirX, dirY, dirZ) must not be (0, 0, 0)"),
    ('<world><lights>\n <light type="spot" dirY="-1" cutoff="0"/></lights></world>', "2:31",
     '<light> attribute "cutoff" must be in (0, 180] degrees, got 0'),
])
def test_camera_and_light_errors(text, where, fragment):
    msg = error(text)
    assert msg.startswith(f"e.xml:{where}: ") and fragment in msg


def test_error_column_on_a_line_with_several_elements_of_one_tag():
    msg = error('<world><group><transform><translate time="1"><point/><point/><point x="?"/>'
                "<point/></translate></transform></group></world>")
    assert msg.startswith("e.xml:1:69: ")         # the x= of the third <point>


@pytest.mark.parametrize("newline", ["\n", "\r\n", "\r"])
def test_positions_with_any_line_ending(newline):
    lines = ["<world>", "<group>", "  <transform>", "<translate", "   x='MERCURY'/></transform>",
             "</group>", "  <group/></world>"]
    assert error(newline.join(lines)).startswith("e.xml:5:4: ")
    s = parse_scene(newline.join(lines).replace("MERCURY", "1"), "e.xml")
    assert [(g.pos.line, g.pos.column) for g in s.groups] == [(2, 1), (7, 3)]


def test_positions_are_exact_past_libxml2s_line_limit():
    filler = "<p/>\n" * 70_000                      # inside an unknown element: never visited
    text = (f"<world><pad>\n{filler}</pad><!-- <group> -->\n<group/>\n<group>\n\n\n<transform>"
            "<translate x='1'/><translate\n   X='MERCURY'/></transform></group>\n\n</world>")
    msg = error(text)
    assert msg.startswith("e.xml:70008:4: ")
    s = parse_scene(text.replace("MERCURY", "2"), "e.xml")
    assert [(g.pos.line, g.pos.column) for g in s.groups] == [(70003, 1), (70004, 1)]
    assert s.warnings[0] == "e.xml:1:8: unknown element <pad> in <world> (ignored)"


# --------------------------------------------------------------------------- safety

BILLION_LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE lolz [
 <!ENTITY lol "lol">
 <!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
 <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
 <!ENTITY lol4 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">
 <!ENTITY lol5 "&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;">
 <!ENTITY lol6 "&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;">
 <!ENTITY lol7 "&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;">
 <!ENTITY lol8 "&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;">
 <!ENTITY lol9 "&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;">
]>
<world><group><models><model file="&lol9;" name="&lol9;"/></models></group></world>"""

XXE = """<?xml version="1.0"?>
<!DOCTYPE world [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>
<world><group><models><model file="&xxe;"/></models></group></world>"""

NETWORK_DTD = """<?xml version="1.0"?>
<!DOCTYPE world SYSTEM "http://203.0.113.1/evil.dtd">
<world/>"""


@pytest.mark.parametrize("text, where", [
    (BILLION_LAUGHS, "2:1"), (XXE, "2:1"), (NETWORK_DTD, "2:1"),
    ("<!-- <a> -->\n<!DOCTYPE world [<!ENTITY a 'b'>]><world>&a;</world>", "2:1"),
    ("<!DOCTYPE world><world/>", "1:1"),
])
def test_dtds_are_refused_quickly(text, where):
    start = time.perf_counter()
    msg = error(text)
    assert time.perf_counter() - start < 1.0
    assert msg.startswith(f"e.xml:{where}: ")
    assert "DTDs and entities are not allowed" in msg
    assert "root:" not in msg and "lol" not in msg


def test_dtds_are_refused_in_utf16_too():
    data = NETWORK_DTD.replace('<?xml version="1.0"?>', "").encode("utf-16")
    with pytest.raises(FormatError, match="DTDs and entities are not allowed"):
        parse_scene(data, "u.xml")


def test_external_entity_never_reads_the_file(tmp_path):
    path = tmp_path / "x.xml"
    path.write_text(XXE)
    with pytest.raises(FormatError) as info:
        read_scene(path)
    assert "DTDs and entities are not allowed" in str(info.value)
    assert "root:" not in str(info.value)


def test_bytes_and_text_with_encoding_declarations():
    latin = '<?xml version="1.0" encoding="ISO-8859-1"?><world><group><models>' \
            '<model file="caf\xe9.3d"/></models></group></world>'
    assert parse_scene(latin.encode("latin-1"), "l.xml").groups[0].models[0].file.path == \
        "caf\xe9.3d"
    assert parse_scene(latin, "l.xml").groups[0].models[0].file.path == "caf\xe9.3d"


def test_files_over_256_mib_are_refused_before_reading(tmp_path):
    path = tmp_path / "huge.xml"
    with open(path, "wb") as handle:
        handle.truncate(MAX_XML_BYTES + 1)          # sparse: nothing is written
    start = time.perf_counter()
    with pytest.raises(FormatError, match=r"too large .*the limit is 256 MiB"):
        read_scene(path)
    assert time.perf_counter() - start < 0.5


def test_unreadable_file(tmp_path):
    with pytest.raises(FormatError, match="cannot read scene file") as info:
        read_scene(tmp_path / "missing.xml")
    assert str(info.value).startswith(str(tmp_path / "missing.xml"))


# --------------------------------------------------------------------------- includes


def write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_group_file_and_xmls_includes(tmp_path):
    write(tmp_path / "parts" / "planet.xml",
          '<world><window width="1" height="1"/><camera><position/><lookAt/></camera>'
          '<lights><light type="point" posX="7"/></lights>'
          '<group><models><model file="sphere.3d"><texture file="earth.jpg"/></model></models>'
          '</group><group/><xmls><xml file="deeper/moon.xml"/></xmls></world>')
    write(tmp_path / "parts" / "deeper" / "moon.xml",
          '<world><group><models><model file="moon.3d"/></models></group>'
          '<lights><light dirY="1"/></lights></world>')
    main = write(tmp_path / "main.xml",
                 '<world><window width="5" height="5"/><camera><position/><lookAt/></camera>'
                 '<group file="parts/planet.xml"><transform><translate x="10"/></transform>'
                 '<group/></group>'
                 '<xmls><xml file="parts/deeper/moon.xml"/></xmls>'
                 '<lights><light type="spot" dirY="-1"/></lights></world>')
    s = read_scene(main)
    assert s.window == (5, 5) and s.camera.kind == "orbital"
    # An included world brings its groups only: its lights, camera and window are dropped, one
    # warning per included file (moon.xml is included twice), naming what went.
    assert s.warnings == [
        f"{tmp_path / 'parts' / 'deeper' / 'moon.xml'}:1:1: included world: dropped its "
        "<lights> (1 light) (an included file contributes its groups only)",
        f"{tmp_path / 'parts' / 'planet.xml'}:1:1: included world: dropped its <lights> "
        "(1 light), <camera>, <window> (an included file contributes its groups only)"]
    assert [light.kind for light in s.lights] == ["spot"]
    assert s.files == [main, tmp_path / "parts" / "planet.xml",
                       tmp_path / "parts" / "deeper" / "moon.xml"]
    planet_group, moon_group = s.groups
    assert isinstance(planet_group.steps[0], Translate)
    # planet.xml's top-level groups (2 + 1 from its xmls) come first, then the group's own child
    assert len(planet_group.children) == 4
    sphere = planet_group.children[0].models[0]
    assert sphere.file.base == tmp_path / "parts" and sphere.texture.base == tmp_path / "parts"
    assert sphere.pos.path == str(tmp_path / "parts" / "planet.xml")
    moon = planet_group.children[2].models[0]
    assert moon.file.base == tmp_path / "parts" / "deeper"
    assert moon_group.models[0].file.path == "moon.3d"


def test_a_wall_included_six_times_brings_no_light(tmp_path):
    """The scene that washed out white: each inclusion used to append the wall's light."""
    write(tmp_path / "wall.xml", '<world><lights><light type="point" posY="3"/></lights>'
                                 '<group><models><model file="wall.3d"/></models></group></world>')
    walls = "".join(f'<group file="wall.xml"><transform><translate x="{i}"/></transform></group>'
                    for i in range(6))
    s = read_scene(write(tmp_path / "room.xml", f"{HEAD}<lights><light/></lights>{walls}</world>"))
    assert len(s.lights) == 1 and len(s.groups) == 6
    assert len(s.warnings) == 1 and "dropped its <lights> (1 light)" in s.warnings[0]
    with pytest.raises(FormatError, match="dropped its <lights>"):
        read_scene(tmp_path / "room.xml", strict=True)


def test_includes_are_found_in_the_assets_folders_too(tmp_path):
    """Some engines resolve includes from their working folder: --assets reaches them.  The
    including file's folder comes first; the error lists each place tried once."""
    write(tmp_path / "lib" / "parts" / "tree.xml",
          '<world><group><models><model file="tree.3d"/></models></group></world>')
    main = write(tmp_path / "scenes" / "park.xml",
                 f'{HEAD}<group file="parts/tree.xml"/><xmls><xml file="parts/tree.xml"/></xmls>'
                 "</world>")
    # not found without the right folder: every place tried, once each
    with pytest.raises(FormatError) as caught:
        read_scene(main, assets=[tmp_path / "elsewhere", tmp_path / "elsewhere"])
    message = str(caught.value)
    assert message.startswith(f"{main}:1:")
    assert "included file 'parts/tree.xml' not found (tried: " in message
    assert message.count(str(tmp_path / "elsewhere" / "parts" / "tree.xml")) == 1
    assert str(tmp_path / "scenes" / "parts" / "tree.xml") in message
    s = read_scene(main, assets=[tmp_path / "lib"])
    assert len(s.groups) == 2 and s.files[-1] == tmp_path / "lib" / "parts" / "tree.xml"
    tree = s.groups[0].children[0].models[0]
    assert tree.file.base == tmp_path / "lib" / "parts"  # its own paths are relative to it
    # the includer's folder wins over --assets
    write(tmp_path / "scenes" / "parts" / "tree.xml",
          '<world><group><models><model file="near.3d"/></models></group></world>')
    near = read_scene(main, assets=[tmp_path / "lib"]).groups[0].children[0].models[0]
    assert near.file.path == "near.3d"


def test_xmls_inside_a_group(tmp_path):
    write(tmp_path / "a.xml", '<world><group><models><model file="a.3d"/></models></group></world>')
    s = read_scene(write(tmp_path / "m.xml", '<world><group><group/><xmls><xml file="a.xml"/>'
                                             '</xmls><group/></group></world>'))
    kids = s.groups[0].children
    assert [len(k.models) for k in kids] == [0, 1, 0]       # document order


def test_include_cycle_names_the_chain(tmp_path):
    write(tmp_path / "b.xml", '<world>\n  <group file="a.xml"/></world>')
    a = write(tmp_path / "a.xml", '<world><xmls><xml file="b.xml"/></xmls></world>')
    with pytest.raises(FormatError) as info:
        read_scene(a)
    assert str(info.value) == f"{tmp_path / 'b.xml'}:2:3: include cycle: a.xml -> b.xml -> a.xml"


def test_self_include_and_diamonds(tmp_path):
    a = write(tmp_path / "a.xml", '<world><group file="./a.xml"/></world>')
    with pytest.raises(FormatError, match=r"include cycle: a\.xml -> a\.xml"):
        read_scene(a)
    write(tmp_path / "leaf.xml", '<world><group/></world>')
    d = write(tmp_path / "d.xml", '<world><group file="leaf.xml"/><group file="leaf.xml"/></world>')
    s = read_scene(d)
    assert len(s.groups) == 2 and s.files == [d, tmp_path / "leaf.xml"]


def test_missing_or_broken_include_is_an_error_at_the_including_element(tmp_path):
    main = write(tmp_path / "m.xml", '<world>\n<group>\n  <group file="nope.xml"/></group></world>')
    with pytest.raises(FormatError) as info:
        read_scene(main)
    assert str(info.value) == (f"{main}:3:3: included file 'nope.xml' not found (tried: "
                               f"{tmp_path / 'nope.xml'})")
    write(tmp_path / "bad.xml", "<world>\n<group></world>")
    write(tmp_path / "m2.xml", '<world><xmls><xml file="bad.xml"/></xmls></world>')
    with pytest.raises(FormatError) as info:
        read_scene(tmp_path / "m2.xml")
    assert str(info.value).startswith(f"{tmp_path / 'bad.xml'}:2:16: malformed XML")


def test_included_dtd_is_refused(tmp_path):
    write(tmp_path / "x.xml", XXE)
    main = write(tmp_path / "m.xml", '<world><group file="x.xml"/></world>')
    with pytest.raises(FormatError, match="DTDs and entities are not allowed"):
        read_scene(main)


# --------------------------------------------------------------------------- warnings, strict


def test_unknown_names_warn_once_each(caplog):
    text = ('<world>\n<foo/><group bar="1"><models><model file="a" FOO="1"/>\n'
            '<model file="b" foo="2"/></models><Foo/></group><foo/></world>')
    with caplog.at_level(logging.WARNING, logger="engine.io"):
        s = parse_scene(text, "u.xml")
    assert s.warnings[:4] == [
        "u.xml:2:1: unknown element <foo> in <world> (ignored)",
        'u.xml:2:14: unknown attribute "bar" on <group> (ignored)',
        "u.xml:3:35: unknown element <Foo> in <group> (ignored)",
        'u.xml:2:46: unknown attribute "FOO" on <model> (ignored)',  # children first, then each
    ]
    assert len(s.warnings) == 6        # plus no <window>, no <camera>
    assert [r.getMessage() for r in caplog.records] == s.warnings
    assert len(s.groups[0].models) == 2


def test_duplicates_and_stray_children_warn():
    s = scene('<group><transform><translate x="1"><point/></translate></transform><models>'
              '<model file="m"><texture file="a"/><texture file="b"/></model></models></group>')
    assert s.groups[0].models[0].texture.path == "a"
    assert [w.split(": ", 1)[1] for w in s.warnings] == [
        '<point> in <translate> (ignored: points need time="seconds")',
        "duplicate <texture> in <model> (only the first is used)",
    ]


@pytest.mark.parametrize("text, fragment", [
    ('<world><window width="1" height="1"/><camera><position/><lookAt/></camera>'
     '<group><models><model file="a" foo="1"/></models></group></world>',
     's.xml:1:106: unknown attribute "foo" on <model> (ignored) (strict mode)'),
    ("<world><window width='1' height='1'/></world>", "no <camera>"),
    ("<world><camera><position/><lookAt/></camera></world>", "no <window>"),
])
def test_strict_mode_turns_warnings_into_errors(text, fragment):
    parse_scene(text, "s.xml")                              # fine when not strict
    with pytest.raises(FormatError) as info:
        parse_scene(text, "s.xml", strict=True)
    assert fragment in str(info.value)


def test_strict_mode_accepts_a_clean_scene(tmp_path):
    path = write(tmp_path / "c.xml", HEAD + f"<group><transform><translate time='1'>{FOUR}"
                                            "</translate></transform></group></world>")
    assert read_scene(path, strict=True).warnings == []


# --------------------------------------------------------------------------- reference scenes


def test_every_reference_scene_parses(shared):
    paths = sorted((shared / "seed-tests" / "scenes").glob("*/*.xml"))
    paths += sorted((shared / "seed-project" / "scenes").glob("*.xml"))
    assert len(paths) >= 30
    kinds = set()
    for path in paths:
        s = read_scene(path, strict=True)
        assert s.camera is not None and s.groups, path
        kinds |= {light.kind for light in s.lights}
        kinds.add(s.camera.kind)
    assert kinds >= {"point", "directional", "spot", "orbital", "thirdperson"}


def test_teacher_scene_values(shared):
    s = read_scene(shared / "seed-tests" / "scenes" / "test_files_phase_4" / "test_4_5.xml")
    (spot,) = s.lights
    assert spot.kind == "spot" and spot.cutoff_deg == 10
    assert spot.position.tolist() == [0, 2, 4] and spot.direction.tolist() == [0, -2, -4]
    s = read_scene(shared / "seed-tests" / "scenes" / "test_files_phase_3" / "test_3_1.xml")
    kinds = [type(step) for g in _walk(s.groups) for step in g.steps]
    assert TimedRotate in kinds and CurveTranslate in kinds


def _walk(groups):
    for g in groups:
        yield g
        yield from _walk(g.children)


def test_solar_system_parses_fast(shared):
    path = shared / "seed-project" / "solar-system" / "scene.xml"
    s = read_scene(path, strict=True)                       # also warms the page cache
    # timed against libxml2's own parse of the same file, interleaved, so that a loaded CI
    # machine slows both: reading is about 5x the bare parse, a per-element regression 20x
    best = parse = float("inf")
    for _ in range(3):
        best = min(best, _timed(read_scene, path))
        parse = min(parse, _timed(etree.parse, str(path)))
    groups = list(_walk(s.groups))
    models = [m for g in groups for m in g.models]
    assert len(models) == 4016 and s.camera.kind == "free" and s.window == (1024, 768)
    curves = [st for g in groups for st in g.steps if isinstance(st, CurveTranslate)]
    assert len(curves) == 4014 and all(len(c.points) >= 4 for c in curves)
    sun = models[0]
    assert sun.name == "Sun" and sun.material.emissive == (1.0, 1.0, 1.0)
    assert sun.texture.base == path.parent
    # positions stay exact past line 65535, where libxml2's own line numbers drift
    lines = path.read_bytes().split(b"\n")
    for m in models[-50:]:
        assert lines[m.pos.line - 1][m.pos.column - 1:].startswith(b"<model"), m.pos
    assert best < 10 * parse, f"solar system took {best:.2f} s, {best / parse:.1f}x lxml's parse"


def _timed(fn, *args):
    start = time.perf_counter()
    fn(*args)
    return time.perf_counter() - start


# --------------------------------------------------------------------------- property

SMALL = ('<world><window width="64" height="48"/><camera type="free"><position x="1" y="2" z="3"/>'
         '<lookAt x="0" y="0" z="0"/><up y="1"/><projection fov="50" near="1" far="50"/></camera>'
         '<lights><light type="spot" posX="0" posY="3" posZ="0" dirX="0" dirY="-1" dirZ="0" '
         'cutoff="30"/></lights><group><transform><translate time="4" align="true">'
         '<point x="1" y="0" z="0"/><point x="0" y="0" z="1"/><point x="-1" y="0" z="0"/>'
         '<point x="0" y="0" z="-1"/></translate><rotate angle="30" x="0" y="1" z="0"/>'
         '<scale x="2" y="2" z="2"/></transform><models><model file="m.3d" name="M">'
         '<texture file="t.png"/><color><diffuse R="10" G="20" B="30"/><shininess value="3"/>'
         '</color></model></models><group><transform><rotate time="3" x="1" y="0" z="0" '
         'clockwise="1"/></transform></group></group></world>')
GARBAGE = st.one_of(
    st.sampled_from(["", " ", "0", "-1", "1e999", "nan", "inf", "true", "yes", "3abc", "1_0",
                     "0.0", "-0", "180", "thirdperson", "spot", "../../etc/passwd"]),
    st.text(alphabet=st.characters(blacklist_categories=("Cs", "Cc")), max_size=12),
)


@st.composite
def mutated(draw):
    root = etree.fromstring(SMALL)
    elements = list(root.iter())
    for _ in range(draw(st.integers(1, 4))):
        el = draw(st.sampled_from(elements))
        keys = list(el.keys())
        action = draw(st.sampled_from(["delete", "garbage", "remove", "rename"]))
        if action == "delete" and keys:
            del el.attrib[draw(st.sampled_from(keys))]
        elif action == "garbage" and keys:
            el.set(draw(st.sampled_from(keys)), draw(GARBAGE))
        elif action == "remove" and el.getparent() is not None:
            el.getparent().remove(el)
            elements = list(root.iter())
        elif action == "rename":
            el.tag = draw(st.sampled_from(["group", "point", "World", "foo", "model", "xml"]))
    data = etree.tostring(root)
    if draw(st.booleans()):
        data = data[:draw(st.integers(0, len(data)))]
    if draw(st.integers(0, 4)) == 0:
        at = draw(st.integers(0, max(0, len(data) - 1)))
        data = data[:at] + bytes([draw(st.integers(0, 255))]) + data[at + 1:]
    return data


@settings(max_examples=250, deadline=None)
@given(mutated(), st.booleans())
def test_random_mutations_end_in_scene_or_format_error(data, strict):
    try:
        result = parse_scene(data, os.path.join("nowhere", "m.xml"), strict=strict)
    except FormatError as exc:
        assert str(exc).startswith(os.path.join("nowhere", "m.xml"))
        return
    assert isinstance(result, SceneDesc)
    for g in _walk(result.groups):
        for step in g.steps:
            for arr in (getattr(step, "points", None), getattr(step, "offset", None)):
                assert arr is None or np.isfinite(arr).all()


def test_the_unmutated_small_scene_is_clean():
    s = parse_scene(SMALL, "m.xml", strict=True)
    assert s.window == (64, 48) and len(s.groups[0].steps) == 3
    assert s.groups[0].children[0].steps[0].clockwise is True


def test_nesting_past_libxml2s_limit_is_said_in_the_users_terms(tmp_path, capsys):
    from engine.cli import main

    path = tmp_path / "deep.xml"
    path.write_text("<world>" + "<group>" * 300 + "</group>" * 300 + "</world>")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "deep.xml:1:" in err[0], err
    assert "nested more than 256 deep" in err[0] and "XML_PARSE_HUGE" not in err[0]


def test_nesting_message_names_the_limit_not_a_parser_option(tmp_path):
    from engine.core.errors import FormatError
    from engine.io.xml_safe import parse_xml

    with pytest.raises(FormatError) as exc:
        parse_xml(b"<world>" + b"<group>" * 300 + b"</group>" * 300 + b"</world>", "deep.xml")
    assert "nested more than 256 deep" in str(exc.value)
    assert "XML_PARSE_HUGE" not in str(exc.value)


def test_a_directional_light_without_direction_lights_from_above(tmp_path):
    """The direction of a directional light points towards the light: the default (0, 1, 0)
    lights the scene from above (a spot's default, where it points, stays (0, -1, 0))."""
    from engine.io.scene_xml import read_scene

    path = tmp_path / "s.xml"
    path.write_text("<world><camera><position x='0' y='0' z='5'/><lookAt x='0' y='0' z='0'/>"
                    "</camera><lights><light/><light type='spot'/></lights></world>")
    sun, spot = read_scene(path).lights
    assert sun.kind == "directional" and sun.direction.tolist() == [0, 1, 0]
    assert spot.kind == "spot" and spot.direction.tolist() == [0, -1, 0]


# ----------------------------------------------------------- what other engines' scenes write

def _model_world(tmp_path, transform: str, times):
    """The world matrix of one model under ``transform`` at each of ``times``."""
    from engine.ecs.scene import load_scene
    from engine.io import write_3d
    from generator.registry import default_registry

    write_3d(tmp_path / "b.3d", default_registry().get("box")(length=0.1, divisions=1))
    path = tmp_path / f"s{abs(hash(transform))}.xml"
    path.write_text(f"{HEAD}<group><transform>{transform}</transform><models>"
                    '<model file="b.3d"/></models></group></world>')
    scene = load_scene(path)
    out = []
    for t in times:
        scene.update(float(t))
        out.append(scene.model_world(np.array([0]))[0].copy())
    return np.array(out), scene.warnings


def test_a_negative_time_runs_rotations_and_paths_backwards(tmp_path):
    times = np.linspace(0.0, 7.0, 15)
    back, _ = _model_world(tmp_path, '<rotate time="-3" x="0.3" y="1"/>', times)
    clockwise, _ = _model_world(tmp_path, '<rotate time="3" x="0.3" y="1" clockwise="true"/>',
                                times)
    assert np.allclose(back, clockwise, atol=1e-12)
    path = ('<translate time="{t}" align="true"><point x="2"/><point z="-1"/><point x="-2" y="1"/>'
            '<point z="3"/><point x="1" z="1"/></translate>')
    back, _ = _model_world(tmp_path, path.format(t=-5), times)
    ahead, _ = _model_world(tmp_path, path.format(t=5), -times)
    assert np.allclose(back[:, :3, 3], ahead[:, :3, 3], atol=1e-12)  # where it is: p(-t)
    assert np.allclose(back[:, :3, 0], -ahead[:, :3, 0], atol=1e-9)  # heading the other way
    assert not np.allclose(back[3], ahead[-4])


def test_a_scale_with_a_time_and_no_points_grows_then_holds(tmp_path):
    mats, _ = _model_world(tmp_path, '<scale time="4" x="2" y="3" z="0.5"/>',
                           [-1.0, 0.0, 1.0, 2.0, 4.0, 9.0])
    factors = np.stack([np.linalg.norm(m[:3, :3], axis=0) for m in mats])
    assert np.allclose(factors, [[0, 0, 0], [0, 0, 0], [0.5, 0.75, 0.125], [1, 1.5, 0.25],
                                 [2, 3, 0.5], [2, 3, 0.5]], atol=1e-12)
    from engine.io.scene_write import scene_text

    desc = scene('<group><transform><scale time="4" x="2" y="3" z="0.5"/></transform></group>')
    assert '<scale time="4" x="2" y="3" z="0.5"/>' in scene_text(desc)
    (step,) = parse_scene(scene_text(desc), "again.xml").groups[0].steps
    assert step.period == 4 and np.array_equal(step.target, [2, 3, 0.5])


def test_rotate_angle_zero_about_no_axis_is_the_identity_with_a_warning(tmp_path):
    mats, warnings = _model_world(tmp_path, '<rotate angle="0" x="0" y="0" z="0"/>'
                                            '<translate x="1"/>', [0.0])
    assert np.allclose(mats[0], [[1, 0, 0, 1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    assert len(warnings) == 1 and "angle 0 and axis (0, 0, 0): the identity" in warnings[0]
    with pytest.raises(FormatError, match="the identity"):
        parse_scene(f'{HEAD}<group><transform><rotate angle="0"/></transform></group></world>',
                    "s.xml", strict=True)


def test_texture_and_colour_written_after_a_self_closed_model_belong_to_it():
    """One scene lost 14 of 18 planets' textures this way: each is taken, one warning counts."""
    planets = "".join(f'<model file="p{i}.3d"/><texture file="p{i}.jpg"/>'
                      f'<color><diffuse R="{i}" G="0" B="0"/></color>' for i in range(14))
    s = scene(f"<group><models>{planets}</models></group>")
    models = s.groups[0].models
    assert [m.texture.path for m in models] == [f"p{i}.jpg" for i in range(14)]
    assert [round(m.material.diffuse[0] * 255) for m in models] == list(range(14))
    assert len(s.warnings) == 1
    assert "28 <texture>/<color> elements written after a self-closed <model/>" in s.warnings[0]
    with pytest.raises(FormatError, match="after a self-closed <model/>"):
        scene(f"<group><models>{planets}</models></group>", strict=True)
    # Nothing to belong to, or a model that has its own already: ignored with a warning.
    s = scene('<group><models><texture file="t.png"/><model file="m.3d"><texture file="a.png"/>'
              '</model><texture file="b.png"/></models></group>')
    assert s.groups[0].models[0].texture.path == "a.png"
    assert [w.split(": ", 1)[1] for w in s.warnings] == [
        "<texture> in <models> (ignored: no <model> before it)",
        "<texture> in <models> (ignored: its model has one already)"]


def test_colour_attributes_are_the_diffuse_colour():
    m = group('<models><model file="m.3d"><color r="255" g="0" b="51"/></model>'
              '<model file="n.3d" color="#FF8000"/><model file="o.3d"><color r="10">'
              '<diffuse R="20"/></color></model><model file="p.3d"/></models>').models
    assert m[0].material.diffuse == (1.0, 0.0, 0.2) and m[0].material.given
    assert m[1].material.diffuse == (1.0, 128 / 255, 0.0) and m[1].material.given
    assert m[2].material.diffuse[0] == 20 / 255  # a <diffuse> child wins over r g b
    assert not m[3].material.given
    for text in ("red", "#12345", "#12345g", "ff0000"):
        msg = error(f'<world>\n<group><models><model file="m.3d" color="{text}"/></models>'
                    "</group></world>")
        assert '<model> attribute "color" must be #rrggbb (hexadecimal)' in msg, msg


def test_an_included_file_says_both_what_it_dropped_and_its_loose_parts(tmp_path):
    write(tmp_path / "part.xml", '<world><lights><light/></lights><group><models>'
                                 '<model file="a.3d"/><texture file="a.png"/></models></group>'
                                 "</world>")
    s = read_scene(write(tmp_path / "m.xml", f'{HEAD}<group file="part.xml"/></world>'))
    assert s.groups[0].children[0].models[0].texture.path == "a.png"
    said = " | ".join(s.warnings)
    assert "dropped its <lights> (1 light)" in said
    assert "1 <texture>/<color> element written after a self-closed <model/>" in said
