"""The few models of the solar system, made with the generator's own primitives.

Bodies share meshes so the gl backend draws each (mesh, texture) pair in one instanced call and
the engine builds each mesh's levels of detail once: a unit sphere for the Sun, planets and
moons (the size is the transform's scale), one lumpy unit asteroid for both belts, the ring
primitive (a plugin) for Saturn, a Bezier nucleus for the comet and a cone for its tail.

The asteroid is the sphere primitive displaced radially by a few smooth bumps (von Mises lobes
``a exp(k (u.c - 1))`` on the unit sphere).  Its normals are exact: for ``p(u) = r(u) u`` the
normal is parallel to ``u - grad_S r / r`` (grad_S the gradient along the sphere), the same at
every copy of a seam or pole vertex, so the seam does not show.

The comet's nucleus is a surface of revolution about X (the direction an aligned path points
along), a cubic profile from a round head to a pointed back, swept round by four cubic
quarter-circle arcs; its control points are nudged by the seed for a lumpy outline.  It is
written as a ``.patch`` file and tessellated by the ``patch`` primitive, like the teapot.
"""

from __future__ import annotations

import os

import numpy as np

from engine.core.mesh import MeshData
from engine.io.atomic import atomic_output
from generator.registry import Registry

#: Tessellations: smooth at the Sun's size on a 1024 x 768 window (levels of detail take over
#: for the far bodies), and an asteroid that is a few hundred triangles.
SPHERE = {"radius": 1.0, "slices": 48, "stacks": 24}
ASTEROID = {"radius": 1.0, "slices": 8, "stacks": 5}
RING_SLICES = 128
COMET_TESSELLATION = 8
TAIL = {"radius": 1.0, "height": 1.0, "slices": 24, "stacks": 1}
#: Cubic approximation of a quarter circle: control points at distance K along the tangents.
_K = 4.0 * (np.sqrt(2.0) - 1.0) / 3.0


def sphere(registry: Registry) -> MeshData:
    return registry.get("sphere")(**SPHERE)


def asteroid(registry: Registry, rng: np.random.Generator, lobes: int = 7) -> MeshData:
    """A lumpy unit rock: the sphere primitive displaced by ``lobes`` random bumps and dents."""
    base = registry.get("sphere")(**ASTEROID)
    u = base.normals                                    # unit directions (the unit sphere)
    centres = rng.normal(size=(lobes, 3))
    centres /= np.linalg.norm(centres, axis=1, keepdims=True)
    amplitude = rng.uniform(-0.22, 0.22, lobes)
    sharpness = rng.uniform(2.0, 6.0, lobes)
    lobe = amplitude * np.exp(sharpness * (u @ centres.T - 1.0))          # (N, lobes)
    raw = 1.0 + lobe.sum(axis=1)
    r = raw / raw.max()                                 # stays inside the unit sphere
    gradient = (lobe * sharpness) @ centres / raw.max()     # grad r in space, (N, 3)
    tangential = gradient - np.sum(gradient * u, axis=1, keepdims=True) * u
    normals = u - tangential / r[:, None]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return MeshData(u * r[:, None], base.indices, normals, base.texcoords)


def ring(registry: Registry, inner: float, outer: float) -> MeshData:
    return registry.get("ring")(inner_radius=inner, outer_radius=outer, slices=RING_SLICES)


def tail(registry: Registry) -> MeshData:
    return registry.get("cone")(**TAIL)


def comet_patch_text(rng: np.random.Generator) -> str:
    """A ``.patch`` file (the teapot's format) for a lumpy comet nucleus about 1 unit across.

    Profile (x, radius): two cubic segments, head at x = 1 to the widest point, then to a point
    at x = -1.6.  Ring: 12 control directions (4 quarter arcs of 4 points sharing ends).
    """
    profile = np.array([[1.0, 0.0], [1.0, 0.55], [0.65, 0.95], [0.0, 0.95],
                        [-0.65, 0.95], [-1.25, 0.45], [-1.6, 0.0]])
    arc = [(1.0, 0.0), (1.0, _K), (_K, 1.0)]        # a quarter arc's first three points
    ring = []
    for quarter in range(4):                        # rotate the quarter by 90 degrees each time
        c, s = np.cos(quarter * np.pi / 2), np.sin(quarter * np.pi / 2)
        ring.extend((c * a - s * b, s * a + c * b) for a, b in arc)
    ring = np.array(ring)                           # (12, 2): cos-like, sin-like
    lumps = 1.0 + rng.uniform(-0.12, 0.12, (len(profile), len(ring)))
    lumps[[0, -1]] = 1.0                            # the tips stay points
    points = []
    for i, (x, radius) in enumerate(profile):
        for j, (cy, cz) in enumerate(ring):
            rr = radius * lumps[i, j]
            points.append((x, rr * cy, rr * cz))
    index = np.arange(len(profile) * len(ring)).reshape(len(profile), len(ring))
    patches = []
    for seg in range(2):                            # profile segments: rows 0-3 and 3-6
        rows = index[3 * seg:3 * seg + 4]
        for quarter in range(4):
            cols = [(3 * quarter + k) % len(ring) for k in range(4)]
            # u runs along the ring and v along the profile, so N = P_v x P_u points outwards.
            patches.append([int(rows[b, cols[a]]) for a in range(4) for b in range(4)])
    lines = [str(len(patches))]
    lines += [", ".join(str(i) for i in patch) for patch in patches]
    lines.append(str(len(points)))
    lines += [", ".join(f"{v:.6f}" for v in p) for p in points]
    return "\n".join(lines) + "\n"


def comet(registry: Registry, patch_path: str | os.PathLike, rng: np.random.Generator) -> MeshData:
    """Write the nucleus's patch file at ``patch_path`` and tessellate it with ``patch``."""
    with atomic_output(patch_path) as out:
        out.write(comet_patch_text(rng).encode("ascii"))
    return registry.get("patch")(patch_file=os.fspath(patch_path),
                                 tessellation=COMET_TESSELLATION)
