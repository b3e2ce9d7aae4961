"""The OpenGL backend (moderngl), headless through EGL or with the window's context.

The same contract and equations as the soft backend: FrameData in; colour, depth and entity ids
out, top row first.  Each (mesh, texture) batch is one instanced draw: per-instance model and
cofactor matrices, material and entity id in a buffer.  Model matrices are made relative to the
camera in float64 before the float32 upload, so large worlds keep their precision.  Shaders are
compiled once per variant (the light kinds, texturing, shading model and the rest: shaders.py);
each texture's filter is set when FrameData.texture_filter changes.
"""

from __future__ import annotations

import numpy as np

from engine.backends.base import Backend
from engine.backends.gl import context as gl_context
from engine.backends.gl import depth as gl_depth
from engine.backends.gl import shaders
from engine.backends.gl.instances import InstanceBuffers
from engine.backends.gl.submit import FLUSH_TRIANGLES, Submitter, is_cpu_driver
from engine.backends.gl.overlay import LineSets
from engine.backends.gl.system import upload_levels
from engine.core.depth import depth_projection
from engine.core.errors import BackendError
from engine.core.frame import BOUNDS_COLOR, FrameData, great_circles, lines_clip_matrix
from engine.core.mesh import draw_order
from engine.core.mipmaps import mip_levels

_CONTEXT_ERROR = None


def _levels_of(textures) -> list:
    """Every texture's mip levels (engine.core.mipmaps), two textures at a time: numpy's
    array passes release the GIL, and the solar system's twelve textures take 0.2 s alone."""
    if len(textures) < 2:
        return [mip_levels(image) for image in textures]
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(2, thread_name_prefix="mipmaps") as pool:
        return list(pool.map(mip_levels, textures))


def _float32(values) -> np.ndarray:
    """float64 to float32 without overflow: beyond float32's range a light 1e308 away is as
    far as 3e38 away (and numpy's cast would warn and make it infinite)."""
    top = np.finfo(np.float32).max
    return np.clip(values, -top, top).astype(np.float32)


def _shines(materials: np.ndarray) -> bool:
    """Whether any material row has a specular highlight (a specular colour and a positive
    shininess; without either the term is exactly zero, and its pow is left out)."""
    return bool(((materials[:, 6:9] != 0).any(axis=1) & (materials[:, 12] > 0)).any())


#: a material row's fields (FrameData.Batch.materials) as the shaded programs' uniforms
_MATERIAL = (("k_diffuse", 0, 3), ("k_ambient", 3, 6), ("k_specular", 6, 9),
             ("k_emissive", 9, 12), ("k_shininess", 12, 13))


def _material_uniforms(program, material: np.ndarray) -> None:
    """One material for the whole batch (the ``shared`` programs), where the program uses it
    (an unlit one reads only some of it)."""
    data = material.astype(np.float32)
    for name, lo, hi in _MATERIAL:
        uniform = program.get(name, None)
        if uniform is not None:
            uniform.write(data[lo:hi].tobytes())


class GLBackend(Backend):
    name = "gl"

    @classmethod
    def availability(cls) -> tuple[bool, str]:
        global _CONTEXT_ERROR
        try:
            import moderngl  # noqa: F401
        except ImportError as exc:
            return False, f"moderngl is not installed ({exc})"
        if _CONTEXT_ERROR is None:
            _CONTEXT_ERROR = gl_context.probe()
        return (not _CONTEXT_ERROR), _CONTEXT_ERROR

    def __init__(self, width: int, height: int, context=None):
        super().__init__(width, height)
        self._own_context = context is None
        self.ctx = context or gl_context.take_probed() or gl_context.create_context()
        ctx = self.ctx
        with ctx:  # a probed context is not current
            largest = int(ctx.info.get("GL_MAX_TEXTURE_SIZE", 0) or 0)
        if largest and max(width, height) > largest:
            if self._own_context:
                gl_context.release_context(ctx)
            raise BackendError(f"{width}x{height} is larger than this OpenGL's largest "
                               f"framebuffer side ({largest}); use a smaller --size or the "
                               "soft backend")
        with ctx:  # current for the raw GL calls of the depth set-up (a window's may not be)
            self._color = ctx.texture((width, height), 4)
            self._ids = ctx.texture((width, height), 1, dtype="u4")
            self._depth = ctx.depth_texture((width, height))
            self.depth_mode = gl_depth.convention(ctx)  # reversed Z where it can be had
            self.depth_mode.prepare(self._depth, width, height)
            # frames draw into colour and depth only; the entity ids (a second target every
            # fragment writes: about 12 % of test_4_6's frame on llvmpipe) when read_ids asks
            self.fbo = ctx.framebuffer([self._color], self._depth)
            self.fbo_ids = ctx.framebuffer([self._color, self._ids], self._depth)
        self._programs: dict = {}
        self.meshes: list = []
        self.textures: list = []
        self._filters: list = []  # the texture_filter each texture is set to (None: not yet)
        self._overlays = None  # LineSets, made with the line program on first use
        self._present = None   # (program, buffer, vertex array) present draws with, made then
        self._circles = None   # the unit great circles every bounding sphere is drawn with
        self._instances = InstanceBuffers(self.ctx)
        # llvmpipe: flushed every few thousand triangles, to rasterize while the next are set up
        self._submit = Submitter(FLUSH_TRIANGLES if is_cpu_driver(ctx) else None)
        # the frame read_ids draws again, with how its keyed lines were drawn ("cached"...)
        self._last_frame, self._last_keyed_as, self._ids_drawn = None, "", False
        self._depth_of = []        # the last frame's path draws whose depth is not in _depth
        self._path_depth = None    # an r32ui image their depth is gathered in (read_depth)

    def upload(self, meshes, textures) -> None:
        with self.ctx:
            self._upload(meshes, textures)

    def _upload(self, meshes, textures) -> None:
        ctx = self.ctx
        self._last_frame, self._ids_drawn = None, False  # it named the meshes replaced here
        self._instances.release()  # its vertex arrays name the meshes' buffers
        self.meshes = []
        for mesh in meshes:
            if mesh.vertex_count == 0 or mesh.triangle_count == 0:
                self.meshes.append(None)  # nothing to draw, and GL refuses empty buffers
                continue
            ordered = draw_order(mesh)  # the vertex cache's order, the same surface
            order, triangles = ordered or (slice(None), mesh.indices)
            data = np.zeros((mesh.vertex_count, 8), dtype=np.float32)
            data[:, 0:3] = mesh.positions[order]
            if mesh.normals is not None:
                data[:, 3:6] = mesh.normals[order]
            if mesh.texcoords is not None:
                data[:, 6:8] = mesh.texcoords[order]
            self.meshes.append((ctx.buffer(data.tobytes()),
                                ctx.buffer(triangles.astype(np.uint32).tobytes()),
                                mesh.triangle_count))
        self.textures = []
        for image, levels in zip(textures, _levels_of(textures)):
            # RGBA, bottom row first (GL's own row order), uploaded as RGBA8; the shaders read
            # .rgb only, like the soft backend's GL_RGB
            tex = ctx.texture((image.shape[1], image.shape[0]), image.shape[2],
                              np.ascontiguousarray(image, dtype=np.uint8))
            try:  # the soft backend's levels (engine.core.mipmaps), not the driver's
                upload_levels(tex, levels)
            except RuntimeError:  # no system GL library to call through: the driver's
                tex.build_mipmaps()
            tex.repeat_x = tex.repeat_y = True
            self.textures.append(tex)
        self._filters = [None] * len(self.textures)

    def _filter(self, handle: int, name: str) -> None:
        """Set texture ``handle``'s filters for RenderOptions.texture_filter (when it changes)."""
        import moderngl

        if self._filters[handle] != name:  # an unknown name is the default, as in soft
            self.textures[handle].filter = {
                "bilinear": (moderngl.LINEAR, moderngl.LINEAR),
                "nearest": (moderngl.NEAREST, moderngl.NEAREST),
            }.get(name, (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR))
            self._filters[handle] = name

    def _program(self, kind: str, lights: tuple = (), textured: bool = False,
                 gouraud: bool = False, shared: bool = False, ids: bool = False,
                 specular: bool = True):
        """The program of ``kind``; a shaded one is made for its lights' kinds (each light's
        branch fixed when compiling: llvmpipe runs both sides of a branch), texturing, shading
        model, material source, id target and whether any of its materials shines."""
        key = (kind, lights, textured, gouraud, shared, ids, specular)
        if key not in self._programs:
            if kind == "shaded":
                defines = {"lights": len(lights), "kinds": ", ".join(map(str, lights)) or "0",
                           "textured": int(textured), "gouraud": int(gouraud),
                           "shared": int(shared), "ids": int(ids), "specular": int(specular)}
                prog = self.ctx.program(vertex_shader=shaders.SHADED_VERTEX % defines,
                                        fragment_shader=shaders.SHADED_FRAGMENT % defines)
            elif kind == "bounds":
                prog = self.ctx.program(vertex_shader=shaders.BOUNDS_VERTEX,
                                        fragment_shader=shaders.BOUNDS_FRAGMENT)
            elif kind == "wire":
                prog = self.ctx.program(vertex_shader=shaders.WIRE_VERTEX,
                                        fragment_shader=shaders.WIRE_FRAGMENT)
            else:
                prog = self.ctx.program(vertex_shader=shaders.LINE_VERTEX,
                                        fragment_shader=shaders.LINE_FRAGMENT)
            self._programs[key] = prog
        return self._programs[key]

    def draw(self, frame: FrameData) -> None:
        with self.ctx:  # make this context current (a window may have its own), then restore
            self.depth_mode.begin()
            try:
                keyed_as = self._draw(frame, self.fbo)
            finally:
                self.depth_mode.end()
        self._last_frame, self._last_keyed_as, self._ids_drawn = frame, keyed_as, False

    def _draw(self, frame: FrameData, target, keyed_as: str | None = None) -> str:
        """Draw ``frame`` into ``target``; returns how its keyed lines were drawn (the line
        cache's answer), which ``keyed_as`` gives instead when the same frame is drawn again:
        the cache then holds its pixels already."""
        import moderngl

        ctx = self.ctx
        eye = np.asarray(frame.camera_position, np.float64)
        view = frame.view.copy()
        view[:3, 3] = 0.0  # rotation only: positions are camera-relative
        vp = (depth_projection(frame.projection, self.depth_mode.matrix) @ view).astype(np.float32)
        if self._overlays is None:
            self._overlays = LineSets(ctx, self.width, self.height, self._program("lines"),
                                      self.depth_mode)
        keyed = [lines for lines in frame.overlays if lines.key is not None]
        keyed_paths = [draw for draw in frame.paths if draw.key is not None]
        cached = (keyed_as if keyed_as is not None
                  else self._overlays.draw_keyed(keyed, keyed_paths, frame))
        target.use()
        target.clear(*frame.clear_color, 1.0, depth=self.depth_mode.clear)
        ctx.viewport = (0, 0, self.width, self.height)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = self.depth_mode.func
        ctx.wireframe = not frame.filled
        lights = frame.lights
        vp_bytes = vp.T.tobytes()
        light_kinds = tuple(int(k) for k in lights.kind)
        light_data = (("light_position", _float32(lights.position - eye)),
                      ("light_direction", lights.direction.astype("f4")),
                      ("light_cos_cutoff", lights.cos_cutoff.astype("f4"))) if len(lights) else ()
        culling, current = None, None
        self._submit.begin()
        ids = target is self.fbo_ids  # only then do the programs carry entity ids
        for batch in frame.batches:
            if self.meshes[batch.mesh] is None:  # an empty model: a valid file, no faces
                continue
            cull = frame.cull_back or batch.two_sided  # two layers: each shows its own side
            if cull != culling:
                (ctx.enable if cull else ctx.disable)(moderngl.CULL_FACE)
                culling = cull
            if frame.filled:
                textured = batch.texture >= 0
                materials = batch.materials
                # one material for many instances: uniforms (a lone instance's attributes
                # cost no more, and its uniforms would be rewritten for every batch)
                shared = len(materials) > 1 and bool((materials == materials[0]).all())
                prog = self._program("shaded", light_kinds, textured,
                                     frame.shading == "gouraud", shared, ids,
                                     _shines(materials))
                if prog is not current:  # the frame's uniforms, once per program in a row
                    prog["view_projection"].write(vp_bytes)
                    for name, data in light_data:
                        uniform = prog.get(name, None)  # the kinds' terms only, as far as
                        if uniform is not None:         # the last light that reads them
                            uniform.write(data[:uniform.array_length].tobytes())
                    current = prog
                if shared:
                    _material_uniforms(prog, materials[0])
                if textured:
                    self._filter(batch.texture, frame.texture_filter)
                    self.textures[batch.texture].use(0)
                    prog["tex"].value = 0
            else:
                prog = self._program("wire")
                if prog is not current:
                    prog["view_projection"].write(vp_bytes)
                    current = prog
            buffers = self.meshes[batch.mesh]
            for vao, count in self._instances.pieces(batch, prog, eye, buffers,
                                                     self._submit.pieces_of(buffers[2])):
                self._submit.draw(vao, moderngl.TRIANGLES, buffers[2], count)
        ctx.wireframe = False
        if cached == "cached":
            self._overlays.composite(self.fbo)
        unkeyed = [lines for lines in frame.overlays if lines.key is None]
        paths = [draw for draw in frame.paths if draw.key is None or cached == "direct"]
        if unkeyed or cached == "direct":
            self.fbo.use()
            ctx.disable(moderngl.CULL_FACE)
            if cached == "direct":
                self._overlays.draw_direct(keyed, frame)
            for lines in unkeyed:
                self._overlays.draw_unkeyed(lines, frame)
        if len(frame.bounds):
            self._draw_bounds(frame)
        # paths last: they leave the depth buffer as it is (gl/paths.py), which nothing drawn
        # after them could then test against; read_depth adds their depth
        moving = cached == "direct" and self._overlays.moving
        self._depth_of = paths if self._overlays.draw_paths(paths, frame, self.fbo, self._color,
                                                            self._depth, moving) else []
        return cached

    def _draw_bounds(self, frame) -> None:
        """Every bounding sphere in one instanced draw of the same three unit circles."""
        import moderngl

        ctx = self.ctx
        self.fbo.use()
        ctx.disable(moderngl.CULL_FACE)
        if self._circles is None:
            self._circles = ctx.buffer(great_circles().tobytes())
        spheres = np.asarray(frame.bounds, np.float64)
        inst = np.empty((len(spheres), 4), np.float32)
        inst[:, :3] = spheres[:, :3] - frame.camera_position
        inst[:, 3] = spheres[:, 3]
        ibuf = ctx.buffer(inst.tobytes())
        prog = self._program("bounds")
        prog["view_projection"].write(
            lines_clip_matrix(frame, frame.camera_position, self.depth_mode.matrix).T.tobytes())
        prog["color"].value = BOUNDS_COLOR
        vao = ctx.vertex_array(prog, [(self._circles, "3f", "in_unit"),
                                      (ibuf, "4f/i", "in_sphere")])
        vao.render(moderngl.LINES, instances=len(spheres))
        vao.release()
        ibuf.release()

    @property
    def motion_frames(self) -> int:
        """Frames whose paths left out the chords already lit (a view in motion, gl/paths.py)."""
        return self._overlays.paths.skip_runs if self._overlays is not None else 0

    def finish(self) -> None:
        with self.ctx:
            self.ctx.finish()  # glFinish: every command done, nothing transferred

    def read_color(self) -> np.ndarray:
        # RGB straight from the driver (glReadPixels packs it): dropping alpha in numpy was a
        # strided byte copy of 4.4 ms at 512x512; the rows are then flipped whole
        with self.ctx:
            data = self.fbo.read(components=3, alignment=1)
        raw = np.frombuffer(data, dtype=np.uint8).reshape(self.height, self.width, 3)
        return np.ascontiguousarray(raw[::-1])

    def read_depth(self) -> np.ndarray:
        with self.ctx:
            data = self._depth.read()
            raw = np.frombuffer(data, dtype=np.float32).reshape(self.height, self.width)
            if self._depth_of and self._last_frame is not None:  # the paths' own, as lines'
                raw = self._with_path_depth(raw)
        return np.ascontiguousarray(self.depth_mode.to_reversed(raw[::-1]), dtype=np.float32)

    def _with_path_depth(self, depth: np.ndarray) -> np.ndarray:
        """``depth`` with the last frame's directly drawn paths' depth where they are nearer:
        what the buffer would hold had they been drawn as lines."""
        raster = self._overlays.paths
        if self._path_depth is None:
            self._path_depth = self.ctx.texture((self.width, self.height), 1, dtype="u4")
        raster.clear_depth(self._path_depth)
        raster.depth(self._depth_of, self._last_frame, self.depth_mode.matrix, self._path_depth)
        paths = np.frombuffer(self._path_depth.read(), np.uint32).view(np.float32)
        nearer = np.maximum if raster.reversed else np.minimum
        return nearer(depth, paths.reshape(self.height, self.width))

    def read_ids(self) -> np.ndarray:
        """The last frame's entity ids: that frame drawn again with its id target (a click's
        cost, not every frame's; the same frame gives the same colour)."""
        with self.ctx:
            if not self._ids_drawn and self._last_frame is not None:
                self.depth_mode.begin()
                try:
                    self._draw(self._last_frame, self.fbo_ids, self._last_keyed_as)
                finally:
                    self.depth_mode.end()
                self._ids_drawn = True
            data = self._ids.read()
        raw = np.frombuffer(data, dtype=np.uint32).reshape(self.height, self.width)
        return np.ascontiguousarray(raw[::-1])

    def present(self, framebuffer) -> None:
        """Copy the last frame's colour into ``framebuffer`` of the same context (the window's
        screen), on the GPU: no read-back.  A quad over the view reads the colour texture at
        the pixels' centres, not glBlitFramebuffer: llvmpipe makes its blitter's shaders on the
        first blit, 35-55 ms of a window's first frame, where this program is compiled like
        the others (its first draw 12-16 ms) and costs the same as a blit after (1.1 ms at
        1024x768); the pixels are the same."""
        import moderngl

        ctx = self.ctx
        with ctx:
            if self._present is None:
                prog = ctx.program(vertex_shader=shaders.PRESENT_VERTEX,
                                   fragment_shader=shaders.PRESENT_FRAGMENT)
                corners = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], "f4").tobytes())
                self._present = (prog, corners,
                                 ctx.vertex_array(prog, [(corners, "2f", "in_corner")]))
                prog["image"].value = 0
                self._color.filter = (moderngl.NEAREST, moderngl.NEAREST)
            _, _, quad = self._present
            framebuffer.use()
            ctx.viewport = (0, 0, self.width, self.height)
            ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
            self._color.use(0)
            quad.render(moderngl.TRIANGLE_STRIP, vertices=4)

    def close(self) -> None:
        """Free this backend's GL objects; the context too unless it was lent (a window's)."""
        self._last_frame = None
        if self._own_context:
            gl_context.release_context(self.ctx)
            return
        with self.ctx:
            self._instances.release()
            if self._overlays is not None:
                self._overlays.release()
            for obj in (self.fbo, self.fbo_ids, *(self._present or ()), self._circles,
                        self._color, self._ids, self._depth, self._path_depth,
                        *self._programs.values(), *self.textures):
                if obj is not None:
                    obj.release()
            for vbo, ibo, _ in filter(None, self.meshes):
                vbo.release()
                ibo.release()
        self.meshes, self.textures, self._programs = [], [], {}
