"""Resource stores: meshes and textures, each loaded once per scene and referred to by handle.

    MeshStore.meshes[h]   : MeshData; spheres (H, 3) centres + (H,) radii, tight (bounds.py)
    TextureStore.images[h]: (height, width, 4) uint8 RGBA, **bottom row first** (flipped on load,
                            so texel row = t * height as in OpenGL, t = 0 at the image bottom)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from engine.core.bounds import bounding_sphere
from engine.core.mesh import MeshData


@dataclass
class MeshStore:
    meshes: list[MeshData] = field(default_factory=list)
    names: list[str] = field(default_factory=list)
    _centers: list[np.ndarray] = field(default_factory=list)
    _radii: list[float] = field(default_factory=list)

    def add(self, mesh: MeshData, name: str) -> int:
        center, radius = bounding_sphere(mesh.positions[np.unique(mesh.indices)]
                                         if mesh.triangle_count else mesh.positions)
        self.meshes.append(mesh)
        self.names.append(name)
        self._centers.append(center)
        self._radii.append(radius)
        return len(self.meshes) - 1

    @property
    def centers(self) -> np.ndarray:
        return np.array(self._centers).reshape(-1, 3)

    @property
    def radii(self) -> np.ndarray:
        return np.array(self._radii, dtype=np.float64)

    def __len__(self) -> int:
        return len(self.meshes)


def checker_texture(size: int = 64, cells: int = 8) -> np.ndarray:
    """The fallback for a missing texture: a magenta/black checker nobody mistakes for art."""
    ij = (np.arange(size) * cells // size)
    on = (ij[:, None] + ij[None, :]) % 2 == 0
    img = np.zeros((size, size, 4), dtype=np.uint8)
    img[on] = (255, 0, 255, 255)
    img[~on] = (0, 0, 0, 255)
    return img


@dataclass
class TextureStore:
    images: list[np.ndarray] = field(default_factory=list)
    names: list[str] = field(default_factory=list)
    _fallback: int | None = None

    def add(self, image: np.ndarray, name: str) -> int:
        self.images.append(image)
        self.names.append(name)
        return len(self.images) - 1

    def fallback(self) -> int:
        """Handle of the shared checker texture (added on first use)."""
        if self._fallback is None:
            self._fallback = self.add(checker_texture(), "<missing texture>")
        return self._fallback

    def __len__(self) -> int:
        return len(self.images)
