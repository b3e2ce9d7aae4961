"""The pyglet window of ``engine run``, put together from its parts, and its event loop.

Each part reads on its own: ``view`` (options, clock, selection, one method per toggle),
``input`` (keys, mouse, picking), ``present`` (the frame onto the window, GL errors),
``hud`` (text overlays) and ``panel`` (the Dear ImGui Menu).  The class is built on demand
because importing pyglet.window opens the display.
"""

from __future__ import annotations

import contextlib
import signal
import statistics
import sys
import time
from pathlib import Path

from engine.core.console import process_seconds
from engine.core.errors import BackendError, EngineError, Terminated
from engine.core.frame import RenderOptions
from engine.ecs.cameras import controller_for
from engine.render.offscreen import save_image
from engine.window import panel as menu
from engine.window.hud import TextOverlays
from engine.window.input import InputHandler
from engine.window.present import FramePresenter, WindowGLError, gl_error, window_context
from engine.window.view import ViewState


@contextlib.contextmanager
def _signals_end_the_loop(app):
    """Ctrl-C and SIGTERM end the event loop instead of raising where the main thread happens
    to be: inside a ctypes call (ImGui's GL state queries, pyglet's) the KeyboardInterrupt came
    out as a ctypes.ArgumentError and a traceback.  Yields the list the caught signal lands in;
    the caller raises it once the loop is out.  Off the main thread (tests) nothing changes."""
    caught: list[int] = []

    def end(signum, frame):
        caught.append(signum)
        app.exit()

    previous = {}
    for signum in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(ValueError):
            previous[signum] = signal.signal(signum, end)
    try:
        yield caught
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def _choose_backend(window, requested: str, headless: bool) -> tuple[str, object, str]:
    """(backend name, the window's moderngl context or None, what was chosen and why).

    On a display gl draws in the window's own context, so that context is what decides whether
    gl can run -- not a separate EGL probe.  A headless pyglet window (tests) leaves gl its own
    standalone EGL context."""
    from engine.backends import choose

    if requested not in ("auto", "gl") or headless:  # soft, a plugin's, or no display
        cls, why = choose(requested)
        return cls.name, None, why
    try:
        ctx = window_context(window)
    except Exception as exc:  # noqa: BLE001 - the driver's refusal, said in one line
        reason = f"the window's OpenGL context cannot run gl ({type(exc).__name__}: {exc})"
        if requested == "gl":
            raise WindowGLError(reason) from None
        return "soft", None, f"using the soft backend: {reason}"
    renderer = ctx.info.get("GL_RENDERER", "unknown renderer")
    version = ctx.info.get("GL_VERSION", "")
    return "gl", ctx, f"using the gl backend in the window's OpenGL context ({renderer}, {version})"


def make_window_class():
    """The pyglet Window subclass (built on demand: importing pyglet opens the display)."""
    import moderngl
    import pyglet

    # no hidden "shadow" window and GL context made when pyglet.window is imported: the
    # scene's window has the one context everything here uses (20-50 ms to the first frame;
    # the import itself is 90 ms shorter, but the window's own context then costs more)
    pyglet.options["shadow_window"] = False
    from pyglet.window import key

    class SceneWindow(InputHandler, FramePresenter, TextOverlays, ViewState,
                      pyglet.window.Window):
        def __init__(self, scene, backend: str = "gl", visible: bool = True,
                     screenshots: Path | None = None, options: RenderOptions | None = None,
                     t: float = 0.0, paused: bool = False, size: tuple[int, int] | None = None,
                     panel: bool = True):
            width, height = size or scene.window
            super().__init__(width=width, height=height, resizable=True, visible=visible,
                             caption=f"{scene.path} (F1: help)")
            try:
                self._set_up(scene, backend, screenshots, options, t, paused, panel)
            except BaseException:
                super().close()  # a window that cannot start does not stay open
                raise

        def _set_up(self, scene, backend, screenshots, options, t, paused, panel) -> None:
            headless = bool(pyglet.options.get("headless", False))
            self.requested = backend
            self.backend_name, self.ctx, self.backend_note = _choose_backend(self, backend,
                                                                             headless)
            self.init_view(scene, options, t, paused)
            self.init_input(key, controller_for(scene.camera))
            self.screenshots = screenshots or Path(".")
            self.fps, self.frames_drawn, self.fps_samples = 0.0, 0, []
            self._frames, self._fps_clock, self._shots = 0, time.perf_counter(), 0
            self.panel, self.panel_note = None, ""
            self._panel_due = panel  # started once the first frame is shown (_start_panel)
            self._first_said = False  # --print-fps's first-frame line
            self.init_overlays("")
            gl_error()  # set-up's own flags are not the first frame's fault

        def _start_panel(self) -> None:
            """The Menu panel, started before the second frame is drawn: importing imgui and
            making its font atlas (0.1-0.2 s) is nothing the first frame needs, which shows
            neither the panel nor the text HUD -- and the first frame is on the screen by
            then (started after drawing it, the swap that shows it waited for the import).
            Without imgui, or when it fails, the text HUD says how to get it, and stderr
            why."""
            self._panel_due = False
            hint = menu.available()
            if not hint:
                try:
                    self.panel = menu.MenuPanel(self)
                except Exception as exc:  # noqa: BLE001 - the text HUD instead, said why
                    hint = f"the Menu panel failed to start ({type(exc).__name__}: {exc})"
            if hint:
                self.panel_hint, self.panel_note = menu.INSTALL_HINT, hint
                print(f"engine: {hint.split(': ')[0]}; showing the text HUD", file=sys.stderr)
            gl_error()  # its set-up's flags are not the next frame's fault

        def backend_label(self) -> str:
            return self._backend.name if self._backend is not None else self.backend_name

        def on_draw(self):
            self.switch_to()
            if self._panel_due and self.frames_drawn:
                self._start_panel()
            self.clear()
            try:
                self.draw_scene()
                self.check_gl("drawing the scene")
            except (WindowGLError, BackendError, moderngl.Error) as exc:
                if not (self.requested == "auto" and self.backend_name == "gl"
                        and self.frames_drawn == 0):
                    if isinstance(exc, WindowGLError):
                        raise
                    raise WindowGLError(f"the gl backend failed in the window: {exc}") from None
                for cached in [k for k in self.scene._backends if k[0] == "gl"]:
                    with contextlib.suppress(Exception):
                        self.scene._backends.pop(cached).close()
                self.backend_name, self.ctx = "soft", None  # the first frame: fall back
                self.backend_note = f"using the soft backend: {exc}"
                print(f"engine: {self.backend_note}", file=sys.stderr)
                self.clear()
                self.draw_scene()
                self.check_gl("drawing the scene with the soft backend")
            self.frames_drawn += 1
            self._count_frame()
            if self.panel is not None:  # hidden, it still takes its events (nothing queues up)
                self.panel.draw(self.fps, self.backend_label(), self.message,
                                shown=self.show_hud)
            self.draw_text_overlays(with_hud=self.show_hud and self.panel is None
                                    and not self._panel_due)
            self.check_gl("drawing the HUD")

        def flip(self):
            super().flip()
            if self.frames_drawn == 1 and self.print_fps and not self._first_said:
                self._first_said = True
                pyglet.gl.glFinish()  # shown: drawn and swapped, not only queued
                age = process_seconds()
                if age is not None:
                    print(f"first frame {age:.2f} s after the process started", flush=True)

        def _count_frame(self) -> None:
            """The FPS counter: frames over each second of wall time."""
            self._frames += 1
            now = time.perf_counter()
            if now - self._fps_clock >= 1.0:
                self.fps = self._frames / (now - self._fps_clock)
                self.fps_samples.append(self.fps)
                self._frames, self._fps_clock = 0, now
                if self.print_fps:
                    print(f"fps {self.fps:.1f}", flush=True)

        print_fps = False
        frames_drawn, _first_said = 0, False  # until _set_up (a platform may swap before it)

        def screenshot(self) -> Path | None:
            """Save the last frame (without the HUD) as a PNG, and say where; returns its path
            (None before the first frame)."""
            if self._backend is None:
                return None
            self._shots += 1  # two in one second do not overwrite each other
            path = self.screenshots / (f"screenshot_{time.strftime('%Y%m%d_%H%M%S')}_"
                                       f"{self._shots}.png")
            try:
                save_image(self._backend.read_color(), path)
            except EngineError as exc:  # an unwritable folder: said, the session goes on
                self.say(f"no screenshot: {exc}")
                print(f"engine: no screenshot: {exc}", file=sys.stderr)
                return None
            self.say(f"screenshot saved to {path}")
            print(f"engine: screenshot saved to {path.resolve()}", file=sys.stderr)
            return path

        def close(self):
            """Close the panel and the scene's backends (one may hold this window's context, or
            a standalone one of its own), then the window, whatever fails on the way."""
            try:
                self.switch_to()
                if getattr(self, "panel", None) is not None:
                    panel, self.panel = self.panel, None
                    panel.close()
                backends = getattr(getattr(self, "scene", None), "_backends", {})
                while backends:
                    with contextlib.suppress(Exception):
                        backends.popitem()[1].close()
                self._backend = None
            finally:
                super().close()

    return SceneWindow


def run(scene, backend: str = "gl", quit_after: float | None = None,
        options: RenderOptions | None = None, t: float = 0.0, paused: bool = False,
        size: tuple[int, int] | None = None, print_fps: bool = False, panel: bool = True,
        vsync: bool = False) -> dict:
    """Open the window and run until it is closed (or for ``quit_after`` seconds), starting
    with ``options`` (the keys toggle them).  Says on stderr which backend runs and why.
    Returns {'backend', 'frames', 'seconds', 'fps_median'}; raises WindowGLError when the window cannot
    draw."""
    import pyglet

    window = make_window_class()(scene, backend, options=options, t=t, paused=paused,
                                 size=size, panel=panel)
    window.set_vsync(vsync)
    window.print_fps = print_fps
    print(f"engine: {window.backend_note}", file=sys.stderr)
    pyglet.clock.schedule(window.step)  # every frame: motion as smooth as the frame rate
    def quit(dt):
        window.close()

    if quit_after is not None:
        pyglet.clock.schedule_once(quit, quit_after)
    try:
        with _signals_end_the_loop(pyglet.app) as caught:
            pyglet.app.run(interval=0 if not vsync else 1 / 60)
        if caught:
            raise Terminated() if caught[0] == signal.SIGTERM else KeyboardInterrupt()
    except BaseException:
        window.close()
        raise
    finally:
        pyglet.clock.unschedule(window.step)
        pyglet.clock.unschedule(quit)
    samples = window.fps_samples
    return {"backend": window.backend_label(), "frames": window.frames_drawn,
            "seconds": len(samples),
            "fps_median": statistics.median(samples) if samples else None}
