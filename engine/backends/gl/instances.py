"""Per-instance data of the GL backend's batches, kept from frame to frame.

Each (mesh, texture, program) slot keeps a vertex array over the mesh's buffers and an instance
buffer of its own.  A batch's records -- camera-relative model matrix, cofactor normal matrix,
material, entity id -- are rebuilt only when its models, materials or ids change; when only
the camera moved, only the translations are rewritten (they are relative to the camera, made
in float64, so large worlds keep their precision).  A still scene thus costs no numpy work and
no vertex-array set-up per frame: what a five-model scene's frame was mostly made of.  On
llvmpipe a slot's instances are kept in pieces of a fixed number of whole instances, each with
its own buffer and vertex array, so that gl/submit.py can flush between them.
"""

from __future__ import annotations

import numpy as np

# (attribute, format, bytes) of the per-vertex and per-instance buffers
VERTEX_FIELDS = [("in_position", "3f", 12), ("in_normal", "3f", 12), ("in_uv", "2f", 8)]
INSTANCE_FIELDS = [("m_col0", "4f", 16), ("m_col1", "4f", 16), ("m_col2", "4f", 16),
                   ("m_col3", "4f", 16), ("n_col0", "3f", 12), ("n_col1", "3f", 12),
                   ("n_col2", "3f", 12), ("k_diffuse", "3f", 12), ("k_ambient", "3f", 12),
                   ("k_specular", "3f", 12), ("k_emissive", "3f", 12), ("k_shininess", "1f", 4),
                   ("entity", "1u", 4)]
RECORD = np.dtype([("m", "f4", 16), ("n", "f4", 9), ("k", "f4", 13), ("id", "u4")])


def layout(program, buffer, fields, divisor: str = ""):
    """A vertex_array content tuple binding only the attributes the program really uses (the
    compiler drops unused ones, e.g. texcoords in an untextured shader, and a shared material
    is given as uniforms of the same names); the rest are padding."""
    import moderngl

    parts, names = [], []
    for name, fmt, size in fields:
        if isinstance(program.get(name, None), moderngl.Attribute):
            parts.append(fmt)
            names.append(name)
        else:
            parts.append(f"{size}x")
    return (buffer, " ".join(parts) + divisor, *names)


class _Slot:
    __slots__ = ("pieces", "per", "content", "eye", "records")


class InstanceBuffers:
    def __init__(self, ctx):
        self.ctx = ctx
        self._slots: dict = {}

    def pieces(self, batch, program, eye: np.ndarray, mesh_buffers,
               per: int | None = None) -> list[tuple[object, int]]:
        """``batch`` as (vertex array, instances) pieces of at most ``per`` instances each
        (None: one piece; gl/submit.py flushes between them), their instance buffers up to
        date for camera position ``eye``."""
        key = (batch.mesh, batch.texture, program.glo)
        slot = self._slots.get(key)
        content = (batch.models.tobytes(), batch.materials.tobytes(), batch.ids.tobytes())
        eye = np.asarray(eye, np.float64)
        count = len(batch.models)
        same = slot is not None and slot.content == content  # bytes: one memcmp each
        if same and slot.eye == eye.tobytes():
            return self._used(slot, count)
        if same:  # only the camera moved
            records = slot.records
        else:
            models = batch.models
            records = np.zeros(count, RECORD)
            records["m"] = models.transpose(0, 2, 1).reshape(-1, 16)  # column-major
            records["n"] = batch.normal_matrices().transpose(0, 2, 1).reshape(-1, 9)
            records["k"] = batch.materials
            records["id"] = batch.ids
        records["m"][:, 12:15] = batch.models[:, :3, 3] - eye  # camera-relative, from float64
        if (slot is None or (per is not None and slot.per != per)
                or (per is None and slot.per * len(slot.pieces) < count)):
            if slot is not None:  # pieces of another size, or one piece too small
                self._free(slot)
            slot = _Slot()
            slot.pieces, slot.per = [], max(1, count if per is None else per)
            self._slots[key] = slot
        vbo, ibo, _ = mesh_buffers
        while len(slot.pieces) * slot.per < count:
            buffer = self.ctx.buffer(reserve=slot.per * RECORD.itemsize, dynamic=True)
            vao = self.ctx.vertex_array(
                program, [layout(program, vbo, VERTEX_FIELDS),
                          layout(program, buffer, INSTANCE_FIELDS, "/i")],
                index_buffer=ibo, index_element_size=4)
            slot.pieces.append((buffer, vao))
        for k, (buffer, _) in enumerate(slot.pieces[:-(-count // slot.per)]):
            buffer.write(records[k * slot.per:(k + 1) * slot.per].tobytes())
        slot.content, slot.eye, slot.records = content, eye.tobytes(), records
        return self._used(slot, count)

    @staticmethod
    def _used(slot, count: int) -> list[tuple[object, int]]:
        per = slot.per
        return [(vao, min(per, count - k * per))
                for k, (_, vao) in enumerate(slot.pieces[:-(-count // per)])]

    @staticmethod
    def _free(slot) -> None:
        for buffer, vao in slot.pieces:
            vao.release()
            buffer.release()
        slot.pieces = []

    def release(self) -> None:
        for slot in self._slots.values():
            self._free(slot)
        self._slots.clear()
