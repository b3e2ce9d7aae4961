"""``engine run``: a pyglet window that animates a scene, flies its camera and shows a HUD.

Frames are drawn by the chosen backend offscreen: gl in the window's own GL context, its frame
copied to the screen on the GPU; soft in numpy (and gl in a headless pyglet window, which keeps
its own EGL context), read back and blitted by pyglet as an image.  pyglet's HUD text goes on
top.  Keys (also in ``HELP``): the
original's camera keys (arrows, ``[`` and ``/`` to zoom, WASD, Space, Shift), plus mouse drag
and wheel, and the toggles below.  Input is plain events, so tests dispatch them to a headless
window (``pyglet.options["headless"] = True``) and read the camera and the pixels back.
"""

from __future__ import annotations

import time
from pathlib import Path


from engine.core.frame import SHADING_MODES, TEXTURE_FILTERS, RenderOptions
from engine.ecs.cameras import Inputs, controller_for
from engine.render.offscreen import render_frame, save_image

HELP = """\
arrows  orbit / look        [ /  zoom in / out        W A S D  move    Space Shift  up / down
mouse   drag to orbit, wheel to zoom, click to pick an object
F fill/wireframe   C back-face culling   X axes   L curves   B bounding spheres   N normals
O levels of detail on/off   G Phong/Gouraud shading   T texture filter (trilinear/bilinear/nearest)
P pause   , .  slower / faster time   U  HUD on/off   F1 or H  this help   F12 screenshot"""

_TIME_SCALES = (0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0)


def _next(choices: tuple, current):
    """The choice after ``current``, round the end: a key that cycles a mode."""
    return choices[(choices.index(current) + 1) % len(choices)]


def _key_names():
    from pyglet.window import key

    return {key.UP: "up", key.DOWN: "down", key.LEFT: "left", key.RIGHT: "right",
            key.W: "w", key.A: "a", key.S: "s", key.D: "d", key.SPACE: "space",
            key.LSHIFT: "shift", key.RSHIFT: "shift", key.BRACKETLEFT: "zoom_in",
            key.SLASH: "zoom_out", key.PLUS: "zoom_in", key.MINUS: "zoom_out"}


def make_window_class():
    """The pyglet Window subclass (built on demand: importing pyglet opens the display)."""
    import pyglet
    from pyglet.window import key

    class SceneWindow(pyglet.window.Window):
        def __init__(self, scene, backend: str = "gl", visible: bool = True,
                     screenshots: Path | None = None, options: RenderOptions | None = None):
            width, height = scene.window
            super().__init__(width=width, height=height, resizable=True, visible=visible,
                             caption=f"{scene.path} (F1: help)")
            self.scene, self.backend_name = scene, backend
            # On a real display the gl backend draws in this window's GL context (mixing it with a
            # separate EGL context in one thread crashes Mesa's dispatch); a headless pyglet
            # window (an EGL pbuffer) leaves the backend its own standalone context.
            self.ctx = None
            if backend == "gl" and not pyglet.options.get("headless", False):
                import moderngl

                self.switch_to()
                self.ctx = moderngl.create_context()
            self.options = options or RenderOptions()
            self.controller = controller_for(scene.camera)
            self.held: set[str] = set()
            self.drag, self.wheel = [0.0, 0.0], 0.0
            self.t, self.paused, self.scale_index = 0.0, False, _TIME_SCALES.index(1.0)
            self.show_hud, self.show_help = True, False
            self.picked = ""
            self.screenshots = screenshots or Path(".")
            self._frames, self._fps_clock, self.fps = 0, time.perf_counter(), 0.0
            self._backend = None
            self._keys = _key_names()
            self.hud = pyglet.text.Label("", x=8, y=8, font_size=11, multiline=True, width=900,
                                         anchor_y="bottom")
            self.help = pyglet.text.Label(HELP, x=8, y=height - 8, font_size=10, multiline=True,
                                          width=900, anchor_y="top")

        # ----------------------------------------------------------- time and input

        @property
        def time_scale(self) -> float:
            return _TIME_SCALES[self.scale_index]

        def step(self, dt: float) -> None:
            """Advance the camera and the scene clock by dt seconds of real time."""
            self.controller.update(dt, Inputs(set(self.held), tuple(self.drag), self.wheel))
            self.drag, self.wheel = [0.0, 0.0], 0.0
            if self.scene.camera.kind == "thirdperson":
                self.scene.set_player_matrix(self.controller.player_matrix())
            if not self.paused:
                self.t += dt * self.time_scale

        def on_key_press(self, symbol, modifiers):
            name = self._keys.get(symbol)
            if name is not None:
                self.held.add(name)
                return
            o = self.options
            toggles = {key.F: lambda: setattr(o, "polygon", "line" if self._filled() else "fill"),
                       key.C: lambda: setattr(o, "cull_back", not o.cull_back),
                       key.X: lambda: setattr(o, "axes", not o.axes),
                       key.L: lambda: setattr(o, "curves", not o.curves),
                       key.B: lambda: setattr(o, "bounds", not o.bounds),
                       key.N: lambda: setattr(o, "normals", not o.normals),
                       key.O: lambda: setattr(o, "lod", not o.lod),
                       key.G: lambda: setattr(o, "shading", _next(SHADING_MODES, o.shading)),
                       key.T: lambda: setattr(o, "texture_filter",
                                              _next(TEXTURE_FILTERS, o.texture_filter)),
                       key.P: lambda: setattr(self, "paused", not self.paused),
                       key.COMMA: lambda: setattr(self, "scale_index", max(0, self.scale_index - 1)),
                       key.PERIOD: lambda: setattr(self, "scale_index",
                                                   min(len(_TIME_SCALES) - 1, self.scale_index + 1)),
                       key.U: lambda: setattr(self, "show_hud", not self.show_hud),
                       key.F1: lambda: setattr(self, "show_help", not self.show_help),
                       key.H: lambda: setattr(self, "show_help", not self.show_help),
                       key.F12: self.screenshot}
            action = toggles.get(symbol)
            if action is not None:
                action()
            elif symbol == key.ESCAPE:
                self.close()

        def on_key_release(self, symbol, modifiers):
            self.held.discard(self._keys.get(symbol))

        def on_mouse_drag(self, x, y, dx, dy, buttons, modifiers):
            self.drag[0] += dx
            self.drag[1] -= dy  # pyglet's y goes up; drags are in screen terms

        def on_mouse_scroll(self, x, y, scroll_x, scroll_y):
            self.wheel += scroll_y

        def on_mouse_press(self, x, y, button, modifiers):
            """Pick: pyglet's (x, y) has y up from the bottom; the id buffer is top row first,
            so the row is height - 1 - y (the original read height - y, one row off)."""
            if self._backend is None:
                return
            w, h = self.get_framebuffer_size()
            hit = self.scene.pick(int(x), int(h - 1 - y), self._backend.read_ids())
            self.picked = hit.name if hit is not None else ""

        def _filled(self) -> bool:
            o = self.options
            return o.polygon == "fill" or (o.polygon == "auto" and bool(self.scene.lights()))

        # ----------------------------------------------------------- drawing

        def draw_scene(self) -> None:
            w, h = self.get_framebuffer_size()
            self._backend = render_frame(self.scene, self.t, (w, h), self.options,
                                         self.backend_name, self.ctx)
            if self.ctx is not None:  # gl in this window's context: copy on the GPU
                import moderngl

                self._backend.present(self.ctx.screen)
                self.ctx.screen.use()  # pyglet's HUD draws next, into the window
                self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
                self.ctx.viewport = (0, 0, w, h)
                return
            rgb = self._backend.read_color()  # top row first: a negative pitch says so
            self.switch_to()  # the gl backend drew in its own context
            pyglet.image.ImageData(w, h, "RGB", rgb.tobytes(), pitch=-3 * w).blit(0, 0)

        def on_draw(self):
            self.clear()
            self.draw_scene()
            self._frames += 1
            now = time.perf_counter()
            if now - self._fps_clock >= 1.0:
                self.fps = self._frames / (now - self._fps_clock)
                self._frames, self._fps_clock = 0, now
            if self.show_hud:
                self.hud.text = self.hud_text()
                self.hud.draw()
            if self.show_help:
                self.help.y = self.get_size()[1] - 8
                self.help.draw()

        def hud_text(self) -> str:
            s = self.scene
            lines = [f"FPS {self.fps:.0f}   {s.drawn_models}/{s.total_models} entities drawn   "
                     f"backend {self._backend.name if self._backend else self.backend_name}   "
                     f"t = {self.t:.1f} s x{self.time_scale:g}{'  (paused)' if self.paused else ''}"]
            o, default = self.options, RenderOptions()
            if (o.shading, o.texture_filter) != (default.shading, default.texture_filter):
                lines.append(f"{o.shading} shading, {o.texture_filter} textures")
            if self.picked:
                lines.append(f"selected: {self.picked}")
            return "\n".join(lines)

        def screenshot(self) -> Path:
            """Save the last frame (without the HUD) as a PNG; returns its path."""
            path = self.screenshots / f"screenshot_{time.strftime('%Y%m%d_%H%M%S')}.png"
            if self._backend is not None:
                save_image(self._backend.read_color(), path)
            return path

    return SceneWindow


def run(scene, backend: str = "gl", quit_after: float | None = None,
        options: RenderOptions | None = None) -> None:
    """Open the window and run until it is closed (or for ``quit_after`` seconds), starting
    with ``options`` (the keys toggle them)."""
    import pyglet

    window = make_window_class()(scene, backend, options=options)
    pyglet.clock.schedule_interval(window.step, 1 / 120)
    if quit_after is not None:
        pyglet.clock.schedule_once(lambda dt: window.close(), quit_after)
    pyglet.app.run()
