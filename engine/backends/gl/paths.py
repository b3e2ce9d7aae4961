"""Path chunks on the GL backend: each level's strips uploaded once, drawn with one indirect call.

A PathDraw (engine.core.paths) names chunks, a level for each and one world-from-strip matrix per
loop.  Per frame only O(loops + chunks) crosses to the driver: the loops' clip-from-strip
matrices (float32, the camera taken out in float64 first) and one DrawArraysIndirect command per
drawn chunk, whose base instance picks its loop's matrix (a per-instance attribute).  One
``glMultiDrawArraysIndirect`` of line strips per level drawn.  Without GL 4.3 (indirect draws
with a base instance) the chunks are transformed on the CPU and drawn as plain segments.

moderngl (5.x) reads indirect commands with a 20-byte stride whether or not there is an index
buffer, so each DrawArraysIndirectCommand (count, instances, first, base instance) is followed
by one unused word.
"""

from __future__ import annotations

import numpy as np

from engine.core.frame import paths_clip_matrices

PATH_VERTEX = """
#version 330
in vec3 in_position;                    // relative to the loop's centre (PathLevels.points)
in vec4 c0; in vec4 c1; in vec4 c2; in vec4 c3;  // per loop: clip-from-strip, by columns
void main() { gl_Position = mat4(c0, c1, c2, c3) * vec4(in_position, 1.0); }
"""

PATH_FRAGMENT = """
#version 330
uniform vec3 color;
layout(location = 0) out vec4 out_color;
void main() { out_color = vec4(color, 1.0); }
"""

#: words per indirect command as moderngl reads them (see the module docstring)
_COMMAND_WORDS = 5


class PathStrips:
    def __init__(self, ctx):
        self.ctx = ctx
        self.indirect = ctx.version_code >= 430
        self._program = ctx.program(vertex_shader=PATH_VERTEX, fragment_shader=PATH_FRAGMENT)
        self._paths = None      # the PathLevels uploaded
        self._levels: dict = {}  # level -> (vertex buffer, vertex array)
        self._matrices = None    # per-loop instance buffer, rewritten each draw

    def _use(self, paths) -> None:
        """Forget another set's buffers; make this one's instance buffer."""
        if self._paths is paths:
            return
        self.release_buffers()
        self._paths = paths
        size = max(len(paths.loop_centre), 1) * 64
        self._matrices = self.ctx.buffer(reserve=size, dynamic=True)

    def _level(self, level: int):
        if level not in self._levels:
            points = self._paths.points(level).astype(np.float32)
            vbo = self.ctx.buffer(points.tobytes())
            vao = self.ctx.vertex_array(self._program, [
                (vbo, "3f", "in_position"),
                (self._matrices, "4f 4f 4f 4f/i", "c0", "c1", "c2", "c3")])
            self._levels[level] = (vbo, vao)
        return self._levels[level][1]

    def render(self, draw, frame, remap) -> bool:
        """Draw ``draw`` into the bound framebuffer; False when this GL cannot (no indirect
        draws), and the caller draws its world segments instead."""
        import moderngl

        if not self.indirect:
            return False
        if not len(draw):
            return True
        self._use(draw.paths)
        clip = paths_clip_matrices(frame, draw.frames, remap)       # (m, 4, 4) float32
        data = np.ascontiguousarray(clip.transpose(0, 2, 1))         # column-major
        if data.nbytes > self._matrices.size:
            self._matrices.orphan(data.nbytes)
        self._matrices.write(data.tobytes())
        self._program["color"].value = tuple(float(c) for c in draw.paths.color)
        for level in np.unique(draw.level).tolist():
            sel = np.flatnonzero(draw.level == level)
            chunks = draw.which[sel]
            commands = np.zeros((len(sel), _COMMAND_WORDS), np.uint32)
            commands[:, 0] = draw.paths.count[chunks, level]
            commands[:, 1] = 1
            commands[:, 2] = draw.paths.first[chunks, level]
            commands[:, 3] = draw.frame_of[sel]
            buffer = self.ctx.buffer(commands.tobytes())
            self._level(level).render_indirect(buffer, moderngl.LINE_STRIP, count=len(sel))
            buffer.release()
        return True

    def release_buffers(self) -> None:
        for vbo, vao in self._levels.values():
            vao.release()
            vbo.release()
        self._levels.clear()
        if self._matrices is not None:
            self._matrices.release()
            self._matrices = None
        self._paths = None

    def release(self) -> None:
        self.release_buffers()
        self._program.release()
