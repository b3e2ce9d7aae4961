"""FrameData: everything a backend needs to draw one frame, as plain arrays.

Backends see this, never the esper world.  Both backends consume the identical object, which is
what makes the soft-vs-gl agreement tests meaningful.

    view, projection      : (4, 4) float64, OpenGL conventions (engine.core.camera)
    Batch.models          : (n, 4, 4) float64 world matrices of the instances of one
                            (mesh, texture) pair; materials (n, 13) float64 = diffuse rgb,
                            ambient rgb, specular rgb, emissive rgb, shininess; ids (n,) uint32
    Lines.points          : (2K, 3) float64 segment end points in world space, colours (K, 3)
    lights                : LightData arrays, world space (unaffected by group transforms)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

POLYGON_MODES = ("auto", "fill", "line")
#: A coarser level of detail is drawn when its geometric error covers at most this many pixels.
LOD_PIXELS = 0.5


@dataclass(slots=True)
class RenderOptions:
    """The render toggles shared by both backends and the window.

    polygon 'auto' draws an unlit white wireframe when the scene has no lights (the teacher's
    phase 1-3 look) and filled, lit surfaces when it has lights.
    """

    polygon: str = "auto"
    cull_back: bool = True
    axes: bool = True
    curves: bool = True
    bounds: bool = False
    normals: bool = False
    lod: bool = True             # coarser meshes where the difference is under LOD_PIXELS

    def __post_init__(self):
        if self.polygon not in POLYGON_MODES:
            raise ValueError(f"polygon must be one of {POLYGON_MODES}, got {self.polygon!r}")


@dataclass(slots=True)
class Batch:
    mesh: int
    texture: int            # -1: untextured
    models: np.ndarray      # (n, 4, 4)
    materials: np.ndarray   # (n, 13)
    ids: np.ndarray         # (n,) uint32 entity ids (0 is the background)


@dataclass(slots=True)
class Lines:
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))   # (2K, 3)
    colors: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))   # (K, 3)

    @staticmethod
    def concatenate(parts: list[Lines]) -> Lines:
        parts = [p for p in parts if len(p.colors)]
        if not parts:
            return Lines()
        return Lines(np.concatenate([p.points for p in parts]),
                     np.concatenate([p.colors for p in parts]))


@dataclass(slots=True)
class LightData:
    """kind (L,) int: 0 directional, 1 point, 2 spot; position, direction (L, 3); cos_cutoff (L,)."""

    kind: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    position: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    direction: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    cos_cutoff: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __len__(self) -> int:
        return len(self.kind)


@dataclass(slots=True)
class FrameData:
    width: int
    height: int
    view: np.ndarray
    projection: np.ndarray
    camera_position: np.ndarray
    lights: LightData
    batches: list[Batch]
    lines: Lines
    filled: bool            # polygon mode resolved: fill (True) or line
    lit: bool               # lighting on (filled and the scene has lights)
    cull_back: bool = True
    clear_color: tuple = (0.0, 0.0, 0.0)

    @property
    def clip_from_world(self) -> np.ndarray:
        return self.projection @ self.view
