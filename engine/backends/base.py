"""The backend contract.

A backend has one job: take a FrameData (engine.core.frame) and produce a colour buffer, a depth
buffer and an entity-id buffer, all **top row first**, for meshes and textures it was given once
with ``upload``.  It must not touch the esper world, read files or know which scene it draws.

Conventions both backends share (docs/ARCHITECTURE.md): FrameData in OpenGL conventions, drawn
with reversed Z (engine.core.depth: depth 1 at the near plane, 0 at the far plane and where
nothing is drawn, float32, greater-or-equal passing), pixel centres at +0.5, colours
float in [0, 1] inside and clamped on the final write, counter-clockwise front faces.  The
lighting equations are those of SEED_FEATURES.md section 4.6, written once per backend
(soft/shading.py, gl/shaders.py) and held together by the gl-vs-soft image tests, evaluated per
fragment or, with ``FrameData.shading == "gouraud"``, per vertex; ``FrameData.texture_filter``
names the texture minification.  A backend that has only one of each may ignore both.
"""

from __future__ import annotations

import numpy as np

from engine.core.frame import FrameData
from engine.core.mesh import MeshData


class Backend:
    """Base class; a backend sets ``name`` and implements the methods below."""

    name = "abstract"

    def __init__(self, width: int, height: int):
        if width < 1 or height < 1:
            raise ValueError(f"framebuffer size must be positive, got {width}x{height}")
        self.width, self.height = int(width), int(height)

    @classmethod
    def availability(cls) -> tuple[bool, str]:
        """(can it run here, why not); checked without creating anything heavy."""
        return True, ""

    def upload(self, meshes: list[MeshData], textures: list[np.ndarray]) -> None:
        """Receive every mesh and texture (RGBA uint8, bottom row first) once, by handle."""
        raise NotImplementedError(f"{self.name} backend does not implement upload")

    def draw(self, frame: FrameData) -> None:
        raise NotImplementedError(f"{self.name} backend does not implement draw")

    def finish(self) -> None:
        """Wait until the frame drawn is complete, without reading it back (timings that leave
        the transfer out).  A backend that draws synchronously has nothing to wait for."""

    def read_color(self) -> np.ndarray:
        """(height, width, 3) uint8, top row first."""
        raise NotImplementedError(f"{self.name} backend does not implement read_color")

    def read_depth(self) -> np.ndarray:
        """(height, width) float32 in [0, 1], reversed Z (1 = near plane, 0 = far plane or
        nothing drawn), top row first."""
        raise NotImplementedError(f"{self.name} backend does not implement read_depth")

    def read_ids(self) -> np.ndarray:
        """(height, width) uint32 entity ids (0 = background), top row first."""
        raise NotImplementedError(f"{self.name} backend does not implement read_ids")

    def close(self) -> None:
        """Release what the backend holds (nothing, by default)."""
