"""Scene description -> esper entities (and the meshes and textures they use).

Runs inside the scene's own esper world (the caller switches to it).  Groups and models become
entities; each model's mesh and texture files are loaded once through the AssetCache and stored
once in the MeshStore/TextureStore, whatever number of entities share them.
"""

from __future__ import annotations

import logging

import esper
import numpy as np

from engine.core.camera import camera_problem
from engine.ecs.components import (
    Camera, Group, Light, Material, Mesh, Name, Parent, Player, Source, Texture, Transform,
)
from engine.core.errors import MissingFileError
from engine.ecs.stores import MeshStore, TextureStore
from engine.io.assets import AssetCache
from engine.io.scene_desc import CameraDesc, GroupDesc, SceneDesc

log = logging.getLogger("engine.ecs")


class Builder:
    """Creates the entities of one scene; keeps the path -> handle maps for deduplication."""

    def __init__(self, assets: AssetCache, meshes: MeshStore, textures: TextureStore):
        self.assets, self.meshes, self.textures = assets, meshes, textures
        #: models left out because their file is missing (each said once per file)
        self.skipped_models = 0
        self._missing_said: set[str] = set()
        self._mesh_handles: dict[str, int] = {}
        self._texture_handles: dict[str, int] = {}

    def scene(self, desc: SceneDesc) -> int | None:
        """All groups and lights of ``desc``; returns the player's root entity, if any."""
        for group in desc.groups:
            self.group(group, None)
        for light in desc.lights:
            esper.create_entity(Light(light.kind, np.asarray(light.position, np.float64),
                                      np.asarray(light.direction, np.float64), light.cutoff_deg),
                                Source(light.pos))
        if desc.camera is not None and desc.camera.player is not None:
            player = self.group(desc.camera.player, None)
            esper.add_component(player, Player())
            return player
        return None

    def group(self, desc: GroupDesc, parent: int | None) -> int:
        components = [Group(), Transform(tuple(desc.steps)), Source(desc.pos)]
        if parent is not None:
            components.append(Parent(parent))
        entity = esper.create_entity(*components)
        for model in desc.models:
            self.model(model, entity)
        for child in desc.children:
            self.group(child, entity)
        return entity

    def model(self, desc, parent: int) -> int | None:
        """The model's entity, or None when its file is missing: a warning (an error with
        --strict) and the model is skipped, as a missing texture falls back."""
        try:
            key, mesh = self.assets.mesh(desc.file)
        except MissingFileError as exc:
            self.skipped_models += 1
            if desc.file.path not in self._missing_said:
                self._missing_said.add(desc.file.path)
                log.warning("%s; the model is skipped", exc)
            return None
        handle = self._mesh_handles.get(key)
        if handle is None:
            handle = self._mesh_handles[key] = self.meshes.add(mesh, key)
        m = desc.material
        components = [Mesh(handle), Parent(parent), Source(desc.pos),
                      Material(tuple(m.diffuse), tuple(m.ambient), tuple(m.specular),
                               tuple(m.emissive), float(m.shininess), bool(m.given))]
        if desc.name:
            components.append(Name(desc.name))
        if desc.texture is not None:
            components.append(Texture(self._texture(desc.texture)))
        return esper.create_entity(*components)

    def _texture(self, ref) -> int:
        key, image = self.assets.texture(ref)
        if image is None:
            return self.textures.fallback()
        handle = self._texture_handles.get(key)
        if handle is None:
            handle = self._texture_handles[key] = self.textures.add(image, key)
        return handle


def camera_component(desc: CameraDesc | None, player: int | None, bounds) -> Camera:
    """The scene's camera; with no <camera>, one that frames the scene's bounding sphere
    ``bounds`` = (centre (3,), radius) from the (1, 1, 1) direction with a 60 degree view."""
    if desc is not None:
        problem = camera_problem(desc.position, desc.look_at, desc.up, desc.fov_deg, desc.near,
                                 desc.far)
        if not problem:
            return Camera(np.asarray(desc.position, np.float64),
                          np.asarray(desc.look_at, np.float64), np.asarray(desc.up, np.float64),
                          desc.fov_deg, desc.near, desc.far, desc.kind, player)
        where = f"{desc.pos}: " if desc.pos else ""
        log.warning("%sthe camera cannot make an image (%s); framing the scene instead", where,
                    problem)
    center, radius = bounds
    radius = radius if radius > 0 else 1.0
    distance = radius / np.sin(np.radians(30.0)) * 1.1
    eye = center + distance * np.ones(3) / np.sqrt(3.0)
    near = max(distance - 2 * radius, distance * 1e-3)
    kind = desc.kind if desc is not None else "orbital"
    return Camera(eye, np.asarray(center, np.float64), np.array([0.0, 1.0, 0.0]), 60.0, near,
                  distance + 2 * radius, kind, player)
