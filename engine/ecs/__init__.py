"""Scenes as esper entities, the dense per-frame arrays, and the systems that update them."""

from engine.ecs.components import (
    BoundingSphere, Camera, Group, Light, Material, Mesh, Name, Parent, Player, Source, Texture,
    Transform, WorldTransform,
)
from engine.ecs.scene import Picked, Scene, load_scene

__all__ = [
    "BoundingSphere", "Camera", "Group", "Light", "Material", "Mesh", "Name", "Parent", "Picked",
    "Player", "Scene", "Source", "Texture", "Transform", "WorldTransform", "load_scene",
]
