"""Camera controllers: the original's keys and speeds, smooth and frame-rate independent."""

from __future__ import annotations

import math

import numpy as np
import pytest

from engine.ecs.cameras import (
    FREE_SPEED, ORBIT_SPEED, SMOOTHING, FreeController, Inputs, OrbitalController,
    ThirdPersonController, controller_for,
)
from engine.ecs.components import Camera


def camera(kind="orbital", position=(10.0, 0.0, 0.0), look_at=(0.0, 0.0, 0.0)):
    return Camera(np.array(position, float), np.array(look_at, float), np.array([0, 1.0, 0]),
                  kind=kind)


def hold(controller, keys, seconds, fps):
    steps = int(round(seconds * fps))
    for _ in range(steps):
        controller.update(1.0 / fps, Inputs(set(keys)))


@pytest.mark.parametrize("make, keys, tolerance", [
    # one motion at a time is integrated in closed form: exact at any frame rate
    (lambda: OrbitalController(camera()), {"left", "up"}, 1e-9),
    (lambda: OrbitalController(camera()), {"zoom_in"}, 1e-9),
    (lambda: FreeController(camera("free")), {"w", "space"}, 1e-9),
    (lambda: ThirdPersonController(camera("thirdperson")), {"w", "d"}, 1e-9),
    # moving while turning follows a curve sampled once a frame: close, not exact
    (lambda: FreeController(camera("free")), {"w", "right", "space"}, 0.02),
    (lambda: ThirdPersonController(camera("thirdperson")), {"w", "d", "left"}, 0.02),
])
def test_frame_rate_independent(make, keys, tolerance):
    slow, fast = make(), make()
    start = np.array(slow.camera.position)
    hold(slow, keys, 1.0, 30)
    hold(fast, keys, 1.0, 240)
    hold(slow, set(), 0.5, 30)      # and the ease-out after release
    hold(fast, set(), 0.5, 240)
    scale = max(np.linalg.norm(fast.camera.position - start), 1.0) if tolerance > 1e-6 else 1.0
    assert np.linalg.norm(slow.camera.position - fast.camera.position) <= tolerance * scale
    assert np.linalg.norm(slow.camera.look_at - fast.camera.look_at) <= tolerance * scale


def test_orbit_eases_in_and_reaches_the_originals_speed():
    c = OrbitalController(camera())
    c.update(0.01, Inputs({"left"}))
    assert c.azimuth < ORBIT_SPEED * 0.01 * 0.1   # barely moving at first
    hold(c, {"left"}, 1.0, 120)
    before = c.azimuth
    c.update(0.1, Inputs({"left"}))
    assert (c.azimuth - before) == pytest.approx(ORBIT_SPEED * 0.1, rel=1e-3)  # full speed
    assert np.linalg.norm(c.camera.position) == pytest.approx(10.0)           # radius kept
    moving = c.azimuth
    hold(c, set(), 1.0, 120)                                                   # coasts, stops
    assert 0 < c.azimuth - moving < ORBIT_SPEED * SMOOTHING * 1.01


def test_orbit_directions_zoom_and_pole_clamp():
    c = OrbitalController(camera())
    hold(c, {"left"}, 0.3, 60)
    assert c.camera.position[2] > 0           # azimuth + goes from +X towards +Z
    c = OrbitalController(camera())
    hold(c, {"zoom_in"}, 2.0, 60)
    assert np.linalg.norm(c.camera.position) < 10.0 * math.exp(-0.8 * 1.5)
    c = OrbitalController(camera())
    hold(c, {"up"}, 5.0, 60)
    assert c.polar == pytest.approx(0.01)     # never over the pole
    c.update(0.0, Inputs(drag=(100, 0)))
    assert c.azimuth == pytest.approx(0.5)    # a 100-pixel drag: 0.5 rad


def test_free_camera_flies_forward_at_its_speed():
    c = FreeController(camera("free", position=(0, 0, 0), look_at=(0, 0, -1)))
    hold(c, {"w"}, 2.0, 60)
    travelled = -c.camera.position[2]
    assert travelled == pytest.approx(FREE_SPEED * (2.0 - SMOOTHING * (1 - math.exp(-2 / SMOOTHING))), rel=1e-6)
    assert np.allclose(c.camera.look_at - c.camera.position, [0, 0, -1])


def test_third_person_walks_the_player_and_keeps_it_facing_away():
    c = controller_for(camera("thirdperson", position=(0, 2, 10), look_at=(0, 0, 0)))
    assert isinstance(c, ThirdPersonController)
    hold(c, {"w"}, 3.0, 60)
    target = c.camera.look_at
    assert target[2] < -5.0 and abs(target[0]) < 1e-9 and target[1] == 0  # along the view
    assert np.linalg.norm(c.camera.position - target) == pytest.approx(np.sqrt(104))
    m = c.player_matrix()
    forward = m[:3, 2]
    view = target - c.camera.position
    assert np.dot(forward, view / np.linalg.norm(view)) > 0.9  # +Z away from the camera
    assert np.allclose(m[:3, 3], target)


def test_player_placement_composes_with_the_players_own_transform(tmp_path):
    """As the original: player world = translate(lookAt) rotate(heading) @ the player group's
    own steps (the thirdPerson scene scales and centres homer in them), timed steps included;
    a scene places its player at load, so a still render matches the window's first frame."""
    from engine.ecs import load_scene
    from engine.ecs.cameras import player_placement
    from engine.io import write_3d
    from generator.registry import default_registry

    write_3d(tmp_path / "b.3d", default_registry().get("sphere")(radius=1, slices=8, stacks=4))
    (tmp_path / "s.xml").write_text(
        "<world><camera type='thirdperson'><position x='3' y='2' z='3'/><lookAt x='1' y='0' "
        "z='-1'/><group><transform><scale x='2' y='2' z='2'/><translate x='0.5' y='0' z='0'/>"
        "<rotate time='4' x='0' y='1' z='0'/></transform><models><model file='b.3d' "
        "name='me'/></models></group></camera></world>")
    scene = load_scene(tmp_path / "s.xml")
    row = scene.arrays.row_of[scene.camera.player]
    own = np.diag([2.0, 2, 2, 1])
    own[0, 3] = 1.0                                  # scale 2 then translate 0.5: x + 1

    def spin(t):
        a = np.radians(360 * t / 4)
        r = np.eye(4)
        r[0, 0], r[0, 2], r[2, 0], r[2, 2] = np.cos(a), np.sin(a), -np.sin(a), np.cos(a)
        return r

    scene.update(1.0)
    placed = player_placement(scene.camera)
    assert np.allclose(placed[:3, 3], [1, 0, -1])
    assert np.allclose(scene.arrays.world[row], placed @ own @ spin(1.0))
    moved = placed.copy()
    moved[:3, 3] += [0, 0, 5]
    scene.set_player_matrix(moved)
    scene.update(2.0)
    assert np.allclose(scene.arrays.world[row], moved @ own @ spin(2.0))
