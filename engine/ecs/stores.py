"""Resource stores: meshes and textures, each loaded once per scene and referred to by handle.

    MeshStore.meshes[h]   : MeshData; spheres (H, 3) centres + (H,) radii, tight (bounds.py)
    TextureStore.images[h]: (height, width, 4) uint8 RGBA, **bottom row first** (flipped on load,
                            so texel row = t * height as in OpenGL, t = 0 at the image bottom)
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from engine.core.bounds import bounding_sphere
from engine.core.mesh import MeshData, is_two_sided
from engine.core.simplify import clusters, lod_chain
from engine.core.surface_error import SurfaceDistance
from engine.io import lod_cache

#: Meshes smaller than this get no coarser levels (nothing to gain).
LOD_MIN_TRIANGLES = 256
#: Meshes larger than this keep their levels' bounds while the camera moves too: a level costs
#: some 30-90 pairs a triangle of its mesh to measure (the Stanford bunny's 69 000 triangles: 6
#: million a level, 700 moving frames), and for a mesh so dense the bound is near the measure
#: (2x, where a sphere's is 5-10x)
MEASURE_MAX_TRIANGLES = 8192


@dataclass
class MeshStore:
    """Meshes by handle.  ``lods[h]`` lists the coarser levels of mesh h as (handle, error)
    pairs, finest first (engine.core.simplify); the levels are meshes of the store too, so a
    backend uploads them like any other.

    Levels are built when first needed (:meth:`build_lods`: before a backend uploads the
    meshes or a frame chooses levels), not at load: ``engine validate`` or ``info`` of a scene
    with a 2-million-triangle model never pays for them.

    Each level's error is first its bound (the vertices' largest move).  Frames drawn while
    the camera moves ask for the measured distance instead (engine.core.surface_error):
    :meth:`want_measured` reads a mesh's levels' errors from engine.io.lod_cache or queues
    the levels, :meth:`measure` works through the queue a slice of pairs at a time (keeping
    what it measured in the cache), and :attr:`measured` holds each level's result (never
    above its bound)."""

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
    #: per level handle: its measured error, at most its bound (:meth:`measure`)
    measured: dict[int, float] = field(default_factory=dict)
    #: per level handle not measured yet: (its mesh, the cells it was made with: the
    #: vertices' clusters are made again to measure it, not kept meanwhile)
    _unmeasured: dict[int, tuple[int, int]] = field(default_factory=dict)
    #: level handles queued for measuring, the first one's measurement under way
    _queue: list[int] = field(default_factory=list)
    _measuring: SurfaceDistance | None = None
    #: per mesh asked for: its key in engine.io.lod_cache (None: the cache is off)
    _keys: dict[int, str | None] = field(default_factory=dict)
    #: per level handle measured: the measurement itself (what the cache keeps)
    _raw: dict[int, float] = field(default_factory=dict)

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
            chain = []
            for level in lod_chain(mesh):
                h = self._append(level.mesh, f"{name} (lod {level.error:.3g})", center, radius,
                                 sided)
                self._unmeasured[h] = (handle, level.cells)
                chain.append((h, level.error))
            self.lods[handle] = chain

    def want_measured(self, handles) -> None:
        """Have the levels of meshes ``handles`` measured: read from the cache
        (engine.io.lod_cache) the first time a mesh is asked for, else queued."""
        for base in handles:
            base = int(base)
            chain = self.lods.get(base, ())
            if not chain or base in self._keys:
                continue
            if self.meshes[base].triangle_count > MEASURE_MAX_TRIANGLES:
                self._keys[base] = None  # asked for and left at its bounds
                continue
            key = self._keys[base] = lod_cache.key_of(self.meshes[base])
            known = lod_cache.lookup(key, len(chain)) if key is not None else None
            known = [] if known is None else known.tolist()
            for k, (level, bound) in enumerate(chain):
                if k < len(known):  # measured by an earlier run
                    self._raw[level] = known[k]
                    self.measured[level] = min(known[k], bound)
                    del self._unmeasured[level]
                else:
                    self._queue.append(level)

    def measure(self, pairs: int) -> bool:
        """Measure the queued levels for about ``pairs`` point-triangle pairs (at least one
        sample); True when a level's measurement was completed."""
        completed = False
        while self._queue and pairs > 0:
            level = self._queue[0]
            base, cells = self._unmeasured[level]
            if self._measuring is None:
                self._measuring = SurfaceDistance(self.meshes[base], self.meshes[level],
                                                  clusters(self.meshes[base], cells))
            work = self._measuring
            before = work.pairs_done
            work.step(pairs)
            pairs -= max(work.pairs_done - before, 1)
            if work.done:
                chain = self.lods[base]
                bound = next(error for h, error in chain if h == level)
                self._raw[level] = work.value
                self.measured[level] = min(work.value, bound)
                del self._unmeasured[level]
                self._queue.pop(0)
                self._measuring, completed = None, True
                if self._keys.get(base):  # the levels measured so far, finest first
                    run = [self._raw[h] for h, _ in itertools.takewhile(
                        lambda item: item[0] in self._raw, chain)]
                    if run:
                        lod_cache.keep(self._keys[base], run)
        return completed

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
