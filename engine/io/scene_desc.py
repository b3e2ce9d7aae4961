"""The scene description: what an XML world file says, as plain data (no esper, no geometry).

The XML reader (:mod:`engine.io.scene_xml`) produces it; :mod:`engine.ecs.build` turns it into an
esper world.  Every node keeps the :class:`SourcePos` of its element, so errors found later (a
missing model file, say) still name ``file:line:col``.  Paths are kept as written plus the folder
of the file that named them (``base``), because assets resolve relative to that file first.

Colours are floats (XML 0-255 divided by 255, not clamped).  Angles are degrees.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from engine.core.errors import SourcePos

#: The assignment's material defaults (the original program used diffuse 255 and ambient 51).
DEFAULT_DIFFUSE = (200 / 255,) * 3
DEFAULT_AMBIENT = (50 / 255,) * 3
DEFAULT_WINDOW = (512, 512)
DEFAULT_FOV, DEFAULT_NEAR, DEFAULT_FAR = 60.0, 1.0, 1000.0
DEFAULT_SPOT_CUTOFF = 10.0


@dataclass(frozen=True, slots=True)
class AssetRef:
    """A file named by the scene: the text as written, and the folder it is relative to."""

    path: str
    base: Path
    pos: SourcePos | None = None


@dataclass(slots=True)
class MaterialDesc:
    diffuse: tuple = DEFAULT_DIFFUSE
    ambient: tuple = DEFAULT_AMBIENT
    specular: tuple = (0.0, 0.0, 0.0)
    emissive: tuple = (0.0, 0.0, 0.0)
    shininess: float = 0.0
    given: bool = False      # the scene wrote a colour (<color>, color="#rrggbb"): shown unlit


@dataclass(slots=True)
class ModelDesc:
    file: AssetRef
    name: str = ""
    texture: AssetRef | None = None
    material: MaterialDesc = field(default_factory=MaterialDesc)
    pos: SourcePos | None = None


@dataclass(slots=True)
class GroupDesc:
    """A node of the hierarchy: ordered transform steps, models, child groups."""

    steps: tuple = ()
    models: list[ModelDesc] = field(default_factory=list)
    children: list[GroupDesc] = field(default_factory=list)
    pos: SourcePos | None = None


@dataclass(slots=True)
class LightDesc:
    """kind is 'directional', 'point' or 'spot'.  A directional light's ``direction`` points
    towards the light; a spot's points where the spot shines."""

    kind: str
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    direction: np.ndarray = field(default_factory=lambda: np.array([0.0, -1.0, 0.0]))
    cutoff_deg: float = DEFAULT_SPOT_CUTOFF
    pos: SourcePos | None = None


@dataclass(slots=True)
class CameraDesc:
    """kind is 'orbital', 'free' or 'thirdperson' (which has a ``player`` group)."""

    position: np.ndarray
    look_at: np.ndarray
    up: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))
    fov_deg: float = DEFAULT_FOV
    near: float = DEFAULT_NEAR
    far: float = DEFAULT_FAR
    kind: str = "orbital"
    player: GroupDesc | None = None
    pos: SourcePos | None = None


@dataclass(slots=True)
class SceneDesc:
    """A whole world file (with its includes already merged in)."""

    path: Path
    window: tuple[int, int] = DEFAULT_WINDOW
    axes: bool = True                     # <window axis="false">: the X/Y/Z axes hidden
    start_time: float = 0.0               # <window time="T">: the scene opens at t = T s
    camera: CameraDesc | None = None      # None: frame the scene (decided when building)
    lights: list[LightDesc] = field(default_factory=list)
    groups: list[GroupDesc] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)   # every XML file read, includes too
