"""The engine run window, headless: events dispatched to it, camera state, toggles, picking at
the right pixel, screenshots.  Skips without a GL context (fails in CI, like the gl tests)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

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
        probe = pyglet.window.Window(width=8, height=8, visible=False)
        probe.close()
    except Exception as exc:  # noqa: BLE001
        if os.environ.get("CI"):
            pytest.fail(f"no headless window in CI: {exc}")
        pytest.skip(f"no headless window here: {exc}")
    return cls


def ball_scene(folder, world: str):
    """A scene of ``world`` (XML) whose models are ball.3d, a 16 x 8 sphere, written there."""
    write_3d(folder / "ball.3d", default_registry().get("sphere")(radius=1, slices=16, stacks=8))
    (folder / "s.xml").write_text(world)
    return load_scene(folder / "s.xml")


@pytest.fixture
def scene(tmp_path):
    return ball_scene(tmp_path,
        "<world><window width='64' height='48'/><camera><position x='0' y='0' z='6'/>"
        "<lookAt x='0' y='0' z='0'/></camera><lights><light type='directional' dirX='0' "
        "dirY='0' dirZ='1'/></lights><group><transform><rotate time='4' x='0' y='1' z='0'/>"
        "</transform><models><model file='ball.3d' name='the ball'/></models></group></world>")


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


# ---------------------------------------------------------------------- keys never stick

def _symbols(key, names):
    return [getattr(key, n) for n in names if hasattr(key, n)]


def _held_cases():
    from engine.window.keys import HELD_KEYS

    return [(action, names) for action, physical in HELD_KEYS.items() for names in physical]


@pytest.mark.parametrize("action,names", _held_cases(),
                         ids=lambda v: v if isinstance(v, str) else "/".join(v))
def test_a_held_key_ends_whatever_symbol_it_is_released_as(window_class, scene, action, names):
    """Every held-key action, pressed under each symbol of its physical key (the shifted one
    with Shift down) and released under each other one, is over -- and so is its motion."""
    key = keys()
    win = open_window(window_class, scene, "soft", visible=False, panel=False)
    try:
        symbols = _symbols(key, names)
        for pressed in symbols:
            for released in symbols:
                win.dispatch_event("on_key_press", pressed, key.MOD_SHIFT if pressed != symbols[0]
                                   else 0)
                assert win.held == {action}
                win.dispatch_event("on_key_release", released, 0)
                assert win.held == set(), (pressed, released)
        win.dispatch_event("on_key_press", symbols[-1], key.MOD_SHIFT)
        for _ in range(10):
            win.step(1 / 60)
        win.dispatch_event("on_key_release", symbols[0], 0)  # e.g. PLUS pressed, EQUAL released
        for _ in range(240):  # the eased motion runs out
            win.step(1 / 60)
        camera = scene.camera
        still = camera.position.copy(), camera.look_at.copy()
        for _ in range(60):
            win.step(1 / 60)
        assert np.allclose(camera.position, still[0], atol=1e-9)
        assert np.allclose(camera.look_at, still[1], atol=1e-9)
    finally:
        win.close()


def test_losing_the_focus_ends_every_held_key(window_class, scene):
    from engine.window.keys import HELD_KEYS

    key = keys()
    win = open_window(window_class, scene, "soft", visible=False, panel=False)
    try:
        for physical in HELD_KEYS.values():
            for names in physical:
                win.dispatch_event("on_key_press", _symbols(key, names)[0], 0)
        assert win.held == set(HELD_KEYS)
        win.dispatch_event("on_deactivate")
        assert win.held == set()
    finally:
        win.close()


# ---------------------------------------------------------------------- the Menu panel

def _panel_or_skip():
    from engine.window.panel import available

    why = available()
    if why:
        if os.environ.get("CI"):
            pytest.fail(why)
        pytest.skip(why)


def _settle(win):
    """Draw a few frames: the auto-sized panel takes its size over the first two."""
    for _ in range(3):
        win.dispatch_event("on_draw")


def _click(win, label, at: float = 0.5):
    """Click a panel widget, ``at`` its width from the left and half way down, as the mouse
    would (motion, press, release, a frame after each)."""
    from pyglet.window import mouse

    x0, y0, x1, y1 = win.panel.rects[label]
    x, y = x0 + at * (x1 - x0), win.height - (y0 + y1) / 2  # imgui counts y down, pyglet up
    win.dispatch_event("on_mouse_motion", x, y, 0, 0)
    win.dispatch_event("on_draw")
    win.dispatch_event("on_mouse_press", x, y, mouse.LEFT, 0)
    win.dispatch_event("on_draw")
    win.dispatch_event("on_mouse_release", x, y, mouse.LEFT, 0)
    win.dispatch_event("on_draw")
    return int(x), int(y)


@pytest.fixture
def close_scene(tmp_path):
    """The ball seen from close up: it fills the window, so every click would pick it."""
    return ball_scene(tmp_path,
        "<world><window width='480' height='520'/><camera><position x='0' y='0' z='1.25'/>"
        "<lookAt x='0' y='0' z='0'/><projection fov='60' near='0.1' far='10'/></camera>"
        "<lights><light type='directional' dirX='0' dirY='0' dirZ='1'/></lights><group>"
        "<models><model file='ball.3d' name='the ball'/><model file='ball.3d' name='another'/>"
        "</models></group></world>")


@pytest.mark.parametrize("backend", ["gl", "soft"])
def test_panel_checkboxes_toggle_and_never_pick_through(window_class, close_scene, backend):
    _panel_or_skip()
    win = open_window(window_class, close_scene, backend, visible=False)
    try:
        _settle(win)
        assert win.panel is not None
        flags = {"back-face culling": lambda: win.options.cull_back, "axes": lambda: win.options.axes,
                 "bounding spheres": lambda: win.options.bounds,
                 "animation lines": lambda: win.options.curves,
                 "normals": lambda: win.options.normals,
                 "levels of detail": lambda: win.options.lod,
                 "fill polygons": lambda: win.filled()}  # last: wireframe leaves gaps
        if backend == "soft":  # the panel is the same; a soft frame of this size costs 0.3 s
            flags = {k: flags[k] for k in ("axes", "fill polygons")}
        for label, state in flags.items():
            before = state()
            x, y = _click(win, label)
            assert state() != before, label
            # the ball is under the checkbox, yet nothing was picked through the panel
            assert win._backend.read_ids()[win.height - 1 - y, x] != 0 or not win.filled()
            assert win.picked == ""
        x0, y0, x1, y1 = win.panel.rects["Menu"]
        right = win.width - 5  # beside the panel a click picks as always
        assert right > x1
        win.dispatch_event("on_mouse_motion", right, win.height // 2, 0, 0)
        win.dispatch_event("on_draw")
        win.dispatch_event("on_key_press", keys().F, 0)  # filled again
        win.dispatch_event("on_draw")
        win.dispatch_event("on_mouse_press", right, win.height // 2, 1, 0)
        assert win.picked in ("the ball", "another")
    finally:
        win.close()


def test_panel_lists_named_entities_and_a_click_selects(window_class, close_scene):
    _panel_or_skip()
    win = open_window(window_class, close_scene, "soft", visible=False)
    try:
        _settle(win)
        header = next(label for label in win.panel.rects if label.startswith("Entities"))
        _click(win, header)
        _settle(win)  # the panel grows to show the list
        _click(win, "entity:another")
        assert win.picked == "another" and win.selected == next(
            e for e, n in close_scene.name_of.items() if n == "another")
        assert "selected: another" in win.hud_text()
        _click(win, "filter")
        for char in "BAL":  # case does not matter
            win.dispatch_event("on_text", char)
        win.dispatch_event("on_draw")
        win.dispatch_event("on_draw")
        listed = {label for label in win.panel.rects if label.startswith("entity:")}
        assert listed == {"entity:the ball"}
        assert win.held == set()  # "A" typed into the filter walked nothing
    finally:
        win.close()


def test_typing_into_the_camera_field_moves_the_camera_and_never_flies_it(window_class,
                                                                            close_scene):
    _panel_or_skip()
    key = keys()
    win = open_window(window_class, close_scene, "soft", visible=False)
    try:
        _settle(win)
        _click(win, "position", at=0.1)  # into the x field, its text selected
        assert win.panel.wants_keyboard()
        start = close_scene.camera.position.copy()
        for char in "2.5":
            win.dispatch_event("on_text", char)
        win.dispatch_event("on_draw")
        for symbol in (key.LEFT, key.W, key.PLUS):  # camera keys, typed into a field
            win.dispatch_event("on_key_press", symbol, 0)
        for _ in range(30):
            win.step(1 / 60)
        assert win.held == set()
        for symbol in (key.LEFT, key.W, key.PLUS):
            win.dispatch_event("on_key_release", symbol, 0)
        win.dispatch_event("on_draw")
        win.dispatch_event("on_key_press", key.RETURN, 0)
        win.dispatch_event("on_draw")
        win.dispatch_event("on_key_release", key.RETURN, 0)
        win.dispatch_event("on_draw")
        # the field moved the camera; the keys typed into it flew nothing
        assert close_scene.camera.position == pytest.approx([2.5, start[1], start[2]])
    finally:
        win.close()


def test_u_hides_the_panel_and_f12_says_where_the_screenshot_went(window_class, close_scene,
                                                                   tmp_path, capsys):
    _panel_or_skip()
    key = keys()
    win = open_window(window_class, close_scene, "soft", visible=False, screenshots=tmp_path)
    try:
        win.dispatch_event("on_draw")
        with_panel = win._backend.read_color()  # the backend's frame has no overlay
        win.dispatch_event("on_key_press", key.F12, 0)
        shots = list(tmp_path.glob("screenshot_*.png"))
        assert len(shots) == 1
        err = capsys.readouterr().err
        assert f"screenshot saved to {shots[0].resolve()}" in err
        assert win.message.startswith("screenshot saved to")
        win.dispatch_event("on_key_press", key.U, 0)
        assert not win.show_hud
        win.dispatch_event("on_draw")
        assert np.array_equal(win._backend.read_color(), with_panel)
    finally:
        win.close()


def test_help_overlay_run_help_and_readme_list_the_same_keys():
    import subprocess
    import sys
    from pathlib import Path

    from engine.window.keys import BINDINGS, HELP

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    table = readme[readme.index("### The window"):readme.index("## From Python")]
    done = subprocess.run([sys.executable, "-m", "engine.cli", "run", "--help"],
                          capture_output=True, text=True, timeout=60,
                          env={k: v for k, v in os.environ.items() if k != "DISPLAY"})
    assert done.returncode == 0
    help_out = " ".join(done.stdout.split())
    for keys_label, what in BINDINGS:
        assert f"| {keys_label} | {what} |" in table, keys_label
        assert " ".join(f"{keys_label} {what}".split()) in help_out
        assert keys_label in HELP and what in HELP


def test_panel_modes_time_slider_pause_and_speed(window_class, close_scene):
    _panel_or_skip()
    win = open_window(window_class, close_scene, "gl", visible=False)
    try:
        _settle(win)
        for label, attr, choice in (("shading", "shading", "gouraud"),
                                    ("texture filter", "texture_filter", "nearest")):
            _click(win, label)
            _settle(win)  # the drop-down takes its place
            _click(win, f"{label}:{choice}")
            _settle(win)
            assert getattr(win.options, attr) == choice
        _click(win, "Time")
        _settle(win)
        _click(win, "pause")
        assert win.paused
        _click(win, "t (s)", at=0.2)  # the rect holds the slider and its label
        early = win.t
        _click(win, "t (s)", at=0.5)
        t = win.t
        assert 0.05 * win.panel.period < early < t < win.panel.period
        win.step(1.0)
        assert win.t == t  # paused
        _click(win, "pause")
        _click(win, "speed")
        _settle(win)
        _click(win, "speed:x4")
        assert win.time_scale == 4.0
        win.step(0.5)
        assert win.t == pytest.approx(t + 2.0)
    finally:
        win.close()


def test_the_panel_starts_after_the_first_frame(window_class, scene, monkeypatch):
    """Importing imgui and making the panel's font atlas is no part of the first frame: that
    frame draws the scene alone (no panel, no text HUD, whose label loads a font) and goes to
    the screen before the import; the panel is there from the second frame on."""
    _panel_or_skip()
    from engine.window import panel

    started = []
    monkeypatch.setattr(panel, "MenuPanel",
                        lambda win, real=panel.MenuPanel: started.append(win.frames_drawn)
                        or real(win))
    win = open_window(window_class, scene, "soft", visible=False)
    try:
        assert win.panel is None and started == []
        win.dispatch_event("on_draw")
        assert started == [] and win.panel is None  # the frame is swapped in before it
        win.dispatch_event("on_draw")
        assert started == [1] and win.panel is not None
        assert win._hud is None  # the text HUD was never made
        assert "Menu" in win.panel.rects  # drawn from frame 2 on
    finally:
        win.close()


def test_without_imgui_the_text_hud_says_how_to_get_the_panel(window_class, scene, monkeypatch):
    from engine.window import panel

    monkeypatch.setattr(panel, "available", lambda: "the Menu panel needs "
                        "imgui-bundle (pip install 'cg-scene-engine[panel]'): "
                        "ModuleNotFoundError: No module named 'imgui_bundle'")
    win = open_window(window_class, scene, "soft", visible=False)
    try:
        assert win.panel is None
        win.dispatch_event("on_draw")  # the first frame: the scene alone
        win.dispatch_event("on_draw")
        assert "for the Menu panel: pip install 'cg-scene-engine[panel]'" in win.hud_text()
        assert "entities drawn" in win.hud_text()
    finally:
        win.close()


def test_a_key_made_by_a_modifier_ends_when_released_as_another_symbol(window_class, scene):
    """A German '/' is Shift+7 and '[' is AltGr+8: released after the modifier, X reports 7 or
    8, symbols of no table; what was pressed with a modifier ends then."""
    key = keys()
    win = open_window(window_class, scene, "soft", visible=False, panel=False)
    try:
        win.dispatch_event("on_key_press", key.SLASH, key.MOD_SHIFT)
        win.dispatch_event("on_key_press", key.LEFT, 0)  # held without a modifier: stays
        win.dispatch_event("on_key_release", key._7, 0)
        assert win.held == {"left"}
        win.dispatch_event("on_key_press", key.BRACKETLEFT, key.MOD_ALT)
        win.dispatch_event("on_key_release", key._8, 0)
        assert win.held == {"left"}
    finally:
        win.close()


def test_f12_into_a_folder_that_cannot_be_written_is_said_not_fatal(window_class, scene,
                                                                     tmp_path, capsys):
    key = keys()
    win = open_window(window_class, scene, "soft", visible=False, panel=False,
                      screenshots=tmp_path / "missing")
    try:
        win.dispatch_event("on_draw")
        win.dispatch_event("on_key_press", key.F12, 0)
        assert win.message.startswith("no screenshot:") and "does not exist" in win.message
        assert "engine: no screenshot:" in capsys.readouterr().err
        win.screenshots = tmp_path
        first, second = win.screenshot(), win.screenshot()
        assert first != second and first.exists() and second.exists()  # same second, two files
    finally:
        win.close()


@pytest.mark.parametrize("signame", ["SIGINT", "SIGTERM"])
def test_a_signal_during_the_loop_ends_it_instead_of_raising_where_it_lands(signame):
    """A KeyboardInterrupt raised inside a ctypes call (ImGui's GL queries) came out as a
    ctypes.ArgumentError and a traceback; the loop's handler only records the signal and asks
    the loop to exit, and run() raises it once out."""
    import signal

    from engine.window.app import _signals_end_the_loop

    class App:
        exits = 0

        def exit(self):
            self.exits += 1

    app = App()
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with _signals_end_the_loop(app) as caught:
        signal.raise_signal(getattr(signal, signame))  # raises nothing here
        assert caught == [getattr(signal, signame)] and app.exits == 1
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def _window_pixels(win) -> np.ndarray:
    """The window's own framebuffer (what the panel drew into), top row first, RGB."""
    from pyglet import gl

    win.switch_to()
    w, h = win.get_framebuffer_size()
    data = (gl.GLubyte * (w * h * 4))()
    gl.glReadPixels(0, 0, w, h, gl.GL_RGBA, gl.GL_UNSIGNED_BYTE, data)
    return np.frombuffer(data, np.uint8).reshape(h, w, 4)[::-1, :, :3].copy()


@pytest.mark.parametrize("backend", ["gl", "soft"])
def test_the_panel_draws_over_the_frame_and_leaves_the_gl_state_as_it_was(window_class,
                                                                           close_scene,
                                                                           backend):
    """The panel's renderer (engine/window/imgui_draw.py) draws its window, text included,
    over the frame and nothing beside it; afterwards blending and the scissor test are off
    and the fill mode is the window's, for the scene, the HUD and the next frame."""
    _panel_or_skip()
    from pyglet import gl

    win = open_window(window_class, close_scene, backend, visible=False)
    try:
        _settle(win)
        frame = win._backend.read_color()  # the scene alone
        shown = _window_pixels(win)
        x0, y0, x1, y1 = (int(v) for v in win.panel.rects["Menu"])
        inside = np.zeros(shown.shape[:2], bool)
        inside[y0:y1, x0:x1] = True
        differs = np.abs(shown.astype(int) - frame.astype(int)).max(axis=2) > 24
        assert differs[inside].mean() > 0.5  # the panel's own background and widgets
        assert not differs[~inside].any()    # and nothing of it elsewhere
        assert (shown[inside].min(axis=1) > 200).sum() > 200  # its light text
        assert win._hud is None and win._help is None  # no text label made (nor its font)
        for flag in (gl.GL_BLEND, gl.GL_SCISSOR_TEST, gl.GL_DEPTH_TEST):
            assert not gl.glIsEnabled(flag), flag
        ctx = win.panel.renderer.ctx  # the window context's lines mode survives the panel,
        ctx.wireframe = True          # which draws itself filled
        win.dispatch_event("on_draw")
        mode = (gl.GLint * 2)()
        gl.glGetIntegerv(gl.GL_POLYGON_MODE, mode)
        assert mode[0] == gl.GL_LINE
        lines = np.abs(_window_pixels(win).astype(int)
                       - win._backend.read_color().astype(int)).max(axis=2) > 24
        assert lines[inside].mean() > 0.5  # the panel filled over the frame, not in lines
        ctx.wireframe = False
        assert win.check_gl("drawing the panel") is None
    finally:
        win.close()


def test_the_panels_input_maps_pyglets_keys_and_imports_no_pyopengl(tmp_path):
    """The panel takes pyglet's events itself (engine/window/imgui_input.py): letters, digits,
    function keys and the modifiers' sides map to ImGui's keys (a side's key holds its
    modifier too), and a window with the panel imports no PyOpenGL (0.2 s of its first
    frame, which imgui-bundle's pyglet backend cost)."""
    _panel_or_skip()
    from imgui_bundle import imgui

    from engine.window.imgui_input import key_table

    table, key = key_table(), keys()
    assert table[key.A] == (imgui.Key.a, None) and table[key._7] == (imgui.Key._7, None)
    assert table[key.F12] == (imgui.Key.f12, None)
    assert table[key.RETURN] == (imgui.Key.enter, None)
    assert table[key.LCTRL] == (imgui.Key.left_ctrl, imgui.Key.mod_ctrl)
    assert table[key.RSHIFT] == (imgui.Key.right_shift, imgui.Key.mod_shift)
    assert len(table) > 90
    script = ("import sys, pyglet\n"
              "pyglet.options['headless'] = True\n"
              "sys.path.insert(0, sys.argv[2])\n"
              "from pathlib import Path\n"
              "from tests.test_window import ball_scene\n"
              "from engine.window import make_window_class\n"
              "scene = ball_scene(Path(sys.argv[1]), \"<world><window width='64' height='48'/>"
              "<group><models><model file='ball.3d' name='b'/></models></group></world>\")\n"
              "win = make_window_class()(scene, 'soft', visible=False)\n"
              "win._enable_event_queue = False\n"
              "win.dispatch_event('on_draw')  # the first frame: then the panel starts\n"
              "win.dispatch_event('on_draw')\n"
              "assert win.panel is not None, win.panel_note\n"
              "print(sorted(m for m in sys.modules if m == 'OpenGL' or m.startswith('OpenGL.')))\n"
              "win.close()\n")
    root = str(Path(__file__).resolve().parents[1])
    done = subprocess.run([sys.executable, "-c", script, str(tmp_path), root],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]"
