"""The per-frame systems, in their fixed order: animation -> transforms -> bounds -> culling.

Each is an esper Processor with one ``process(t)`` that calls one kernel of the scene's dense
arrays (engine.ecs.arrays); none loops over entities in Python.  ``Scene.update(t)`` runs them
in stage order and records each one's time in ``Scene.timings``.
"""

from __future__ import annotations

import esper

#: Stage order, highest first (as esper orders processors by priority).
STAGES = {"animation": 40, "transforms": 30, "bounds": 20, "culling": 10}


class AnimationSystem(esper.Processor):
    """Timed rotations, Catmull-Rom translations and timed scales -> local matrices."""

    priority = STAGES["animation"]

    def __init__(self, scene):
        self.scene = scene

    def process(self, t: float) -> None:
        self.scene.arrays.animate(t)


class TransformSystem(esper.Processor):
    """world = parent @ local for the rows that can move (static subtrees were done once)."""

    priority = STAGES["transforms"]

    def __init__(self, scene):
        self.scene = scene

    def process(self, t: float) -> None:
        self.scene.arrays.propagate()


class BoundsSystem(esper.Processor):
    """World bounding spheres of models, then of groups around their children."""

    priority = STAGES["bounds"]

    def __init__(self, scene):
        self.scene = scene

    def process(self, t: float) -> None:
        self.scene.arrays.update_spheres()


class CullingSystem(esper.Processor):
    """Frustum test of every sphere; a group outside hides its whole subtree."""

    priority = STAGES["culling"]

    def __init__(self, scene):
        self.scene = scene

    def process(self, t: float) -> None:
        self.scene.arrays.cull(self.scene.clip_from_world())


DEFAULT_SYSTEMS = (AnimationSystem, TransformSystem, BoundsSystem, CullingSystem)
