"""``Scene``: the one handle a caller needs -- load, update(t), ask what to draw, pick.

A Scene owns a named esper world and switches to it inside its own methods (restoring the
previous one), so two scenes in one process never see each other's entities and no caller needs
``esper.switch_world``.
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import time
from dataclasses import dataclass
from pathlib import Path

import esper
import numpy as np

from engine.core.bounds import merge_spheres
from engine.core.camera import look_at, perspective
from engine.core.console import KeptWarnings
from engine.core.errors import FormatError
from engine.core.memory import collector_paused, retain_freed_memory
from engine.ecs.arrays import GroupSpec, ModelSpec, SceneArrays
from engine.ecs.build import Builder, camera_component
from engine.ecs.cameras import player_placement
from engine.ecs.components import (
    BoundingSphere, Camera, Group, Light, Material, Mesh, Name, Parent, Player, Source, Texture,
    Transform, WorldTransform,
)
from engine.ecs.stores import MeshStore, TextureStore
from engine.ecs.systems import DEFAULT_SYSTEMS
from engine.io.assets import AssetCache
from engine.io.budget import check_scene
from engine.io.scene_desc import SceneDesc

_world_ids = itertools.count(1)
log = logging.getLogger("engine.ecs")


#: the largest material value (colour component or shininess) drawn
MATERIAL_LIMIT = 1e6


@dataclass(frozen=True, slots=True)
class Picked:
    entity: int
    name: str


class Scene:
    """A loaded scene.  Build with :func:`load_scene` (or ``Scene(desc)`` from a description)."""

    def __init__(self, desc: SceneDesc, assets: list[Path] | None = None,
                 backend: str | None = None, mipmaps: bool = True):
        retain_freed_memory()  # per-frame temporaries are reused, not faulted in every frame
        self.desc = desc
        self.path = desc.path
        self.assets = [Path(a) for a in assets or []]  # the search folders (a render farm's)
        self.window = desc.window
        #: width / height the camera projects to (the window's, or a render's size)
        self.aspect = desc.window[0] / desc.window[1]
        self.warnings = list(desc.warnings)
        self.meshes, self.textures = MeshStore(), TextureStore()
        self._world = f"engine.scene.{next(_world_ids)}"
        self.timings: dict[str, float] = {}
        self._overflow_said, self._overflow_checked = False, False
        cache = AssetCache(assets)
        # over the memory budget (with ``backend``'s texture copies when it is known): refused
        # before a model is parsed or an image decoded
        check_scene(cache.cost(desc), desc.path, backend)
        cache.prefetch_textures(mipmaps)  # decoded (and mipmapped) beside the building
        try:
            with self.active():
                builder = Builder(cache, self.meshes, self.textures)
                player = builder.scene(desc)
                #: models whose file is missing: warned about and left out
                self.skipped_models = builder.skipped_models
                self._rebuild()
                self._camera = camera_component(desc.camera, player, self.bounds())
                self.camera_entity = esper.create_entity(self._camera)
        except BaseException:
            cache.finish(cancel=True)
            raise
        cache.finish()  # no thread outlives the load
        if self._camera.player is not None:  # where the window's camera starts it, for renders
            self.set_player_matrix(player_placement(self._camera))
        self.systems = sorted((system(self) for system in DEFAULT_SYSTEMS),
                              key=lambda s: -s.priority)

    # ------------------------------------------------------------------ world access

    @contextlib.contextmanager
    def active(self):
        """Make this scene's esper world current for the block (then restore the previous)."""
        previous = esper.current_world
        esper.switch_world(self._world)
        try:
            yield
        finally:
            esper.switch_world(previous)

    def query(self, *component_types):
        """The entities having every given component type, in this scene's world: a list of
        (entity, component) for one type, (entity, (c1, c2, ...)) for several."""
        with self.active():
            if len(component_types) == 1:
                return list(esper.get_component(component_types[0]))
            return [(e, tuple(c)) for e, c in esper.get_components(*component_types)]

    def component(self, entity: int, component_type):
        """The component of an entity, or None."""
        with self.active():
            return esper.try_component(entity, component_type)

    def close(self) -> None:
        """Forget this scene's world (the Scene is unusable afterwards)."""
        if esper.current_world == self._world:
            esper.switch_world("default")
        with contextlib.suppress(KeyError, PermissionError):
            esper.delete_world(self._world)

    # ------------------------------------------------------------------ dense arrays

    def _rebuild(self) -> None:
        """Derive the dense arrays from the components (after loading or editing), and attach
        the WorldTransform / BoundingSphere views to every group and model."""
        self._overflow_checked = False  # new rows: look at every model once more
        parent_of = {e: p.entity for e, p in esper.get_component(Parent)}
        players = {e for e, _ in esper.get_component(Player)}
        groups = [GroupSpec(e, parent_of.get(e), t.steps, driven=e in players)
                  for e, (_, t) in esper.get_components(Group, Transform)]
        models = [ModelSpec(e, parent_of[e], m.handle) for e, m in esper.get_component(Mesh)]
        with np.errstate(over="ignore", invalid="ignore"):  # overflows are said by update()
            arrays = self.arrays = SceneArrays(groups, models, self.meshes.centers,
                                               self.meshes.radii)
        if getattr(self, "_player_placement", None) is not None:
            self.set_player_matrix(self._player_placement)
        n_groups = len(arrays.entity)
        for row, entity in enumerate(arrays.entity.tolist()):
            esper.add_component(entity, WorldTransform(arrays.world[row]))
            esper.add_component(entity, BoundingSphere(arrays.spheres[row]))
        for i, entity in enumerate(arrays.model_entity.tolist()):
            esper.add_component(entity, WorldTransform(arrays.world[arrays.model_group[i]]))
            esper.add_component(entity, BoundingSphere(arrays.spheres[n_groups + i]))
        self._fill_model_tables()

    def _fill_model_tables(self) -> None:
        """Materials and texture handles per model (in the arrays' model order), for batching
        without esper lookups."""
        entities = self.arrays.model_entity
        self.materials = np.zeros((len(entities), 13))
        self.colour_given = np.zeros(len(entities), dtype=bool)
        self.texture_of = np.full(len(entities), -1, dtype=np.int64)
        self.name_of: dict[int, str] = {e: n.name for e, n in esper.get_component(Name)}
        index = {int(e): i for i, e in enumerate(entities)}
        for e, m in esper.get_component(Material):
            if e in index:
                self.materials[index[e]] = (*m.diffuse, *m.ambient, *m.specular, *m.emissive,
                                            m.shininess)
                self.colour_given[index[e]] = m.given
        # 1e308 is a valid XML number: held where float32 (the GPU, the raster stage) and the
        # lighting's products stay finite; past a million any colour or exponent looks the same
        np.clip(self.materials, -MATERIAL_LIMIT, MATERIAL_LIMIT, out=self.materials)
        for e, tex in esper.get_component(Texture):
            if e in index:
                self.texture_of[index[e]] = tex.handle
        #: a model with a texture or a colour of its own: polygon "auto" fills such a scene
        #: even without lights (it is not a phase 1-3 wireframe)
        self.has_surfaces = bool(self.colour_given.any() or (self.texture_of >= 0).any())

    # ------------------------------------------------------------------ per frame

    def update(self, t: float) -> None:
        """Run every system, in stage order, for time t (seconds, float64).

        Per-system wall times in milliseconds are left in ``self.timings`` (esper's own
        timed_process rounds to whole milliseconds, too coarse for a 3 ms frame)."""
        t = float(t)
        # a transform of huge but finite numbers (scales of 1e308 in a row) overflows: such a
        # group's matrices and spheres go non-finite, culling never counts it visible, and
        # the scene says so once instead of numpy printing warnings every frame
        with self.active(), np.errstate(over="ignore", invalid="ignore"):
            for system in self.systems:
                start = time.perf_counter()
                system.process(t)
                self.timings[type(system).__name__] = (time.perf_counter() - start) * 1e3
        if not self._overflow_said:  # the static rows once, then the moving ones
            row = self.arrays.overflowing_group(every=not self._overflow_checked)
            self._overflow_checked = True
            if row is not None:
                self._overflow_said = True
                source = self.component(int(self.arrays.entity[row]), Source)
                where = f"{source.pos}: " if source is not None and source.pos else ""
                log.warning("%sthis group's transform overflows float64 at t = %g s: it and "
                            "what it holds are not drawn", where, t)

    def set_player_matrix(self, matrix: np.ndarray) -> None:
        """Place the third-person player: its root group's matrix becomes ``matrix`` @ the
        group's own transform (as the original: translate(lookAt) rotate(heading) then the
        player's XML steps), from the next update.  Does nothing in a scene without a player."""
        player = self._camera.player
        if player is not None:
            row = self.arrays.row_of[player]
            k = int(np.searchsorted(self.arrays.driven_rows, row))
            self.arrays.placement[k] = matrix
            self._player_placement = np.array(matrix, np.float64)  # kept over a _rebuild

    @property
    def camera(self) -> Camera:
        """The scene camera's component (the object esper holds: edit it to move the camera)."""
        return self._camera

    def view_matrix_key(self) -> bytes:
        """The camera's position, lookAt and up as bytes: what the view matrix depends on."""
        cam = self.camera
        return b"".join(np.asarray(v, np.float64).tobytes()
                        for v in (cam.position, cam.look_at, cam.up))

    def view_matrix(self) -> np.ndarray:
        """The camera's view matrix (kept while the camera stays: culling and the frame both
        ask for it).  A copy, so a caller may change it."""
        key = self.view_matrix_key()
        if self.__dict__.get("_view_key") != key:
            cam = self.camera
            self._view_key, self._view = key, look_at(cam.position, cam.look_at, cam.up)
        return self._view.copy()

    def projection_matrix(self, aspect: float | None = None) -> np.ndarray:
        cam = self.camera
        return perspective(cam.fov_deg, aspect or self.aspect, cam.near, cam.far)

    def clip_from_world(self, aspect: float | None = None) -> np.ndarray:
        return self.projection_matrix(aspect) @ self.view_matrix()

    def lights(self) -> list[Light]:
        """The lights in the order the scene file gives them (entities are made in that order)."""
        return [light for _, light in sorted(self.query(Light), key=lambda pair: pair[0])]

    def bounds(self) -> tuple[np.ndarray, float]:
        """The sphere around every root's sphere: (centre (3,), radius; < 0 for an empty scene)."""
        roots = np.flatnonzero(self.arrays.parent < 0)  # group rows come first in spheres
        roots = roots[np.isfinite(self.arrays.spheres[roots]).all(axis=1)]  # overflowed: none
        if not len(roots):
            return np.zeros(3), -1.0
        c, r = merge_spheres(self.arrays.spheres[roots, :3], self.arrays.spheres[roots, 3],
                             np.array([0]))
        return c[0], float(r[0])

    @property
    def total_models(self) -> int:
        return len(self.arrays.model_entity)

    def visible_models(self) -> np.ndarray:
        """Indices into the model tables (model_entity, materials, texture_of, ...) of the
        models to draw after the last update's culling."""
        return np.flatnonzero(self.arrays.model_visible)

    @property
    def drawn_models(self) -> int:
        return int(self.arrays.model_visible.sum())

    def model_world(self, models: np.ndarray | None = None) -> np.ndarray:
        """World matrices (n, 4, 4) of the given models (all by default)."""
        group = self.arrays.model_group if models is None else self.arrays.model_group[models]
        return self.arrays.world[group]

    # ------------------------------------------------------------------ picking

    def pick(self, x: int, y: int, id_buffer: np.ndarray) -> Picked | None:
        """The entity drawn at pixel (x, y) of an id buffer filled by a backend.

        Coordinates are window pixels with (0, 0) at the top-left; the buffer is top row first
        (numpy convention), so the pixel is ``id_buffer[y, x]`` -- not the original's
        ``height - y`` read, which was one row off.  0 means background.
        """
        h, w = id_buffer.shape[:2]
        if not (0 <= x < w and 0 <= y < h):
            return None
        entity = int(id_buffer[y, x])
        if entity <= 0:
            return None
        return Picked(entity, self.name_of.get(entity, ""))


def load_scene(path, assets: list[Path] | None = None, strict: bool = False,
               backend: str | None = None, mipmaps: bool = True) -> Scene:
    """Read an XML world file and build its Scene.

    ``strict``: what would be a warning is an error, also while building (a missing texture,
    one downscaled): the first such warning is raised as a FormatError instead of printed.

    ``backend``: the backend that will draw it, when known: its copies of the textures count
    in the memory budget checked before loading.

    ``mipmaps``: the textures' mip levels are made while the scene is built (on threads of
    their own, ready for the first upload); False for a scene that will not be drawn.

    Raises:
        FormatError: the XML, an included file or a model file is broken or missing (the
            message names file:line:col).
    """
    with collector_paused():
        return _load_scene(path, assets, strict, backend, mipmaps)


def _load_scene(path, assets, strict: bool, backend, mipmaps: bool) -> Scene:
    from engine.io.scene_xml import read_scene

    desc = read_scene(path, strict=strict, assets=assets)
    if not strict:
        return Scene(desc, assets=assets, backend=backend, mipmaps=mipmaps)
    logger, seen = logging.getLogger("engine"), KeptWarnings()
    propagate, logger.propagate = logger.propagate, False
    logger.addHandler(seen)
    try:
        scene = Scene(desc, assets=assets, backend=backend, mipmaps=mipmaps)
    finally:
        logger.removeHandler(seen)
        logger.propagate = propagate
    if seen.messages:
        scene.close()
        raise FormatError(f"{seen.messages[0]} (an error with --strict)")
    return scene
