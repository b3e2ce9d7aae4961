"""The engine run window, headless: events dispatched to it, camera state, toggles, picking at
the right pixel, screenshots.  Skips without a GL context (fails in CI, like the gl tests)."""

from __future__ import annotations

import os

import numpy as np
import pytest

pyglet = pytest.importorskip("pyglet")
pyglet.options["headless"] = True  # before pyglet.window is imported: an EGL pbuffer window

from engine.io import write_3d  # noqa: E402
from engine.ecs import load_scene  # noqa: E402
from generator.registry import default_registry  # noqa: E402


@pytest.fixture(scope="module")
def window_class():
    try:
        from engine.window import make_window_class

        cls = make_window_class()
        probe = cls.__mro__[1](width=8, height=8, visible=False)
        probe.close()
    except Exception as exc:  # noqa: BLE001
        if os.environ.get("CI"):
            pytest.fail(f"no headless window in CI: {exc}")
        pytest.skip(f"no headless window here: {exc}")
    return cls


@pytest.fixture
def scene(tmp_path):
    write_3d(tmp_path / "ball.3d", default_registry().get("sphere")(radius=1, slices=16, stacks=8))
    (tmp_path / "s.xml").write_text(
        "<world><window width='64' height='48'/><camera><position x='0' y='0' z='6'/>"
        "<lookAt x='0' y='0' z='0'/></camera><lights><light type='directional' dirX='0' "
        "dirY='0' dirZ='1'/></lights><group><transform><rotate time='4' x='0' y='1' z='0'/>"
        "</transform><models><model file='ball.3d' name='the ball'/></models></group></world>")
    return load_scene(tmp_path / "s.xml")


def open_window(cls, *args, **kwargs):
    """A window that handles dispatched events at once (pyglet queues them by default until
    its own event loop runs)."""
    win = cls(*args, **kwargs)
    win._enable_event_queue = False
    return win


def keys():
    from pyglet.window import key

    return key


@pytest.mark.parametrize("backend", ["gl", "soft"])
def test_keys_move_the_camera_and_toggle_views(window_class, scene, backend, tmp_path):
    key = keys()
    win = open_window(window_class, scene, backend, visible=False, screenshots=tmp_path)
    try:
        start = scene.camera.position.copy()
        win.dispatch_event("on_key_press", key.LEFT, 0)
        for _ in range(30):
            win.step(1 / 60)
        win.dispatch_event("on_key_release", key.LEFT, 0)
        assert not np.allclose(scene.camera.position, start)
        assert np.linalg.norm(scene.camera.position) == pytest.approx(6.0)  # an orbit
        for symbol, check in ((key.X, lambda: not win.options.axes),
                              (key.C, lambda: not win.options.cull_back),
                              (key.F, lambda: win.options.polygon == "line"),
                              (key.P, lambda: win.paused),
                              (key.PERIOD, lambda: win.time_scale == 2.0),
                              (key.U, lambda: not win.show_hud)):
            win.dispatch_event("on_key_press", symbol, 0)
            assert check()
        t = win.t
        win.step(1.0)
        assert win.t == t  # paused
        win.dispatch_event("on_draw")
        shot = win.screenshot()
        assert shot.exists()
    finally:
        win.close()


@pytest.mark.parametrize("backend", ["gl", "soft"])
def test_click_picks_the_object_under_the_cursor(window_class, scene, backend):
    win = open_window(window_class, scene, backend, visible=False)
    try:
        win.dispatch_event("on_draw")
        w, h = win.get_framebuffer_size()
        ids = win._backend.read_ids()
        ys, xs = np.nonzero(ids)
        y_top = int(ys.min())  # the ball's topmost row, top-first
        x = int(xs[ys == y_top][0])
        # pyglet's y counts up from the bottom: the ball's top row is y = h - 1 - y_top
        win.dispatch_event("on_mouse_press", x, h - 1 - y_top, 1, 0)
        assert win.picked == "the ball"
        win.dispatch_event("on_mouse_press", x, h - y_top, 1, 0)  # one row above: empty
        assert win.picked == ""
        assert "entities drawn" in win.hud_text()
    finally:
        win.close()


@pytest.mark.parametrize("backend", ["gl", "soft"])
def test_g_and_t_switch_shading_and_texture_filter(window_class, scene, backend):
    """G: Phong <-> Gouraud, the picture changes (the ball's 8 stacks light differently per
    vertex) and the HUD says so; T cycles the texture filter back to where it started."""
    key = keys()
    win = open_window(window_class, scene, backend, visible=False)
    try:
        win.paused = True
        win.dispatch_event("on_draw")
        phong = win._backend.read_color().copy()
        win.dispatch_event("on_key_press", key.G, 0)
        assert win.options.shading == "gouraud" and "gouraud shading" in win.hud_text()
        win.dispatch_event("on_draw")
        gouraud = win._backend.read_color()
        assert np.abs(phong.astype(int) - gouraud).max() >= 5  # 0 if G did nothing
        win.dispatch_event("on_key_press", key.G, 0)
        assert win.options.shading == "phong" and "shading" not in win.hud_text()
        seen = []
        for _ in range(3):
            win.dispatch_event("on_key_press", key.T, 0)
            seen.append(win.options.texture_filter)
        assert seen == ["bilinear", "nearest", "trilinear"]
    finally:
        win.close()


def test_drag_orbits_and_wheel_zooms(window_class, scene):
    win = open_window(window_class, scene, "gl", visible=False)
    try:
        win.dispatch_event("on_mouse_drag", 10, 10, 40, 0, 1, 0)
        win.dispatch_event("on_mouse_scroll", 10, 10, 0, 2)
        win.step(1 / 60)
        assert np.linalg.norm(scene.camera.position) == pytest.approx(6.0 * np.exp(-0.2))
        assert scene.camera.position[2] < 6.0
    finally:
        win.close()


@pytest.mark.parametrize("backend", ["gl", "soft"])
def test_smoke_under_xvfb(tmp_path, scene, backend):
    import shutil
    import subprocess
    import sys

    if shutil.which("xvfb-run") is None:
        pytest.skip("xvfb-run is not installed")
    done = subprocess.run(["xvfb-run", "-a", sys.executable, "-m", "engine.cli", "run",
                           str(scene.path), "--backend", backend, "--quit-after", "1"],
                          capture_output=True, text=True, timeout=120,
                          env={k: v for k, v in os.environ.items() if k != "DISPLAY"})
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Traceback" not in done.stderr


def test_no_display_is_one_line_and_exit_2(scene):
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = subprocess.run([sys.executable, "-m", "engine.cli", "run", str(scene.path),
                           "--backend", "soft"], capture_output=True, text=True, timeout=120,
                          env=env)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "engine render" in done.stderr


_SCREEN_PROBE = """
import sys
import numpy as np
import pyglet
from engine.ecs import load_scene
from engine.window import make_window_class
win = make_window_class()(load_scene(sys.argv[1]), sys.argv[2])
win.show_hud = False
shots = []
for size in [None, (80, 60)]:  # as opened, then resized (one backend, made again at the size)
    if size:
        win.set_size(*size)
    for _ in range(2):
        win.switch_to(); win.dispatch_events(); win.on_draw(); win.flip()
    w, h = win.get_framebuffer_size()
    win.switch_to()
    shot = pyglet.image.get_buffer_manager().get_color_buffer().get_image_data()
    screen = np.frombuffer(shot.get_data("RGB", 3 * w), np.uint8).reshape(h, w, 3)[::-1]
    shots += [screen, win._backend.read_color()]
assert len(win.scene._backends) == 1, win.scene._backends
np.savez(sys.argv[3], *shots)
"""


@pytest.mark.parametrize("backend", ["gl", "soft"])
def test_window_screen_shows_the_rendered_frame_under_xvfb(tmp_path, scene, backend):
    """On a real (virtual) display the frame reaches the window: for gl as a GPU copy in the
    window's context, for soft as a blitted image; the screen equals the backend's colour, also
    after a resize (which replaces the backend, the window's context kept)."""
    import shutil
    import subprocess
    import sys

    if shutil.which("xvfb-run") is None:
        pytest.skip("xvfb-run is not installed")
    probe = tmp_path / "probe.py"
    probe.write_text(_SCREEN_PROBE)
    done = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 640x480x24", sys.executable,
                           str(probe), str(scene.path), backend, str(tmp_path / "shots.npz")],
                          capture_output=True, text=True, timeout=120,
                          env={k: v for k, v in os.environ.items() if k != "DISPLAY"})
    assert done.returncode == 0, done.stderr[-2000:]
    shots = np.load(tmp_path / "shots.npz")
    screen, frame, resized_screen, resized_frame = (shots[f"arr_{i}"] for i in range(4))
    assert screen.shape == frame.shape == (48, 64, 3)
    assert frame[24, 32].max() > 50  # the lit ball is there
    assert np.array_equal(screen, frame)
    assert resized_screen.shape == resized_frame.shape == (60, 80, 3)
    assert resized_frame[30, 40].max() > 50 and np.array_equal(resized_screen, resized_frame)
