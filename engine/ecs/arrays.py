"""Dense per-frame arrays derived from the esper world: what the systems work on.

esper components stay the authority; these arrays are rebuilt from them when the world changes
and updated in place every frame, only where something can change.  A group is *dynamic* when it
or an ancestor has a timed step; static groups get their world matrices and spheres once.

Groups (G rows) are ordered by depth, and within a depth the dynamic ones first, so each level's
moving rows are one contiguous slice: ``world[s:e] = world[parent[s:e]] @ local[s:e]`` is one
batched product per level.  Models (M entries) have no transform of their own -- a model's world
matrix is its group's -- so they are a separate table pointing at their group's row, the moving
ones first.

    group:  entity, parent (-1 roots), depth (G,) int64 · local, world (G, 4, 4) float64
    model:  model_entity, model_group, model_mesh (M,) int64
    spheres (G + M, 4) float64 world (cx, cy, cz, r): groups first, then models; r < 0 = empty
    visible (G + M,) bool after culling
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.core.bounds import MergePlan, transform_spheres
from engine.core.frustum import frustum_planes, spheres_in_frustum
from engine.core.steps import is_timed
from engine.core.transforms import identities
from engine.ecs.animation import AnimationProgram, static_local


@dataclass(slots=True)
class GroupSpec:
    entity: int
    parent: int | None   # parent *entity*, None for a root
    steps: tuple = ()
    driven: bool = False  # its local matrix is set from outside every frame (the player)


@dataclass(slots=True)
class ModelSpec:
    entity: int
    group: int           # group entity
    mesh: int


class SceneArrays:
    """The dense state of one scene (see the module docstring)."""

    def __init__(self, groups: list[GroupSpec], models: list[ModelSpec],
                 mesh_centers: np.ndarray, mesh_radii: np.ndarray):
        self.mesh_centers = np.asarray(mesh_centers, np.float64).reshape(-1, 3)
        self.mesh_radii = np.asarray(mesh_radii, np.float64).reshape(-1)
        self._order_groups(groups)
        self._order_models(models)
        g, m = len(self.entity), len(self.model_entity)
        self.local = identities(g)
        static = [i for i in range(g) if self.steps[i] and i not in self._animated_set]
        for i in static:
            self.local[i] = static_local(self.steps[i])
        self.program = AnimationProgram(self.animated, [self.steps[i] for i in self.animated])
        # driven rows (the player): local = placement (set from outside) @ the group's own steps
        self.driven_rows = np.flatnonzero(self._driven)
        self.placement = identities(len(self.driven_rows))
        self._driven_own = self.local[self.driven_rows].copy()
        self._driven_timed = np.isin(self.driven_rows, self.animated)
        self.world = identities(g)
        self.spheres = np.zeros((g + m, 4))
        self.spheres[:, 3] = -1.0
        self.visible = np.ones(g + m, dtype=bool)
        self._plan_merges()
        # Everything once at t = 0; afterwards only what can move.
        self.animate(0.0)
        self.propagate(every=True)
        self.update_spheres(every=True)

    # ------------------------------------------------------------------ building

    def _order_groups(self, groups: list[GroupSpec]) -> None:
        index = {s.entity: i for i, s in enumerate(groups)}
        parent = np.array([index[s.parent] if s.parent is not None else -1 for s in groups],
                          dtype=np.int64)
        depth = np.zeros(len(groups), dtype=np.int64)
        timed = np.array([any(is_timed(x) for x in s.steps) for s in groups], dtype=bool)
        dynamic = timed | np.array([s.driven for s in groups], dtype=bool)
        for i in _parents_first(parent):
            if parent[i] >= 0:
                depth[i] = depth[parent[i]] + 1
                dynamic[i] |= dynamic[parent[i]]
        order = np.lexsort((np.arange(len(groups)), ~dynamic, depth))  # depth, dynamic first
        new_of_old = np.empty(len(groups), dtype=np.int64)
        new_of_old[order] = np.arange(len(groups))
        self.entity = np.array([groups[i].entity for i in order], dtype=np.int64)
        self.parent = np.where(parent[order] >= 0, new_of_old[np.maximum(parent[order], 0)], -1)
        self.depth, self.dynamic = depth[order], dynamic[order]
        self._driven = np.array([s.driven for s in groups], dtype=bool)[order]
        self.steps = [groups[i].steps for i in order]
        self.animated = np.flatnonzero(timed[order])
        self._animated_set = set(self.animated.tolist())
        self.row_of = {int(e): i for i, e in enumerate(self.entity)}
        n_levels = int(depth.max(initial=-1)) + 1
        starts = np.searchsorted(self.depth, np.arange(n_levels + 1))
        # (start, end of the dynamic rows, end) of every level
        self.levels = [(int(s), int(s + self.dynamic[s:e].sum()), int(e))
                       for s, e in zip(starts[:-1], starts[1:])]

    def _order_models(self, models: list[ModelSpec]) -> None:
        group = np.array([self.row_of[s.group] for s in models], dtype=np.int64)
        moving = self.dynamic[group] if len(group) else np.zeros(0, bool)
        order = np.lexsort((group, ~moving)) if len(group) else np.zeros(0, np.int64)
        self.model_entity = np.array([models[i].entity for i in order], dtype=np.int64)
        self.model_group = group[order]
        self.model_mesh = np.array([models[i].mesh for i in order], dtype=np.int64)
        self.moving_models = int(moving.sum())

    def _plan_merges(self) -> None:
        """Per level, deepest first: which sphere rows enclose which, for the groups whose sphere
        can change (every frame) and for all groups (once)."""
        g = len(self.entity)
        child_parent = np.concatenate([self.parent, self.model_group])  # parent group of each sphere
        parent_depth = np.where(child_parent >= 0, self.depth[np.maximum(child_parent, 0)], -1)
        sphere_dynamic = self.dynamic.copy()
        for i in np.flatnonzero(self.dynamic)[::-1]:  # deepest first: mark the ancestors
            p = self.parent[i]
            while p >= 0 and not sphere_dynamic[p]:
                sphere_dynamic[p] = True
                p = self.parent[p]
        # A model alone in its group has its group's sphere: culling tests the group only.
        children = np.bincount(child_parent[child_parent >= 0], minlength=g)
        self._shared_models = np.flatnonzero(children[self.model_group] == 1)
        self._own_models = g + np.flatnonzero(children[self.model_group] != 1)
        self.merges_all, self.merges_dynamic = [], []
        for d in range(len(self.levels) - 1, -1, -1):
            kids = np.flatnonzero((child_parent >= 0) & (parent_depth == d))
            kids = kids[np.argsort(child_parent[kids], kind="stable")]
            for plan, keep in ((self.merges_all, None), (self.merges_dynamic, sphere_dynamic)):
                k = kids if keep is None else kids[keep[child_parent[kids]]]
                if len(k):
                    parents, starts = np.unique(child_parent[k], return_index=True)
                    plan.append(MergePlan(k, starts, parents))
        self._g = g

    # ------------------------------------------------------------------ per-frame kernels

    def animate(self, t: float) -> None:
        """Local matrices of the groups with timed steps at time t, and of the driven ones."""
        if len(self.animated):
            self.program.write(self.local, t)
        if len(self.driven_rows):
            own = self._driven_own.copy()
            own[self._driven_timed] = self.local[self.driven_rows[self._driven_timed]]
            self.local[self.driven_rows] = self.placement @ own

    def propagate(self, every: bool = False) -> None:
        """world = parent world @ local, one batched product per level (moving rows only)."""
        for s, dyn_end, e in self.levels:
            end = e if every else dyn_end
            if end == s:
                continue
            p = self.parent[s:end]
            if p[0] < 0:  # level 0: roots
                self.world[s:end] = self.local[s:end]
            else:
                np.matmul(self.world[p], self.local[s:end], out=self.world[s:end])

    def update_spheres(self, every: bool = False) -> None:
        """Model spheres (mesh sphere through the group's world matrix), then group spheres
        around their children, deepest level first."""
        g = self._g
        m = len(self.model_entity) if every else self.moving_models
        if m:
            mesh = self.model_mesh[:m]
            c, r = transform_spheres(self.world[self.model_group[:m]], self.mesh_centers[mesh],
                                     self.mesh_radii[mesh])
            self.spheres[g:g + m, :3] = c
            self.spheres[g:g + m, 3] = np.where(self.mesh_radii[mesh] < 0, -1.0, r)
        for plan in self.merges_all if every else self.merges_dynamic:
            plan.apply(self.spheres)

    def overflowing_group(self, every: bool = False) -> int | None:
        """The group row of the first model whose sphere is not finite (its transform
        overflowed), among the moving models (or all, with ``every``); None when there is none.
        One sum over the spheres in the common case: no per-frame scan of every matrix."""
        g = self._g
        m = len(self.model_entity) if every else self.moving_models
        spheres = self.spheres[g:g + m]
        with np.errstate(over="ignore", invalid="ignore"):
            if np.isfinite(spheres.sum()):
                return None
        bad = np.flatnonzero(~np.isfinite(spheres).all(axis=1))
        return int(self.model_group[bad[0]]) if len(bad) else None  # None: the sum overflowed

    def cull(self, clip_from_world: np.ndarray) -> np.ndarray:
        """visible (G + M,): the sphere meets the frustum and so do all its ancestors'.  In a
        scene where nothing moves the spheres are fixed, so the answer is kept while the camera
        stays."""
        key = np.asarray(clip_from_world, np.float64).tobytes()
        if key == self.__dict__.get("_culled_for") and not self.dynamic.any():
            return self.visible
        self._culled_for = key
        self.cull_count = self.__dict__.get("cull_count", 0) + 1  # a new answer (build_frame)
        planes = frustum_planes(clip_from_world)
        g = self._g
        vis = np.ones(len(self.spheres), dtype=bool)
        vis[:g] = spheres_in_frustum(planes, self.spheres[:g, :3], self.spheres[:g, 3])
        own = self._own_models
        if len(own):
            vis[own] = spheres_in_frustum(planes, self.spheres[own, :3], self.spheres[own, 3])
        for s, _, e in self.levels[1:]:
            vis[s:e] &= vis[self.parent[s:e]]
        vis[g:] &= vis[self.model_group]  # models sharing their group's sphere take its answer
        self.visible = vis
        return vis

    @property
    def model_visible(self) -> np.ndarray:
        return self.visible[self._g:]


def _parents_first(parent: np.ndarray):
    """Row indices so that every parent comes before its children (input order is arbitrary)."""
    children: dict[int, list[int]] = {}
    for i, p in enumerate(parent.tolist()):
        children.setdefault(p, []).append(i)
    stack = list(reversed(children.get(-1, [])))
    while stack:
        i = stack.pop()
        yield i
        stack.extend(reversed(children.get(i, [])))
