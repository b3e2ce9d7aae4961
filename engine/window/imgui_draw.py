"""Dear ImGui's draw lists drawn through moderngl, for the Menu panel.

imgui-bundle's own pyglet renderer draws through PyOpenGL: a frame of the Menu panel cost 0.9 ms
of Python (about twenty glGet queries to save and restore the GL state, then a PyOpenGL call of
several microseconds for every buffer, texture, scissor box and draw), and on llvmpipe another
1-1.5 ms of fragments (bilinear font sampling over the whole translucent panel): test_4_3 at
512x512 ran at 110-140 FPS with the panel against 180-230 without (issue 16, part 2); and
importing PyOpenGL took 0.2 s of the window's first frame.

This renderer (with engine/window/imgui_input.py for the window's events) does without it:

- the window's moderngl context (the gl backend's, or one made over the window's own context
  for soft), whose state after the panel is set back to what the window uses (blend and the
  scissor test off, the fill mode it had) instead of being queried;
- each draw list's vertices and indices written straight from ImGui's memory into two buffers
  that grow when needed;
- ImGui's textures (the font atlas) made, grown and freed as ImGui asks (its
  RendererHasTextures protocol), and sampled NEAREST: ImGui places glyphs on whole pixels, and
  with no lines or round corners baked into the atlas (its flags, set here) nothing samples
  between texels, so the pixels are those of bilinear sampling at a quarter of the texel reads
  (LINEAR again on a display that scales the framebuffer, where glyph texels are enlarged).
"""

from __future__ import annotations

import ctypes

import moderngl
from imgui_bundle import imgui

from engine.window.imgui_input import PygletInput

_VERTEX = """
#version 330
uniform mat4 ProjMtx;
in vec2 Position;
in vec2 UV;
in vec4 Color;
out vec2 Frag_UV;
out vec4 Frag_Color;
void main() {
    Frag_UV = UV;
    Frag_Color = Color;
    gl_Position = ProjMtx * vec4(Position.xy, 0.0, 1.0);
}
"""

_FRAGMENT = """
#version 330
uniform sampler2D Texture;
in vec2 Frag_UV;
in vec4 Frag_Color;
out vec4 Out_Color;
void main() {
    Out_Color = Frag_Color * texture(Texture, Frag_UV.st);
}
"""


def _memory(address: int, size: int):
    """ImGui's ``size`` bytes at ``address`` as a buffer moderngl can read (no copy)."""
    return (ctypes.c_char * size).from_address(address)


class ModernglRenderer:
    """Draws ImGui's draw data into ``ctx``'s default framebuffer each ``render``, and feeds
    ImGui the window's input (``PygletInput``)."""

    def __init__(self, window, ctx: moderngl.Context):
        if not imgui.get_current_context():
            raise RuntimeError("no current ImGui context (imgui.create_context() first)")
        self.ctx = ctx
        self.io = imgui.get_io()
        self._textures: dict[int, moderngl.Texture] = {}
        self._filter = (moderngl.NEAREST, moderngl.NEAREST)  # LINEAR on a scaled display
        atlas = self.io.fonts  # nothing baked that is sampled between texels
        atlas.flags |= (imgui.ImFontAtlasFlags_.no_baked_lines
                        | imgui.ImFontAtlasFlags_.no_baked_round_corners)
        self._create_device_objects()
        self.io.backend_flags |= imgui.BackendFlags_.renderer_has_textures
        largest = int(ctx.info.get("GL_MAX_TEXTURE_SIZE", 0) or 4096)
        platform = imgui.get_platform_io()
        platform.renderer_texture_max_width = platform.renderer_texture_max_height = largest
        self.input = PygletInput(window)

    def shutdown(self) -> None:
        """Free ImGui's textures (as ImGui is told) and the GL objects; stop taking input."""
        for tex in imgui.get_platform_io().textures:
            if tex.ref_count == 1:
                tex.status = imgui.ImTextureStatus.want_destroy
                self._update_texture(tex)
        self.io.backend_flags &= ~imgui.BackendFlags_.renderer_has_textures
        self._invalidate_device_objects()
        self.input.detach()

    # ------------------------------------------------------------ device objects

    def _create_device_objects(self) -> None:
        ctx = self.ctx
        self._program = ctx.program(vertex_shader=_VERTEX, fragment_shader=_FRAGMENT)
        self._program["Texture"].value = 0
        self._vertices = ctx.buffer(reserve=64 * 1024, dynamic=True)
        self._indices = ctx.buffer(reserve=16 * 1024, dynamic=True)
        pos, uv, col = (imgui.VERTEX_BUFFER_POS_OFFSET, imgui.VERTEX_BUFFER_UV_OFFSET,
                        imgui.VERTEX_BUFFER_COL_OFFSET)
        assert (pos, uv, col, imgui.VERTEX_SIZE) == (0, 8, 16, 20), "ImDrawVert changed"
        self._vao = ctx.vertex_array(
            self._program, [(self._vertices, "2f 2f 4f1", "Position", "UV", "Color")],
            index_buffer=self._indices, index_element_size=imgui.INDEX_SIZE)

    def _invalidate_device_objects(self) -> None:
        for thing in (self._vao, self._vertices, self._indices, self._program,
                      *self._textures.values()):  # those ImGui still held, too
            thing.release()
        self._textures.clear()

    @staticmethod
    def _ensure(buffer: moderngl.Buffer, size: int) -> None:
        """Grow ``buffer`` to hold ``size`` bytes (doubling; the same GL buffer, so the vertex
        array that names it stays valid)."""
        if buffer.size < size:
            buffer.orphan(max(size, 2 * buffer.size))

    # ------------------------------------------------------------ textures

    def _update_textures(self) -> None:
        for tex in imgui.get_platform_io().textures:
            if tex.status != imgui.ImTextureStatus.ok:
                self._update_texture(tex)

    def _update_texture(self, tex) -> None:
        """ImGui's texture requests (the font atlas: made once, grown when new glyphs are
        baked), as the GL3 backend answers them."""
        status = tex.status
        if status == imgui.ImTextureStatus.want_create:
            assert tex.format == imgui.ImTextureFormat.rgba32
            pixels = tex.get_pixels_array()
            texture = self.ctx.texture((tex.width, tex.height), 4, pixels.tobytes())
            texture.filter = self._filter
            texture.repeat_x = texture.repeat_y = False
            self._textures[texture.glo] = texture
            tex.set_tex_id(texture.glo)
            tex.status = imgui.ImTextureStatus.ok
        elif status == imgui.ImTextureStatus.want_updates:
            texture = self._textures[tex.tex_id]
            rows = tex.get_pixels_array().reshape(tex.height, tex.width, 4)
            for r in tex.updates:
                block = rows[r.y:r.y + r.h, r.x:r.x + r.w]
                texture.write(block.tobytes(), viewport=(r.x, r.y, r.w, r.h))
            tex.status = imgui.ImTextureStatus.ok
        elif status == imgui.ImTextureStatus.want_destroy:
            texture = self._textures.pop(tex.tex_id, None)
            if texture is not None:
                texture.release()
            tex.set_tex_id(0)
            tex.status = imgui.ImTextureStatus.destroyed

    # ------------------------------------------------------------ a frame

    def render(self, draw_data) -> None:
        io = self.io
        width, height = io.display_size
        scale = io.display_framebuffer_scale
        fb_width, fb_height = int(width * scale[0]), int(height * scale[1])
        self._update_textures()
        if fb_width <= 0 or fb_height <= 0 or not draw_data.cmd_lists:
            self.input.update_cursor()
            return
        draw_data.scale_clip_rects(scale)
        wanted = ((moderngl.NEAREST,) * 2 if (scale[0], scale[1]) == (1.0, 1.0)
                  else (moderngl.LINEAR,) * 2)  # glyph texels enlarged: smooth them
        if wanted != self._filter:
            self._filter = wanted
            for texture in self._textures.values():
                texture.filter = wanted
        ctx = self.ctx
        wireframe = ctx.wireframe
        ctx.screen.use()
        ctx.enable_only(moderngl.BLEND)  # no depth test, no culling
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        ctx.blend_equation = moderngl.FUNC_ADD
        ctx.wireframe = False
        ctx.viewport = (0, 0, fb_width, fb_height)
        self._program["ProjMtx"].write(_ortho(width, height))
        index_size, vertex_size = imgui.INDEX_SIZE, imgui.VERTEX_SIZE
        textures, bound = self._textures, None
        try:
            for commands in draw_data.cmd_lists:
                vertices = commands.vtx_buffer.size() * vertex_size
                indices = commands.idx_buffer.size() * index_size
                if not vertices or not indices:
                    continue
                self._ensure(self._vertices, vertices)
                self._ensure(self._indices, indices)
                self._vertices.write(_memory(commands.vtx_buffer.data_address(), vertices))
                self._indices.write(_memory(commands.idx_buffer.data_address(), indices))
                vao = self._vao
                for command in commands.cmd_buffer:
                    texture = textures.get(command.tex_ref.get_tex_id())
                    if texture is not None and texture is not bound:
                        texture.use(0)
                        bound = texture
                    x0, y0, x1, y1 = command.clip_rect
                    if x1 <= x0 or y1 <= y0:
                        continue
                    ctx.scissor = (int(x0), int(fb_height - y1), int(x1 - x0), int(y1 - y0))
                    vao.render(moderngl.TRIANGLES, vertices=command.elem_count,
                               first=command.idx_offset)
        finally:
            ctx.scissor = None  # moderngl's record of the window's framebuffer: whole again
            _scissor_off()  # and the test off: moderngl's whole is the size it first saw
            ctx.disable(moderngl.BLEND)
            ctx.wireframe = wireframe
        self.input.update_cursor()


def _scissor_off() -> None:
    """GL_SCISSOR_TEST off in the current context (pyglet's blit of a soft frame and its text
    draw next, and neither sets a scissor box)."""
    from pyglet import gl

    gl.glDisable(gl.GL_SCISSOR_TEST)


def context_over_window() -> moderngl.Context:
    """A moderngl context over the current window's GL context, for a window whose frames
    soft draws (gl's window context is the backend's).  moderngl's own loader finds the
    current context, GLX on a display or a headless pyglet window's EGL (glcontext's EGL
    backend cannot attach to one); the context is built as ``moderngl.init_context`` builds
    it but not made moderngl's default context for the rest of the process, which would
    outlive this window (tests open many, each with its own GL context)."""
    from collections import deque

    try:
        from _moderngl import DefaultLoader
        from moderngl import mgl
    except ImportError:  # a moderngl without its own loader: glcontext's, as the gl window's
        return moderngl.create_context(require=330)

    ctx = moderngl.Context.__new__(moderngl.Context)
    ctx.mglo, ctx.version_code = mgl.create_context(context=DefaultLoader())
    ctx._info = ctx._extensions = ctx.extra = ctx._gc_mode = None
    ctx._objects = deque()
    ctx._screen = ctx.detect_framebuffer(0)
    ctx.fbo = ctx.detect_framebuffer()
    ctx.mglo.fbo = ctx.fbo.mglo
    return ctx


def _ortho(width: float, height: float) -> bytes:
    """The column-major float32 projection of ImGui's pixels (top left origin) to clip space."""
    import numpy as np

    return np.array([2.0 / width, 0, 0, 0, 0, -2.0 / height, 0, 0, 0, 0, -1.0, 0,
                     -1.0, 1.0, 0, 1.0], dtype=np.float32).tobytes()
