"""Building a scene in Python: a small fluent layer over the :mod:`scene_desc` dataclasses.

There is one data model: the builder fills a :class:`SceneDesc` exactly as the XML reader would,
so a built scene can be loaded directly (``engine.ecs.Scene(builder.build())``) or written with
:func:`engine.io.scene_write.write_scene` and read back to the same description.  ::

    scene = SceneBuilder("out/scene.xml", window=(800, 600))
    scene.camera((10, 8, 10), (0, 0, 0)).point_light((0, 5, 0))
    box = scene.group().translate(0, 1, 0).timed_rotate(8, 0, 1, 0)
    box.model("box.3d", name="crate", texture="crate.png", material=material(diffuse=(255, 0, 0)))
    scene.write()

Values are checked when they are given, with the reader's rules (finite numbers, a non-zero
axis, at least 4 curve points, time > 0, a positive window, 0 < fov < 180, ...), so a mistake is
reported at the call that made it rather than when the file is read.  Every refusal is a
:class:`UsageError`.  Units are the XML's: degrees, seconds, colours 0-255.

Model and texture paths are as the XML would write them: relative to the scene file's folder
(the folder of ``path``).  Writing the scene elsewhere rebases them (see :mod:`scene_write`).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from engine.core.errors import UsageError
from engine.core.steps import (
    CurveTranslate, GrowScale, Rotate, Scale, TimedRotate, TimedScale, Translate,
)
from engine.io.scene_desc import (
    DEFAULT_AMBIENT, DEFAULT_DIFFUSE, DEFAULT_FAR, DEFAULT_FOV, DEFAULT_NEAR, DEFAULT_SPOT_CUTOFF,
    AssetRef, CameraDesc, GroupDesc, LightDesc, MaterialDesc, ModelDesc, SceneDesc,
)
from engine.io.scene_schema import MAX_WINDOW_SIDE  # the reader's limit
from engine.io.scene_write import check_text, write_scene

_CAMERA_KINDS = ("orbital", "free", "thirdperson")


def _float(value, what: str) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise UsageError(f"{what} must be a number, got {value!r}") from None


def _finite(values, n: int, what: str) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise UsageError(f"{what} must be {n} numbers, got {values!r}") from None
    if arr.size != n:
        raise UsageError(f"{what} takes {n} numbers, got {arr.size}")
    if not np.isfinite(arr).all():
        raise UsageError(f"{what} must be finite numbers, got {arr.reshape(-1).tolist()}")
    return arr.reshape(n)


def _nonzero(values, what: str) -> np.ndarray:
    arr = _finite(values, 3, what)
    if not arr.any():
        raise UsageError(f"{what} must not be (0, 0, 0)")
    return arr


def _period(seconds, what: str) -> float:
    value = _float(seconds, f"{what} time")
    if not (math.isfinite(value) and value > 0):
        raise UsageError(f"{what} time must be > 0 seconds, got {seconds!r}")
    return value


def _curve(points, what: str) -> np.ndarray:
    try:
        arr = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise UsageError(f"{what} points must be (N, 3) numbers") from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise UsageError(f"{what} points must be (N, 3), got shape {arr.shape}")
    if len(arr) < 4:
        raise UsageError(f"{what} needs at least 4 points (a closed Catmull-Rom curve), "
                         f"got {len(arr)}")
    if not np.isfinite(arr).all():
        raise UsageError(f"{what} points must be finite")
    return arr


def material(diffuse=None, ambient=None, specular=None, emissive=None,
             shininess: float = 0.0) -> MaterialDesc:
    """A material from 0-255 RGB triples, as ``<color>`` writes them; None keeps the default
    (diffuse 200, ambient 50, specular 0, emissive 0)."""
    def rgb(value, default, name):
        if value is None:
            return tuple(default)
        return tuple(float(v) / 255.0 for v in _finite(value, 3, f"material {name}"))

    shine = _float(shininess, "material shininess")
    if not math.isfinite(shine):
        raise UsageError(f"material shininess must be a finite number, got {shininess!r}")
    return MaterialDesc(rgb(diffuse, DEFAULT_DIFFUSE, "diffuse"),
                        rgb(ambient, DEFAULT_AMBIENT, "ambient"),
                        rgb(specular, (0.0, 0.0, 0.0), "specular"),
                        rgb(emissive, (0.0, 0.0, 0.0), "emissive"), shine)


class GroupBuilder:
    """Adds transform steps (in order), models and child groups to one :class:`GroupDesc`.

    Step and model methods return the builder itself, for chaining; :meth:`group` returns the
    new child's builder.
    """

    __slots__ = ("_base", "desc")

    def __init__(self, desc: GroupDesc, base: Path):
        self.desc = desc
        self._base = base

    def step(self, step) -> GroupBuilder:
        """Append a prepared step (one of :mod:`engine.core.steps`)."""
        self.desc.steps = (*self.desc.steps, step)
        return self

    def translate(self, x: float = 0.0, y: float = 0.0, z: float = 0.0) -> GroupBuilder:
        return self.step(Translate(_finite((x, y, z), 3, "translate")))

    def rotate(self, angle_deg: float, x: float = 0.0, y: float = 1.0,
               z: float = 0.0) -> GroupBuilder:
        """A static rotation of ``angle_deg`` degrees about (x, y, z), right-hand rule."""
        angle = _finite((angle_deg,), 1, "rotate angle")[0]
        return self.step(Rotate(float(angle), _nonzero((x, y, z), "rotate axis")))

    def scale(self, x: float, y: float | None = None, z: float | None = None) -> GroupBuilder:
        """Scale by (x, y, z); ``scale(s)`` is uniform."""
        y = x if y is None else y
        z = x if z is None else z
        return self.step(Scale(_finite((x, y, z), 3, "scale")))

    def timed_rotate(self, period: float, x: float = 0.0, y: float = 1.0, z: float = 0.0,
                     clockwise: bool = False) -> GroupBuilder:
        """A full turn about (x, y, z) every ``period`` seconds."""
        return self.step(TimedRotate(_period(period, "rotate"), _nonzero((x, y, z), "rotate axis"),
                                     bool(clockwise)))

    def curve_translate(self, period: float, points, align: bool | str = False) -> GroupBuilder:
        """Move along the closed Catmull-Rom loop through ``points`` (N >= 4, (N, 3)) once every
        ``period`` seconds; ``align`` True turns the model's +X along the path, "outward" away
        from the origin (the parent frame's)."""
        outward = align == "outward"
        if isinstance(align, str) and not outward:
            raise UsageError(f"align must be True, False or 'outward', got {align!r}")
        return self.step(CurveTranslate(_period(period, "translate"),
                                        _curve(points, "translate"), bool(align) and not outward,
                                        outward))

    def timed_scale(self, period: float, points) -> GroupBuilder:
        """Scale factors along the closed Catmull-Rom loop through ``points`` (N >= 4)."""
        return self.step(TimedScale(_period(period, "scale"), _curve(points, "scale")))

    def grow_scale(self, period: float, x: float = 1.0, y: float = 1.0,
                   z: float = 1.0) -> GroupBuilder:
        """Scale factors growing linearly from 0 to (x, y, z) over ``period`` seconds, then
        held (``<scale time x y z/>`` without points)."""
        return self.step(GrowScale(_period(period, "scale"), _finite((x, y, z), 3, "scale")))

    def model(self, file: str | os.PathLike, name: str = "",
              texture: str | os.PathLike | None = None,
              material: MaterialDesc | None = None) -> GroupBuilder:
        """A model of this group: ``file`` and ``texture`` relative to the scene's folder."""
        path = check_text(os.fspath(file), "model file")
        if not path.strip():
            raise UsageError("model file is empty")
        ref = AssetRef(path, self._base)
        tex = None
        if texture is not None:
            tex_path = check_text(os.fspath(texture), "model texture")
            if not tex_path.strip():
                raise UsageError("model texture is empty")
            tex = AssetRef(tex_path, self._base)
        model = ModelDesc(ref, name=check_text(name, "model name"), texture=tex,
                          material=MaterialDesc() if material is None else material)
        self.desc.models.append(model)
        return self

    def group(self) -> GroupBuilder:
        """A new child group (its transform is relative to this one)."""
        child = GroupDesc()
        self.desc.children.append(child)
        return GroupBuilder(child, self._base)


class SceneBuilder:
    """Builds one :class:`SceneDesc` (``.desc``) for the file ``path``; see the module docstring.

    Camera and light methods return the builder; :meth:`group` returns the new group's builder.
    :meth:`build` returns the description itself (not a copy): later calls keep changing it.
    """

    def __init__(self, path: str | os.PathLike = "scene.xml", window: tuple[int, int] = (512, 512)):
        self.desc = SceneDesc(path=Path(path))
        self._base = self.desc.path.parent
        self.window(*window)

    def window(self, width: int, height: int, axes: bool = True,
               time: float = 0.0) -> SceneBuilder:
        """The window's size; ``axes`` False hides the X/Y/Z axes (``axis="false"``); the
        scene opens at ``time`` seconds (``time="..."``)."""
        start = _float(time, "window time")
        if not math.isfinite(start):
            raise UsageError(f"window time must be finite, got {time!r}")
        sides = []
        for side, value in (("width", width), ("height", height)):
            number = _float(value, f"window {side}")
            if not (number.is_integer() and 0 < number <= MAX_WINDOW_SIDE):
                raise UsageError(f"window {side} must be a positive integer (at most "
                                 f"{MAX_WINDOW_SIDE}), got {value!r}")
            sides.append(int(number))
        self.desc.window = (sides[0], sides[1])
        self.desc.axes, self.desc.start_time = bool(axes), start
        return self

    def camera(self, position, look_at, up=(0.0, 1.0, 0.0), fov: float = DEFAULT_FOV,
               near: float = DEFAULT_NEAR, far: float = DEFAULT_FAR,
               kind: str = "orbital") -> SceneBuilder:
        """The camera: ``kind`` orbital, free or thirdperson (then give it a :meth:`player`)."""
        if kind not in _CAMERA_KINDS:
            raise UsageError(f"camera kind must be one of {', '.join(_CAMERA_KINDS)}, got {kind!r}")
        fov, near, far = _finite((fov, near, far), 3, "camera projection (fov, near, far)")
        if not 0 < fov < 180:
            raise UsageError("camera fov must be between 0 and 180 degrees (exclusive), got "
                             f"{fov:g}")
        if not (near > 0 and far > near):
            raise UsageError(f"camera needs 0 < near < far, got near={near:g} far={far:g}")
        self.desc.camera = CameraDesc(_finite(position, 3, "camera position"),
                                      _finite(look_at, 3, "camera lookAt"),
                                      _nonzero(up, "camera up"), float(fov), float(near),
                                      float(far), kind)
        return self

    def player(self) -> GroupBuilder:
        """The player group of a third-person camera (its root group, walked with WASD)."""
        cam = self.desc.camera
        if cam is None or cam.kind != "thirdperson":
            raise UsageError('only a camera of kind "thirdperson" has a player')
        if cam.player is None:
            cam.player = GroupDesc()
        return GroupBuilder(cam.player, self._base)

    def point_light(self, position) -> SceneBuilder:
        self.desc.lights.append(LightDesc("point", position=_finite(position, 3, "light position")))
        return self

    def directional_light(self, direction) -> SceneBuilder:
        """A directional light; ``direction`` points towards the light."""
        self.desc.lights.append(LightDesc("directional",
                                          direction=_nonzero(direction, "light direction")))
        return self

    def spot_light(self, position, direction, cutoff: float = DEFAULT_SPOT_CUTOFF) -> SceneBuilder:
        """A spot light at ``position`` shining along ``direction``, ``cutoff`` degrees wide."""
        cut = _float(cutoff, "spot cutoff")
        if not 0 < cut <= 180:
            raise UsageError(f"spot cutoff must be in (0, 180] degrees, got {cutoff!r}")
        self.desc.lights.append(LightDesc("spot", position=_finite(position, 3, "light position"),
                                          direction=_nonzero(direction, "light direction"),
                                          cutoff_deg=cut))
        return self

    def group(self) -> GroupBuilder:
        """A new top-level group."""
        group = GroupDesc()
        self.desc.groups.append(group)
        return GroupBuilder(group, self._base)

    def build(self) -> SceneDesc:
        """The description.  Raises UsageError for a third-person camera without a player."""
        cam = self.desc.camera
        if cam is not None and cam.kind == "thirdperson" and cam.player is None:
            raise UsageError('a camera of kind "thirdperson" needs a player() group')
        return self.desc

    def write(self, path: str | os.PathLike | None = None, comment: str | None = None) -> Path:
        """Write the scene (to its own path by default) atomically; returns the path."""
        return write_scene(self.build(), path, comment)
