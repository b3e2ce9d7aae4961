"""Resource stores: meshes and textures, each loaded once per scene and referred to by handle.

    MeshStore.meshes[h]   : MeshData; spheres (H, 3) centres + (H,) radii, tight (bounds.py)
    TextureStore.images[h]: (height, width, 4) uint8 RGBA, **bottom row first** (flipped on load,
                            so texel row = t * height as in OpenGL, t = 0 at the image bottom)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from engine.core.bounds import bounding_sphere
from engine.core.mesh import MeshData, is_two_sided
from engine.core.simplify import lod_chain

#: Meshes smaller than this get no coarser levels (nothing to gain).
LOD_MIN_TRIANGLES = 256


@dataclass
class MeshStore:
    """Meshes by handle.  ``lods[h]`` lists the coarser levels of mesh h as (handle, error)
    pairs, finest first (engine.core.simplify); the levels are meshes of the store too, so a
    backend uploads them like any other.

    Levels are built when first needed (:meth:`build_lods`: before a backend uploads the
    meshes or a frame chooses levels), not at load: ``engine validate`` or ``info`` of a scene
    with a 2-million-triangle model never pays for them."""

    meshes: list[MeshData] = field(default_factory=list)
    names: list[str] = field(default_factory=list)
    lods: dict[int, list[tuple[int, float]]] = field(default_factory=dict)
    #: per handle: both layers of a two-sided surface (engine.core.mesh.is_two_sided), whose
    #: back faces are culled even with culling off; a level inherits its mesh's
    two_sided: list[bool] = field(default_factory=list)
    _centers: list[np.ndarray] = field(default_factory=list)
    _radii: list[float] = field(default_factory=list)
    #: handles whose levels are still to be built (build_lods)
    _pending: list[int] = field(default_factory=list)

    def add(self, mesh: MeshData, name: str, with_lods: bool = True) -> int:
        used = np.zeros(mesh.vertex_count, dtype=bool)
        used[mesh.indices.ravel()] = True   # the vertices faces use (no sort, as unique did)
        center, radius = bounding_sphere(mesh.positions[used]
                                         if mesh.triangle_count else mesh.positions)
        sided = is_two_sided(mesh)
        handle = self._append(mesh, name, center, radius, sided)
        if with_lods and mesh.triangle_count >= LOD_MIN_TRIANGLES:
            self._pending.append(handle)
        return handle

    def build_lods(self) -> None:
        """Build the coarser levels of every mesh added since the last call (once each)."""
        pending, self._pending = self._pending, []
        for handle in pending:
            mesh, name = self.meshes[handle], self.names[handle]
            center, radius, sided = self._centers[handle], self._radii[handle], \
                self.two_sided[handle]
            self.lods[handle] = [(self._append(level.mesh, f"{name} (lod {level.error:.3g})",
                                               center, radius, sided), level.error)
                                 for level in lod_chain(mesh)]

    def _append(self, mesh, name, center, radius, two_sided: bool = False) -> int:
        self.two_sided.append(two_sided)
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

    def base_handles(self) -> list[int]:
        """The handles of the loaded meshes themselves (not their LOD levels)."""
        levels = {h for chain in self.lods.values() for h, _ in chain}
        return [h for h in range(len(self.meshes)) if h not in levels]

    def __len__(self) -> int:
        """How many meshes were loaded (LOD levels not counted)."""
        return len(self.meshes) - sum(len(chain) for chain in self.lods.values())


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
