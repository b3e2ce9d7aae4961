"""Paths while the view moves (issue 16 part 1, gl/paths.py): with RenderOptions.progressive
(the window, engine bench) and LOD on, a view in motion leaves out the path chords whose sampled
pixels already show the path colour.  The picture stays within a few pixels of every chord
drawn; the first view, a still view, renders, full detail and the soft backend draw every
chord."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from engine.core.frame import RenderOptions
from engine.ecs import load_scene
from engine.ecs.frame import build_frame
from engine.io import write_3d
from engine.render.metrics import mae
from engine.render.offscreen import backend_for, render
from generator.registry import default_registry

W, H = 320, 240
MOVING = RenderOptions(axes=False, progressive=True)


@pytest.fixture(scope="module")
def belt(tmp_path_factory):
    """600 loops of nearly one radius seen at a low angle: a thin ring on the screen, each of
    its pixels on dozens of loops (the solar system's asteroid belts in small)."""
    folder = tmp_path_factory.mktemp("belt")
    write_3d(folder / "ball.3d", default_registry().get("sphere")(radius=1, slices=8,
                                                                   stacks=4))
    rng = np.random.default_rng(5)
    groups = []
    for k in range(600):
        r, y = rng.uniform(90, 100), rng.uniform(-2, 2)
        a = np.linspace(0, 2 * np.pi, 16, endpoint=False) + rng.uniform(0, 1)
        points = "".join(f'<point x="{r * np.cos(t):.5f}" y="{y:.5f}" z="{r * np.sin(t):.5f}"/>'
                         for t in a)
        groups.append(f'<group><transform><translate time="{30 + k % 7}" align="true">'
                      f'{points}</translate></transform>'
                      f'<models><model file="ball.3d"/></models></group>')
    (folder / "belt.xml").write_text(
        f'<world><window width="{W}" height="{H}"/><camera><position x="0" y="25" z="160"/>'
        '<lookAt x="0" y="0" z="0"/><projection fov="60" near="1" far="1000"/></camera>'
        '<lights><light type="point" posx="0" posy="50" posz="0"/></lights>'
        f'<group>{"".join(groups)}</group></world>')
    return folder / "belt.xml"


def _views(scene, options, turns):
    """A frame per camera turn (degrees about the look-at point; 0 keeps the view)."""
    from engine.bench import _orbit

    scene.aspect = W / H
    for k, turn in enumerate(turns):
        _orbit(scene.camera, turn)
        scene.update(0.1 * k)
        yield build_frame(scene, W, H, options)


def test_a_moving_view_leaves_out_lit_chords_and_stays_near_every_chord_drawn(belt, gl):
    scene = load_scene(belt)
    target = backend_for(scene, "gl", W, H)
    reference = backend_for(load_scene(belt), "gl", W, H)  # another scene's backend
    runs = []
    for k, frame in enumerate(_views(scene, MOVING, [0.0, 5.0, 5.0, 5.0])):
        assert frame.motion_paths
        target.draw(frame)
        runs.append(target.motion_frames)
        image = target.read_color()
        every_chord = dataclasses.replace(frame, motion_paths=False)
        reference._overlays = None  # no history: the first view, drawn in full
        reference.draw(every_chord)
        exact = reference.read_color()
        assert (exact > 200).all(axis=2).sum() > 5000  # the ring is there
        if k == 0:
            assert (image == exact).all()  # the first view: every chord
        else:
            assert mae(image, exact) <= 0.1
            assert (image != exact).any(axis=2).sum() <= 40
    assert runs == [0, 1, 2, 3]  # the first view drew every chord, the moving ones did not


def test_once_the_view_stays_every_chord_is_drawn_again(belt, gl):
    """The last moving frame's shortcut does not survive into the still picture."""
    scene = load_scene(belt)
    target = backend_for(scene, "gl", W, H)
    frames = list(_views(scene, MOVING, [0.0, 6.0, 6.0, 0.0, 0.0]))
    for frame in frames:
        target.draw(frame)
    assert target.motion_frames == 2 and target._last_keyed_as == "cached"
    still = target.read_color()
    reference = backend_for(load_scene(belt), "gl", W, H)
    reference.draw(dataclasses.replace(frames[-1], motion_paths=False))
    assert (still == reference.read_color()).all()


@pytest.mark.parametrize("options", [RenderOptions(axes=False),
                                     RenderOptions(axes=False, progressive=True, lod=False)],
                         ids=["render", "full detail"])
def test_renders_and_full_detail_draw_every_chord_in_motion_too(belt, gl, options):
    scene = load_scene(belt)
    target = backend_for(scene, "gl", W, H)
    for frame in _views(scene, options, [0.0, 5.0, 5.0]):
        assert not frame.motion_paths
        target.draw(frame)
    assert target.motion_frames == 0


def test_renders_are_the_same_whatever_came_before(belt, gl):
    """engine render's frames are functions of t: one after a moving camera's frames is the
    picture a fresh process makes."""
    scene = load_scene(belt)
    first = render(scene, 1.0, size=(W, H), backend=gl)
    target = backend_for(scene, "gl", W, H)
    for frame in _views(scene, RenderOptions(axes=False), [4.0, 4.0, -8.0]):
        target.draw(frame)
    assert (render(scene, 1.0, size=(W, H), backend=gl) == first).all()


def test_engine_bench_says_when_moving_frames_left_chords_out(belt, gl, capsys):
    from engine.cli import main

    for flags, said in (((), True), (("--no-lod",), False)):
        assert main(["bench", str(belt), "--backend", gl, "--size", f"{W}x{H}", "--frames",
                     "4", "--orbit", "2", *flags]) == 0
        out = capsys.readouterr().out
        assert ("chords already lit left out in 4 of 4 frames" in out) is said
    assert main(["bench", str(belt), "--backend", gl, "--size", f"{W}x{H}", "--frames",
                 "3"]) == 0  # a still camera: the cached picture, every chord
    assert "left out" not in capsys.readouterr().out


SOLAR = (Path(__file__).resolve().parents[2] / "shared" / "seed-project" / "solar-system"
         / "scene.xml")


@pytest.mark.skipif(not SOLAR.exists(), reason="needs ../shared (the seed project's solar system)")
def test_solar_system_in_motion_is_within_the_issues_bound_of_full_detail(gl):
    """Issue 16 part 1's picture criterion for the frames the window draws while the camera
    turns: MAE <= 0.5 against full detail at the same camera."""
    from engine.bench import _orbit

    scene = load_scene(SOLAR)
    t = scene.desc.start_time
    size = (512, 384)
    target = backend_for(scene, "gl", *size)
    scene.aspect = size[0] / size[1]
    options = RenderOptions(axes=scene.desc.axes, progressive=True)
    for turn in (0.0, 20.0, 0.5, 0.5):
        _orbit(scene.camera, turn)
        scene.update(t)
        target.draw(build_frame(scene, *size, options))
    moving = target.read_color()
    assert target.motion_frames == 3
    full = render(scene, t, size=size, backend=gl, options=RenderOptions(lod=False))
    assert mae(moving, full) <= 0.5
