"""Putting a frame on the window, and noticing when that fails.

gl draws in the window's own GL context and its frame is copied to the screen on the GPU; soft
(and gl in a headless pyglet window, which keeps its own EGL context) is read back and blitted
as an image.  After every frame the window's GL error flag is read: a window that fails to draw
must say so (``WindowGLError``), never show a black screen and exit 0.
"""

from __future__ import annotations

from engine.render.offscreen import render_frame

#: glGetError's codes, by name
GL_ERRORS = {0x0500: "GL_INVALID_ENUM", 0x0501: "GL_INVALID_VALUE",
             0x0502: "GL_INVALID_OPERATION", 0x0505: "GL_OUT_OF_MEMORY",
             0x0506: "GL_INVALID_FRAMEBUFFER_OPERATION"}


class WindowGLError(RuntimeError):
    """OpenGL reported an error while the window drew a frame."""


def window_context(window):
    """A moderngl context over the window's own GL context (gl draws there on a real display:
    mixing it with a separate EGL context in one thread is what breaks Mesa's dispatch).
    Raises whatever moderngl raises when that context cannot run the gl backend."""
    import moderngl

    window.switch_to()
    return moderngl.create_context(require=330)


def gl_error() -> str:
    """'' or the names of the errors pending in the current GL context (each read clears it)."""
    from pyglet import gl

    found = []
    for _ in range(8):  # a driver keeps at most one flag per error kind
        code = gl.glGetError()
        if code == 0:
            break
        found.append(GL_ERRORS.get(code, hex(code)))
    return ", ".join(found)


class FramePresenter:
    """Draws the scene's frame into the window (mixed into the pyglet window)."""

    ctx = None            # the window's moderngl context, when gl draws in it
    backend_name = "gl"
    _backend = None       # the backend that drew the last frame

    def draw_scene(self) -> None:
        import pyglet

        w, h = self.get_framebuffer_size()
        self._backend = render_frame(self.scene, self.t, (w, h), self.options,
                                     self.backend_name, self.ctx)
        if self.ctx is not None:  # gl in this window's context: copy on the GPU
            import moderngl

            self._backend.present(self.ctx.screen)
            self.ctx.screen.use()  # the HUD and the panel draw next, into the window
            self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
            self.ctx.viewport = (0, 0, w, h)
            return
        rgb = self._backend.read_color()  # top row first: a negative pitch says so
        self.switch_to()  # a headless gl backend drew in its own context
        pyglet.image.ImageData(w, h, "RGB", rgb.tobytes(), pitch=-3 * w).blit(
            0, 0, width=self.width, height=self.height)  # framebuffer pixels onto the window

    def check_gl(self, doing: str) -> None:
        """Raise WindowGLError when the window's GL context has an error flag set."""
        error = gl_error()
        if error:
            raise WindowGLError(f"OpenGL error in the window while {doing}: {error}")
