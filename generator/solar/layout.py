"""The solar system as a scene: the hierarchy of groups, built with :mod:`engine.io.scene_build`.

Hierarchy (every model has a ``name``)::

    Sun group: tilt, spin, scale -> sphere "Sun" (emissive) ; a point light at the origin
    per planet: orbit (Catmull-Rom ellipse, Kepler's speeds, not aligned: the axis keeps its
                direction in space) -> tilt -> { spin, scale -> sphere "<planet>" ;
                                                 rings (Saturn) ;
                                                 per moon: circular aligned orbit -> scale }
    per belt -> per band: one spin about Y at Kepler's rate for its radius
             -> per sector: a static group (an arc of the band)
             -> per asteroid: translate, rotate, scale -> "asteroid.3d"
    comet: eccentric inclined orbit, +X turned away from the Sun (align="outward")
           -> { nucleus "Comet" ; emissive tail "Comet tail" along +X }

The sector groups are what makes culling cheap: each has a bounding sphere around its arc, so a
sector behind the camera is skipped with all its asteroids, and the asteroids themselves carry no
timed step (only their band turns), so per-frame work is one matrix product per row and no path.

Orbits run counter-clockwise seen from +Y (north), as the real ones do; Triton's is clockwise.
With a time scale of 0 nothing moves: every body stands at its start point (heights kept).
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass

import numpy as np

from engine.io.scene_build import SceneBuilder, material
from generator.solar.view import WINDOW, opening_camera, opening_time
from generator.solar.bodies import (
    BELTS, COMET_ORBIT, COMET_RADIUS, DAY_S, DEFAULT_ASTEROIDS, MOONS, PLANETS, SUN_RADIUS,
    SUN_ROTATION_DAYS, SUN_TILT_DEG, YEAR_S, Belt, kepler_years, layout_au,
)

#: Length of the arc of one belt sector (scene units): ~20 asteroids per sector by default.
SECTOR_ARC = 350.0
#: Catmull-Rom points per loop: planets, moons, the comet (eccentric, so denser).
PLANET_POINTS, MOON_POINTS, COMET_POINTS = 32, 16, 96
#: The comet's tail: length and radius at its end, in nucleus radii.
TAIL_LENGTH, TAIL_RADIUS = 16.0, 1.0

SUN_MATERIAL = material(diffuse=(255, 255, 255), ambient=(51, 51, 51), emissive=(255, 255, 255))
BODY_MATERIAL = material(diffuse=(255, 255, 255), ambient=(25, 25, 25))
RING_MATERIAL = material(diffuse=(255, 255, 255), ambient=(80, 80, 80))
TAIL_MATERIAL = material(diffuse=(0, 0, 0), ambient=(0, 0, 0), emissive=(70, 110, 140))


@dataclass(frozen=True, slots=True)
class SolarOptions:
    """The command line's values: size scales (Sun, rocky bodies, gas giants), time scale (a
    multiplier of every period; 0 freezes the scene), seed and total asteroids in the belts."""

    sun: float = 1.0
    rocky: float = 1.0
    gas: float = 1.0
    time: float = 1.0
    seed: int = 10
    asteroids: int = DEFAULT_ASTEROIDS


def stream(seed: int, *keys: str) -> np.random.Generator:
    """An independent random stream per (seed, purpose, body): a body's draws do not depend on
    how many other bodies drew before it (crc32, not Python's salted ``hash``)."""
    return np.random.default_rng([seed, *(zlib.crc32(k.encode()) for k in keys)])


def _rotation_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rotation_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def kepler_points(a: float, e: float, n: int, start: float, inclination_deg: float = 0.0,
                  node: float = 0.0, periapsis: float = 0.0,
                  retrograde: bool = False) -> np.ndarray:
    """(n, 3) points of an elliptic orbit (the Sun at a focus) at equal steps of mean anomaly,
    so a Catmull-Rom path through them with equal time per segment moves at Kepler's speeds.

    ``a`` semi-major axis, ``e`` eccentricity, ``start`` the first mean anomaly (rad); the plane
    is tilted by ``inclination_deg`` about the line of nodes at angle ``node`` (rad);
    ``periapsis`` (rad) turns the ellipse within its plane.
    """
    mean = start + (-1.0 if retrograde else 1.0) * 2.0 * np.pi * np.arange(n) / n
    ecc = mean.copy()
    for _ in range(30):                 # Newton on E - e sin E = M; converges for e < 1
        ecc -= (ecc - e * np.sin(ecc) - mean) / (1.0 - e * np.cos(ecc))
    x = a * (np.cos(ecc) - e)
    w = a * math.sqrt(1.0 - e * e) * np.sin(ecc)
    flat = np.stack([x, np.zeros(n), -w], axis=1)       # counter-clockwise seen from +Y
    turn = _rotation_y(node) @ _rotation_x(math.radians(inclination_deg)) @ _rotation_y(periapsis)
    return flat @ turn.T


def _short(values, decimals: int = 4):
    """Values rounded for a readable file (1e-4 units is far below a pixel at any zoom the
    scene is made for); the description holds the rounded values, so the round trip is exact."""
    return np.round(np.asarray(values, dtype=np.float64), decimals) + 0.0   # + 0.0: no "-0"


def _place(group, period: float, points: np.ndarray, align: bool | str) -> None:
    """A path, or with a frozen clock the path's first point (turned as "outward" would)."""
    points = _short(points)
    if period > 0:
        group.curve_translate(float(_short(period, 6)), points, align=align)
        return
    group.translate(*points[0])
    away = points[0] / max(float(np.linalg.norm(points[0])), 1e-300)
    axis = np.cross((1.0, 0.0, 0.0), away)
    if align == "outward" and np.linalg.norm(axis) > 1e-9:
        angle = math.degrees(math.atan2(float(np.linalg.norm(axis)), float(away[0])))
        group.rotate(float(_short(angle, 4)), *_short(axis, 6))


def _spin(group, period: float) -> None:
    if period > 0:
        group.timed_rotate(float(_short(period, 6)), 0, 1, 0)


def add_sun(scene: SceneBuilder, opt: SolarOptions) -> None:
    rng = stream(opt.seed, "orbit", "Sun")
    sun = scene.group().rotate(SUN_TILT_DEG, *_tilt_axis(rng))
    _spin(sun, SUN_ROTATION_DAYS * DAY_S * opt.time)
    sun.scale(SUN_RADIUS * opt.sun).model("sphere.3d", name="Sun", texture="sun.png",
                                          material=SUN_MATERIAL)
    scene.point_light((0.0, 0.0, 0.0))


def _tilt_axis(rng: np.random.Generator) -> tuple[float, float, float]:
    azimuth = rng.uniform(0.0, 2.0 * np.pi)
    return tuple(_short((math.cos(azimuth), 0.0, math.sin(azimuth)), 6))


def add_planets(scene: SceneBuilder, opt: SolarOptions) -> list[tuple]:
    """Every planet with its moons; returns (orbit points, period, radius) per planet, as
    written, for the opening view."""
    orbits = []
    for planet in PLANETS:
        rng = stream(opt.seed, "orbit", planet.name)
        size = opt.rocky if planet.kind == "rocky" else opt.gas
        start, node, periapsis = rng.uniform(0.0, 2.0 * np.pi, 3)
        points = kepler_points(planet.distance, planet.eccentricity, PLANET_POINTS, start,
                               planet.inclination, node, periapsis)
        orbit = scene.group()
        period = planet.years * YEAR_S * opt.time
        _place(orbit, period, points, align=False)
        orbits.append((_short(points), float(_short(period, 6)), planet.radius * size))
        system = orbit.group().rotate(planet.tilt, *_tilt_axis(rng))
        body = system.group()
        _spin(body, planet.rotation_days * DAY_S * opt.time)
        body.scale(planet.radius * size).model("sphere.3d", name=planet.name,
                                               texture=f"{planet.name.lower()}.png",
                                               material=BODY_MATERIAL)
        if planet.name == "Saturn":
            system.group().scale(planet.radius * size).model(
                "ring.3d", name="Saturn's rings", texture="rings.png", material=RING_MATERIAL)
        for moon in (m for m in MOONS if m.planet == planet.name):
            points = kepler_points(moon.distance * size, 0.0, MOON_POINTS,
                                   rng.uniform(0.0, 2.0 * np.pi), retrograde=moon.days < 0)
            group = system.group()
            _place(group, abs(moon.days) * DAY_S * opt.time, points, align=True)
            group.scale(moon.radius * opt.rocky).model("sphere.3d", name=moon.name,
                                                       texture=f"{moon.name.lower()}.png",
                                                       material=BODY_MATERIAL)
    return orbits


def belt_counts(total: int) -> list[int]:
    """Asteroids per belt: the shares of ``total``, the last belt taking the remainder."""
    counts = [round(total * belt.share) for belt in BELTS[:-1]]
    return counts + [total - sum(counts)]


def add_belt(scene: SceneBuilder, opt: SolarOptions, belt: Belt, count: int) -> int:
    """One belt of ``count`` bodies; returns the number of sector groups."""
    if count <= 0:
        return 0
    rng = stream(opt.seed, "belt", belt.name)
    edges = np.linspace(belt.inner, belt.outer, belt.bands + 1)
    middles = 0.5 * (edges[:-1] + edges[1:])
    # Area-uniform: each band gets asteroids in proportion to its circumference.
    cumulative = np.floor(np.cumsum(middles) / middles.sum() * count + 0.5).astype(int)
    per_band = np.diff(cumulative, prepend=0)
    root = scene.group()
    sectors = number = 0
    for band, n in enumerate(per_band):
        group = root.group()
        years = float(kepler_years(np.interp(middles[band], (belt.inner, belt.outer), belt.au)))
        _spin(group, years * YEAR_S * opt.time)
        radius = np.sqrt(rng.uniform(edges[band] ** 2, edges[band + 1] ** 2, n))
        angle = rng.uniform(0.0, 2.0 * np.pi, n)
        height = np.clip(rng.normal(0.0, belt.thickness, n), -3 * belt.thickness,
                         3 * belt.thickness)
        size = 1.0 + 2.5 * rng.random(n) ** 3                       # mostly small, a few big
        shape = np.stack([np.ones(n), rng.uniform(0.6, 1.0, n), rng.uniform(0.45, 0.9, n)], 1)
        spin = _short(rng.uniform(0.0, 360.0, n), 2)
        axes = _short(rng.normal(size=(n, 3)), 3)
        grey = np.round(rng.uniform(170.0, 255.0, n))
        tint = rng.uniform(0.85, 1.0, (n, 2))
        x, z = _short(radius * np.cos(angle), 3), _short(-radius * np.sin(angle), 3)
        height = _short(height, 3)
        factors = _short(shape * (size * opt.rocky * belt.size)[:, None], 4)
        colours = np.round(np.stack([grey, grey * tint[:, 0], grey * tint[:, 1]], 1))
        count_sectors = max(1, math.ceil(2 * math.pi * middles[band] / SECTOR_ARC))
        which = np.minimum((angle / (2 * np.pi) * count_sectors).astype(int), count_sectors - 1)
        for sector in range(count_sectors):
            members = np.flatnonzero(which == sector)
            if not len(members):
                continue
            sectors += 1
            group_s = group.group()
            for i in members:
                number += 1
                axis = axes[i] if np.any(axes[i]) else (0.0, 1.0, 0.0)
                body = material(diffuse=colours[i], ambient=(25, 25, 25))
                group_s.group().translate(x[i], height[i], z[i]).rotate(spin[i], *axis).scale(
                    *factors[i]).model("asteroid.3d", name=f"{belt.label} {number}",
                                       texture=f"{belt.name}.png", material=body)
    return sectors


def add_comet(scene: SceneBuilder, opt: SolarOptions) -> None:
    rng = stream(opt.seed, "orbit", "Comet")
    a, e, inclination = COMET_ORBIT
    start, node, periapsis = rng.uniform(0.0, 2.0 * np.pi, 3)
    points = kepler_points(a, e, COMET_POINTS, start, inclination, node, periapsis)
    comet = scene.group()
    # +X away from the Sun (at the origin) at every point of the orbit: the tail's direction.
    _place(comet, float(kepler_years(layout_au(a))) * YEAR_S * opt.time, points, align="outward")
    radius = COMET_RADIUS * opt.rocky
    comet.group().scale(radius).model("comet.3d", name="Comet", texture="comet.png",
                                      material=BODY_MATERIAL)
    # The cone primitive stands on XZ with its apex at +Y: turn the apex to -X and shift it by
    # the tail's length, so the apex sits on the nucleus and the tail widens away from the Sun.
    length = TAIL_LENGTH * radius
    comet.group().translate(length, 0, 0).rotate(90, 0, 0, 1).scale(
        TAIL_RADIUS * radius, length, TAIL_RADIUS * radius).model(
        "tail.3d", name="Comet tail", material=TAIL_MATERIAL)


def build_scene(path, opt: SolarOptions) -> tuple[SceneBuilder, int]:
    """The whole scene for the file ``path``; returns (builder, number of belt sectors)."""
    start = opening_time(opt.time)
    scene = SceneBuilder(path, window=WINDOW)
    scene.window(*WINDOW, axes=False, time=start)
    add_sun(scene, opt)
    orbits = add_planets(scene, opt)
    position, look_at, fov, near, far = opening_camera(*zip(*orbits), start)
    scene.camera(_short(position, 1), _short(look_at, 1), fov=fov, near=near, far=far, kind="free")
    sectors = sum(add_belt(scene, opt, belt, n)
                  for belt, n in zip(BELTS, belt_counts(opt.asteroids)))
    add_comet(scene, opt)
    return scene, sectors
