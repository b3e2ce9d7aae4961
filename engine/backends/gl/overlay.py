"""Overlay lines for the GL backend: keyed line sets and path draws stay uploaded, and their
pixels stay drawn while the view stays.

A Lines or PathDraw with a ``key`` promises unchanged segments (FrameData docs).  Line sets are
uploaded once, relative to their anchor (Lines.anchor, as the soft backend transforms them; a
set the camera is too close to for that is uploaded camera-relative for each redraw instead);
keyed sets and path draws are drawn into a private colour + depth target (the paths' depth in an
image of its own, gl/paths.py); while the view, projection, camera position, viewport and path
levels stay the same, that target is reused.  After the triangles, one full-screen pass writes
the target's pixels whose depth passes the frame's depth test (as the lines themselves would,
ties included, since they were rasterized with the same transform) -- the picture of drawing
the segments again, for the price of a screen of texel fetches.  The target is drawn once a view
has stayed for a second frame; a view that is new (a camera in motion, a single render), or keyed
sets that are light (CACHE_SEGMENTS), are drawn straight into the frame instead: a target
redrawn every frame, or a screen of fragments for a few segments, would cost more than it
saves.  A camera in motion (:attr:`LineSets.moving`: not the first view, not the frame
before's camera) lets PathRaster leave out chords already lit, where the frame allows it
(gl/paths.py).

Lines without a key are uploaded and drawn each frame, after the triangles; path draws go
through PathRaster (gl/paths.py), last in a frame.
"""

from __future__ import annotations

import numpy as np

from engine.core.frame import Lines, lines_clip_matrix


COMPOSITE_VERTEX = """
#version 330
void main() {  // one triangle covering the viewport
    vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
    gl_Position = vec4(2.0 * p - 1.0, 0.0, 1.0);
}
"""

COMPOSITE_FRAGMENT = """
#version 330
uniform sampler2D line_color;
uniform sampler2D line_depth;
uniform usampler2D path_depth;  // float bits (gl/paths.py)
layout(location = 0) out vec4 out_color;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    float d = %(nearer)s(texelFetch(line_depth, p, 0).r,
                      uintBitsToFloat(texelFetch(path_depth, p, 0).r));
    if (%(empty)s) discard;  // no segment here
    gl_FragDepth = d;
    out_color = texelFetch(line_color, p, 0);
}
"""


#: Keyed sets with fewer segments than this are drawn straight into every frame: the composite
#: pass costs a screen of fragments (3-4 ms at 512x512 on llvmpipe, for the axes' 3 segments).
CACHE_SEGMENTS = 20_000


def _segments(keyed, paths) -> int:
    return (sum(len(lines.colors) for lines in keyed)
            + sum(int((d.paths.count[d.which, d.level] - 1).sum()) for d in paths))


class LineSets:
    def __init__(self, ctx, width: int, height: int, program, depth):
        self.ctx, self.program, self.depth = ctx, program, depth  # depth: gl.depth convention
        self._composite = ctx.program(vertex_shader=COMPOSITE_VERTEX,
                                      fragment_shader=COMPOSITE_FRAGMENT % {
                                          "empty": depth.empty,
                                          "nearer": "max" if depth.clear == 0.0 else "min"})
        self._composite["line_color"].value = 0
        self._composite["line_depth"].value = 1
        self._composite["path_depth"].value = 2
        self._quad = ctx.vertex_array(self._composite, [])
        self.width, self.height = width, height
        self._uploaded: dict = {}   # key -> (vbo, vao, origin)
        self._target = None         # (framebuffer, colour, depth, path depth), on first use
        self._state = None          # what the target's pixels were drawn for
        self._previous = None       # the state of the frame before (drawn either way)
        self.moving = False         # the last draw_keyed's view was in motion
        from engine.backends.gl.paths import PathRaster

        self.paths = PathRaster(ctx, depth)

    def _upload(self, lines, anchor):
        """Buffers of positions relative to ``anchor`` and of colours, their vertex array."""
        points = np.empty((len(lines.points), 3), np.float32)
        np.subtract(lines.points, anchor, out=points, casting="same_kind")
        colors = np.repeat(lines.colors.astype(np.float32), 2, axis=0)
        vbo, cbo = self.ctx.buffer(points), self.ctx.buffer(colors)
        vao = self.ctx.vertex_array(self.program, [(vbo, "3f", "in_position"),
                                                   (cbo, "3f", "in_color")])
        return (vbo, cbo), vao, anchor

    def _render(self, vao, frame, anchor: np.ndarray) -> None:
        import moderngl

        matrix = lines_clip_matrix(frame, anchor, self.depth.matrix)
        self.program["view_projection"].write(matrix.T.tobytes())
        vao.render(moderngl.LINES)

    def draw_keyed(self, keyed, keyed_paths, frame) -> str:
        """Bring the cached target up to date for the keyed line sets and path draws and this
        view: "cached" (composite it after the triangles), "direct" (the view keeps moving:
        call :meth:`draw_direct` after the triangles) or "" (nothing keyed)."""
        import moderngl

        if not keyed and not keyed_paths:
            self._previous, self.moving = None, False
            return ""
        camera = (frame.view.tobytes(), frame.projection.tobytes(),
                  frame.camera_position.tobytes())
        state = (tuple(lines.key for lines in keyed),
                 tuple((d.key, d.which.tobytes(), d.level.tobytes()) for d in keyed_paths),
                 camera, tuple(frame.clear_color))
        if state == self._state:
            return "cached"
        still = state == self._previous  # this view was the frame before's too
        #: the camera is in motion: not the first view, and not the frame before's camera
        self.moving = self._previous is not None and camera != self._previous[2]
        self._previous = state
        keys = set(state[0])
        for key in [k for k in self._uploaded if k not in keys]:  # sets no longer drawn
            self._free(*self._uploaded.pop(key))
        if not still or _segments(keyed, keyed_paths) < CACHE_SEGMENTS:
            self._state = None  # the target no longer holds this view
            return "direct"
        if self._target is None:
            colour = self.ctx.texture((self.width, self.height), 4)
            depth = self.ctx.depth_texture((self.width, self.height))
            self.depth.prepare(depth, self.width, self.height)
            depth.compare_func = ""  # read as values, not as a shadow comparison
            path_depth = self.ctx.texture((self.width, self.height), 1, dtype="u4")
            path_depth.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self._target = (self.ctx.framebuffer([colour], depth), colour, depth, path_depth)
        fbo, colour, depth, path_depth = self._target
        fbo.use()
        self.ctx.viewport = (0, 0, self.width, self.height)
        fbo.clear(*frame.clear_color, 1.0, depth=self.depth.clear)
        self.paths.clear_depth(path_depth)
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.disable(moderngl.CULL_FACE)
        self.ctx.depth_func = self.depth.func
        self.draw_direct(keyed, frame)
        if self.draw_paths(keyed_paths, frame, fbo, colour, depth):
            self.paths.depth(keyed_paths, frame, self.depth.matrix, path_depth)
        self._state = state
        return "cached"

    def draw_direct(self, keyed, frame) -> None:
        """Keyed line sets (kept uploaded) into the bound framebuffer."""
        for lines in keyed:
            anchor, own = lines.anchor(frame.camera_position)
            if not own:  # the camera is close: camera-relative, for this redraw only
                self.draw_unkeyed(lines, frame)
                continue
            if lines.key not in self._uploaded:
                self._uploaded[lines.key] = self._upload(lines, anchor)
            _, vao, anchor = self._uploaded[lines.key]
            self._render(vao, frame, anchor)

    def draw_paths(self, draws, frame, fbo, color, depth, moving: bool = False) -> bool:
        """Path draws into ``fbo`` (its ``color`` and ``depth`` textures), depth-tested
        against what it holds: by the compute passes (True; ``moving``: PathRaster.render's),
        or without compute shaders as world segments drawn as lines (False: the segments'
        depth went into ``depth``)."""
        if self.paths.render(draws, frame, self.depth.matrix, color, depth, moving):
            return True
        for draw in draws:
            start, end = draw.world_segments()
            pts = np.empty((2 * len(start), 3))
            pts[0::2], pts[1::2] = start, end
            colors = np.broadcast_to(np.asarray(draw.paths.color), (len(start), 3))
            fbo.use()
            self.draw_unkeyed(Lines(pts, colors), frame)
        return False

    def composite(self, fbo) -> None:
        """Into ``fbo`` (colour + depth, depth test on): the cached segments' pixels."""
        import moderngl

        fbo.use()
        self.ctx.viewport = (0, 0, self.width, self.height)
        self.ctx.disable(moderngl.CULL_FACE)
        self._target[1].use(0)
        self._target[2].use(1)
        self._target[3].use(2)
        self._quad.render(moderngl.TRIANGLES, vertices=3)

    def draw_unkeyed(self, lines, frame) -> None:
        """Segments that may change from frame to frame: uploaded, drawn, freed."""
        buffers, vao, anchor = self._upload(lines, lines.anchor(frame.camera_position)[0])
        self._render(vao, frame, anchor)
        self._free(buffers, vao, anchor)

    @staticmethod
    def _free(buffers, vao, anchor=None) -> None:
        vao.release()
        for buffer in buffers:
            buffer.release()

    def release(self) -> None:
        self.paths.release()
        self._quad.release()
        self._composite.release()
        for uploaded in self._uploaded.values():
            self._free(*uploaded)
        self._uploaded.clear()
        if self._target is not None:
            for obj in self._target:
                obj.release()
            self._target, self._state = None, None
