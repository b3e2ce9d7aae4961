"""FrameData: everything a backend needs to draw one frame, as plain arrays.

Backends see this, never the esper world.  Both backends consume the identical object, which is
what makes the soft-vs-gl agreement tests meaningful.

    view, projection      : (4, 4) float64, OpenGL conventions (engine.core.camera)
    Batch.models          : (n, 4, 4) float64 world matrices of the instances of one
                            (mesh, texture) pair; materials (n, 13) float64 = diffuse rgb,
                            ambient rgb, specular rgb, emissive rgb, shininess; ids (n,) uint32
    Lines.points          : (2K, 3) float64 segment end points in world space, colours (K, 3);
                            FrameData.overlays is a tuple of them (axes, near paths, normals)
    paths                 : PathDraw (engine.core.paths): loops uploaded once in their own
                            frames, with a level and a world-from-strip matrix per drawn loop
    bounds                : (n, 4) float64 spheres (centre, radius) drawn as three great circles
                            each in BOUNDS_COLOR (the gl backend instances one unit set)
    lights                : LightData arrays, world space (unaffected by group transforms)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from engine.core.depth import REVERSED_Z, depth_projection
from engine.core.transforms import cofactor3

POLYGON_MODES = ("auto", "fill", "line")
#: "phong" lights every fragment (SEED_FEATURES.md 4.6, the original engine's shaders);
#: "gouraud" lights the vertices and interpolates their clamped colours, as the fixed-function
#: pipeline that made the teacher's phase-4 screenshots (specular kept apart, as the textured
#: formula does: engine/backends/soft/shading.py).
SHADING_MODES = ("phong", "gouraud")
#: Texture minification: GL_LINEAR_MIPMAP_LINEAR, GL_LINEAR (level 0 only: the teacher's
#: unmipmapped look) or GL_NEAREST (magnification follows: nearest for "nearest", else linear).
TEXTURE_FILTERS = ("trilinear", "bilinear", "nearest")
#: A coarser level of detail is drawn when its geometric error covers at most this many pixels.
LOD_PIXELS = 0.5
#: Colour of the bounding-sphere overlay.
BOUNDS_COLOR = (1.0, 0.0, 0.0)
#: Segments per great circle of a drawn bounding sphere.
BOUNDS_SEGMENTS = 24
#: Lines.anchor: a line set spanning more than this many times its distance from the camera is
#: transformed relative to the camera rather than to its own centre.
ANCHOR_SPAN = 1000.0


@dataclass(slots=True)
class RenderOptions:
    """The render toggles shared by both backends and the window.

    polygon 'auto' draws an unlit white wireframe when the scene has no lights and no model
    with a texture or a colour of its own (the teacher's phase 1-3 look), and filled surfaces
    otherwise: lit when the scene has lights, else as OpenGL with lighting off (the texture
    times the model's colour, at full brightness).
    """

    polygon: str = "auto"
    cull_back: bool = True
    axes: bool = True
    curves: bool = True
    bounds: bool = False
    normals: bool = False
    lod: bool = True             # coarser meshes where the difference is under LOD_PIXELS
    shading: str = "phong"       # SHADING_MODES
    texture_filter: str = "trilinear"  # TEXTURE_FILTERS
    #: the window's way: a path level not yet sampled is drawn at the finest level sampled and
    #: sampled between frames (a fast first frame), and while the view moves the levels of
    #: detail go by their measured errors (engine.ecs.frame.choose_lods); False (renders,
    #: animations, checks): each frame samples what it needs and uses the levels' bounds, so a
    #: frame is a function of t alone, whatever came before
    progressive: bool = False

    def __post_init__(self):
        for name, allowed in (("polygon", POLYGON_MODES), ("shading", SHADING_MODES),
                              ("texture_filter", TEXTURE_FILTERS)):
            value = getattr(self, name)
            if value not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {value!r}")


@dataclass(slots=True)
class Batch:
    mesh: int
    texture: int            # -1: untextured
    models: np.ndarray      # (n, 4, 4)
    materials: np.ndarray   # (n, 13)
    ids: np.ndarray         # (n,) uint32 entity ids (0 is the background)
    #: both layers of a two-sided surface: back faces culled even with culling off (each layer
    #: shows its own side; both at one depth would z-fight)
    two_sided: bool = False
    #: (n, 3, 3) the models' normal matrices (transforms.cofactor3), made for all of a frame's
    #: batches in one call (eleven calls of a few hundred each cost the solar system 2 ms a
    #: frame); None: not made, see :meth:`normal_matrices`
    normals: np.ndarray | None = None

    def normal_matrices(self) -> np.ndarray:
        """``normals``, or cofactor3 of the models' 3x3 parts where they were not given."""
        if self.normals is None:
            self.normals = cofactor3(self.models[:, :3, :3])
        return self.normals


@dataclass(slots=True)
class Lines:
    """Line segments.  ``key``, when not None, promises that a later Lines with the same key
    holds the same segments: a backend may keep them uploaded and, while the camera and the
    viewport stay put, keep their rasterized pixels too (as for a keyed PathDraw)."""

    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))   # (2K, 3)
    colors: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))   # (K, 3)
    key: object = None
    #: a fixed anchor (see ``anchor``): the axes' is the origin, which keeps their points exact
    pivot: tuple | None = None

    def anchor(self, eye) -> tuple[np.ndarray, bool]:
        """The point both backends transform this set relative to in float32 (with
        :func:`lines_clip_matrix`, which takes the anchor's offset from the camera in float64),
        and whether it is the set's own: the centre of its bounding box while the set spans at
        most ANCHOR_SPAN times its distance from the camera (float32 then costs under 0.1 px
        on a 1000-pixel view, and a keyed set may stay uploaded); nearer than that, the camera
        position itself, exact however large the set (a 1e5-wide orbit seen from 5 units).
        A set with a ``pivot`` always uses it."""
        if self.pivot is not None:
            return np.asarray(self.pivot, np.float64), True
        if not len(self.points):
            return np.zeros(3), True
        lo, hi = self.points.min(axis=0), self.points.max(axis=0)
        centre = 0.5 * (lo + hi)
        eye = np.asarray(eye, np.float64)
        distance = np.linalg.norm(np.maximum(np.abs(eye - centre) - 0.5 * (hi - lo), 0.0))
        if np.max(hi - lo) <= ANCHOR_SPAN * distance:
            return centre, True
        return eye.copy(), False

    @staticmethod
    def concatenate(parts: list[Lines]) -> Lines:
        parts = [p for p in parts if len(p.colors)]
        if not parts:
            return Lines()
        return Lines(np.concatenate([p.points for p in parts]),
                     np.concatenate([p.colors for p in parts]))


def lines_clip_matrix(frame: FrameData, anchor: np.ndarray, remap=REVERSED_Z) -> np.ndarray:
    """float32 clip-from-(point - anchor): reversed-Z projection x view x translate(anchor),
    with the camera position taken out in float64 first (see Lines.anchor)."""
    view = frame.view.copy()
    view[:3, 3] = 0.0
    shift = np.eye(4)
    shift[:3, 3] = np.asarray(anchor, np.float64) - np.asarray(frame.camera_position, np.float64)
    return (depth_projection(frame.projection, remap) @ view @ shift).astype(np.float32)


def paths_clip_matrices(frame: FrameData, frames: np.ndarray, remap=REVERSED_Z) -> np.ndarray:
    """(k, 4, 4) float32 clip-from-strip matrices of path strips with world-from-strip
    ``frames``: the translations taken relative to the camera in float64 first, as for
    models, so the float32 product keeps each strip to its own size."""
    view = frame.view.copy()
    view[:3, 3] = 0.0
    local = np.array(frames, np.float64)
    local[:, :3, 3] -= np.asarray(frame.camera_position, np.float64)
    # one (4k x 4) @ (4 x 4) product gives every matrix transposed, (P V L)^T = L^T (P V)^T:
    # a third of the time of k small products for the solar system's 4014 loops, every frame
    # of a moving camera; returned as a transposed view, so the column-major buffer a GPU
    # wants is its base, with no copy
    clip_t = local.transpose(0, 2, 1).reshape(-1, 4) @ (depth_projection(frame.projection, remap)
                                                         @ view).T
    return clip_t.astype(np.float32).reshape(-1, 4, 4).transpose(0, 2, 1)


def great_circles(segments: int = BOUNDS_SEGMENTS) -> np.ndarray:
    """(6 segments, 3) float32 end points of three unit great circles (XY, XZ, YZ), as
    consecutive pairs: the shape every bounding sphere is drawn with."""
    a = np.arange(segments + 1) * 2 * np.pi / segments
    c, s, z = np.cos(a), np.sin(a), np.zeros_like(a)
    rings = np.stack([np.stack([c, s, z], 1), np.stack([c, z, s], 1), np.stack([z, c, s], 1)])
    out = np.empty((3, segments, 2, 3))
    out[:, :, 0], out[:, :, 1] = rings[:, :-1], rings[:, 1:]
    return out.reshape(-1, 3).astype(np.float32)


def bounds_clip(frame: FrameData, remap=REVERSED_Z) -> np.ndarray:
    """(n x 6 segments, 4) float32 clip coordinates of the bounding-sphere circles, as the gl
    backend's instanced vertex stage computes them: centre - eye in float64, then float32
    centre + radius x unit point, then the rotation-only clip matrix."""
    spheres = np.asarray(frame.bounds, np.float64)
    rel = (spheres[:, :3] - np.asarray(frame.camera_position, np.float64)).astype(np.float32)
    radius = spheres[:, 3].astype(np.float32)
    points = rel[:, None, :] + radius[:, None, None] * great_circles()[None]
    m = lines_clip_matrix(frame, frame.camera_position, remap)
    flat = points.reshape(-1, 3)
    return np.concatenate([flat, np.ones((len(flat), 1), np.float32)], axis=1) @ m.T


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
    overlays: tuple         # of Lines, drawn with the depth test after the batches
    filled: bool            # polygon mode resolved: fill (True) or line
    lit: bool               # lighting on (filled and the scene has lights)
    cull_back: bool = True
    clear_color: tuple = (0.0, 0.0, 0.0)
    bounds: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    shading: str = "phong"            # RenderOptions.shading
    texture_filter: str = "trilinear"  # RenderOptions.texture_filter
    paths: tuple = ()       # of engine.core.paths.PathDraw, drawn with the overlays
    #: RenderOptions.progressive and lod: while the view moves, a backend may leave out a path
    #: chord whose pixels already show the path colour, judged from a sample of them
    #: (gl/paths.py); a still view, a render, full detail: every chord
    motion_paths: bool = False

    @property
    def clip_from_world(self) -> np.ndarray:
        """OpenGL convention (z in [-w, w]): what culling and picking reason with."""
        return self.projection @ self.view
