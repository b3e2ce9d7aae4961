"""The components: small slotted dataclasses of plain data.

They hold handles (ints) into the mesh and texture stores, never geometry.  ``WorldTransform``
and ``BoundingSphere`` hold *views* into the scene's dense per-frame arrays (see
:mod:`engine.ecs.arrays`), so they are current after every ``Scene.update`` without a per-entity
loop.  Groups and models are both entities; a model's world matrix is its group's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.core.errors import SourcePos


@dataclass(slots=True)
class Group:
    """Marker: the entity is a group (a node of the hierarchy)."""


@dataclass(slots=True)
class Player:
    """Marker: root group of the third-person camera's player."""


@dataclass(slots=True)
class Parent:
    entity: int


@dataclass(slots=True)
class Transform:
    """The ordered local steps (engine.core.steps), static or timed; applied in order."""

    steps: tuple = ()


@dataclass(slots=True)
class WorldTransform:
    """(4, 4) float64 world matrix: a view into the scene's dense world array."""

    matrix: np.ndarray


@dataclass(slots=True)
class Mesh:
    handle: int


@dataclass(slots=True)
class Texture:
    handle: int


@dataclass(slots=True)
class Material:
    """Colours as float RGB (XML 0-255 / 255, unclamped) and the Phong shininess."""

    diffuse: tuple = (200 / 255,) * 3
    ambient: tuple = (50 / 255,) * 3
    specular: tuple = (0.0, 0.0, 0.0)
    emissive: tuple = (0.0, 0.0, 0.0)
    shininess: float = 0.0
    given: bool = False      # written by the scene: a scene without lights shows its diffuse


@dataclass(slots=True)
class Name:
    name: str


@dataclass(slots=True)
class BoundingSphere:
    """World-space sphere (cx, cy, cz, r): a (4,) view into the dense arrays.  A negative radius
    means the entity has no geometry (an empty group)."""

    sphere: np.ndarray

    @property
    def center(self) -> np.ndarray:
        return self.sphere[:3]

    @property
    def radius(self) -> float:
        return float(self.sphere[3])


@dataclass(slots=True)
class Light:
    """kind: 'directional' (direction points towards the light), 'point' or 'spot'."""

    kind: str
    position: np.ndarray
    direction: np.ndarray
    cutoff_deg: float = 10.0


@dataclass(slots=True)
class Camera:
    """kind: 'orbital', 'free' or 'thirdperson' (``player`` = the player's root entity)."""

    position: np.ndarray
    look_at: np.ndarray
    up: np.ndarray
    fov_deg: float = 60.0
    near: float = 1.0
    far: float = 1000.0
    kind: str = "orbital"
    player: int | None = None


@dataclass(slots=True)
class Source:
    """Where the entity was declared, for messages."""

    pos: SourcePos | None
