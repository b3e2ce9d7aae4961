"""Procedural textures of the solar system: numpy noise through colour ramps, saved as PNG.

Each recipe is ``recipe(rng, width, height, **params) -> (height, width, 3) uint8``, row 0 the
image top (the north pole for the sphere mapping, see :func:`noise.sphere_points`).  Recipes only
draw from the ``numpy.random.Generator`` they are given, so a texture depends on its seed and
parameters alone: the same seed gives the same bytes, and adding a body does not change the
others.  Sizes are modest (512 x 256 for planets), enough for the window's 1024 x 768 and a
fraction of a second each.

The looks: craters (darker floors, bright rims) for airless rocks; latitude bands warped by
turbulence, with an optional oval storm, for the giants; oceans, continents, ice caps and
clouds for the Earth; granulation and spots for the Sun; concentric bands with gaps for rings.
"""

from __future__ import annotations

import os

import numpy as np

from engine.io.atomic import atomic_output
from generator.solar.noise import ValueNoise, sphere_points


def ramp(values: np.ndarray, stops) -> np.ndarray:
    """Colours (..., 3) float64 in [0, 255] for ``values`` in [0, 1] through ``stops``
    (a list of (position, (r, g, b)), positions increasing)."""
    pos = np.array([p for p, _ in stops], dtype=np.float64)
    rgb = np.array([c for _, c in stops], dtype=np.float64)
    v = np.clip(values, 0.0, 1.0)
    return np.stack([np.interp(v, pos, rgb[:, k]) for k in range(3)], axis=-1)


def _unit(x: np.ndarray) -> np.ndarray:
    """[-1, 1] noise to [0, 1], stretched a little (sums of octaves rarely reach the ends)."""
    return np.clip(0.5 + 0.8 * x, 0.0, 1.0)


def _to_bytes(rgb: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(rgb), 0, 255).astype(np.uint8)


def _craters(rng, points, count: int, min_deg: float, max_deg: float) -> np.ndarray:
    """Per texel brightness factor (h, w): crater floors darker, rims brighter.

    Each crater only touches the rows within its radius (plus rim) of its latitude, so only
    those rows are computed (about 10x less work than every texel for every crater).
    """
    height = points.shape[0]
    out = np.ones(points.shape[:2])
    centres = rng.normal(size=(count, 3))
    centres /= np.linalg.norm(centres, axis=1, keepdims=True)
    # Many small craters, few large ones (a power law, as on real surfaces).
    radii = np.radians(min_deg * (max_deg / min_deg) ** (rng.random(count) ** 2.5))
    depth = rng.uniform(0.1, 0.25, count)
    colatitude = np.arccos(np.clip(centres[:, 1], -1.0, 1.0))       # row 0 is the north pole
    for c, r, k, theta in zip(centres, radii, depth, colatitude):
        reach = 1.25 * r
        top = max(0, int(np.floor((theta - reach) / np.pi * height)))
        bottom = min(height, int(np.ceil((theta + reach) / np.pi * height)) + 1)
        d = np.arccos(np.clip(points[top:bottom] @ c, -1.0, 1.0)) / r     # 1 at the rim
        band = out[top:bottom]
        floor = d < 1.0
        band[floor] *= 1.0 - k * (1.0 - d[floor] ** 4)
        rim = np.abs(d - 1.05) < 0.15
        band[rim] *= 1.0 + 0.6 * k * (1.0 - np.abs(d[rim] - 1.05) / 0.15)
    return out


def rocky(rng, width, height, stops, craters=60, scale=3.0, crater_deg=(1.5, 14.0)):
    """An airless rock (Mercury, the Moon, asteroids): mottled ramp times craters."""
    points, _ = sphere_points(width, height)
    noise = ValueNoise(rng)
    base = _unit(noise.fbm(points * scale, octaves=6))
    shade = _craters(rng, points, craters, *crater_deg) if craters else 1.0
    return _to_bytes(ramp(base, stops) * shade[..., None])


def banded(rng, width, height, stops, bands=14.0, turbulence=0.06, contrast=1.0, storm=None):
    """A giant planet: bands of latitude warped by turbulence; ``storm`` = (lat_deg, lon_deg,
    radius_deg, (r, g, b)) adds an oval storm (the Great Red Spot, the Great Dark Spot)."""
    points, lat = sphere_points(width, height)
    noise = ValueNoise(rng)
    warp = turbulence * noise.fbm(points * np.array([6.0, 2.0, 6.0]), octaves=5)
    b = np.sin(lat) + warp
    freqs = bands * rng.uniform(0.6, 1.4, 4)
    phases = rng.uniform(0, 2 * np.pi, 4)
    weights = np.array([1.0, 0.6, 0.35, 0.2])
    value = sum(w * np.sin(f * b + p) for w, f, p in zip(weights, freqs, phases)) / weights.sum()
    value = 0.5 + 0.5 * contrast * value + 0.08 * noise.fbm(points * 20.0, octaves=3)
    rgb = ramp(value, stops)
    if storm is not None:
        slat, slon, radius, colour = storm
        slat, slon = np.radians(slat), np.radians(slon)
        centre = np.array([np.cos(slat) * np.sin(slon), np.sin(slat), np.cos(slat) * np.cos(slon)])
        # An oval twice as wide as tall: stretch the latitude offset.
        d_lat = (lat - slat) * 2.0
        d_lon = np.arccos(np.clip(points @ centre, -1, 1))
        d = np.sqrt(d_lon**2 + d_lat**2 * 0.75) / np.radians(radius)
        blend = np.clip(1.2 - d, 0.0, 1.0)[..., None] ** 0.7
        rgb = rgb * (1 - blend) + np.asarray(colour, dtype=np.float64) * blend
    return _to_bytes(rgb)


def earth(rng, width, height):
    """Oceans, continents (green to desert by latitude), ice caps and a cloud layer."""
    points, lat = sphere_points(width, height)
    noise = ValueNoise(rng)
    land = noise.fbm(points * 1.8, octaves=7)
    sea_level = 0.05
    ocean = ramp(_unit((land + 0.6) / 0.65 - 1.0), [(0, (8, 24, 80)), (1, (30, 90, 170))])
    dry = np.clip(1.0 - np.abs(np.degrees(lat) - np.sign(lat) * 25.0) / 18.0, 0, 1)
    detail = _unit(noise.fbm(points * 7.0, octaves=4))
    green = ramp(detail, [(0, (30, 80, 30)), (0.6, (70, 110, 45)), (1, (120, 110, 70))])
    sand = ramp(detail, [(0, (160, 130, 80)), (1, (215, 185, 130))])
    ground = green * (1 - dry[..., None]) + sand * dry[..., None]
    is_land = (land > sea_level)[..., None]
    rgb = np.where(is_land, ground, ocean)
    ice = np.clip((np.abs(np.degrees(lat)) - 68.0 + 8.0 * noise.fbm(points * 5.0)) / 4.0, 0, 1)
    rgb = rgb * (1 - ice[..., None]) + 240.0 * ice[..., None]
    cloud = np.clip((noise.fbm(points * 3.0 + 40.0, octaves=6) - 0.05) * 2.5, 0, 0.85)
    rgb = rgb * (1 - cloud[..., None]) + 250.0 * cloud[..., None]
    return _to_bytes(rgb)


def polar_rock(rng, width, height, stops, cap_deg=75.0, craters=25):
    """Mars: a dusty ramp with dark regions, a few craters and white polar caps."""
    points, lat = sphere_points(width, height)
    noise = ValueNoise(rng)
    base = _unit(noise.fbm(points * 2.5, octaves=6))
    rgb = ramp(base, stops) * _craters(rng, points, craters, 1.0, 8.0)[..., None]
    cap = np.clip((np.abs(np.degrees(lat)) - cap_deg + 5.0 * noise.fbm(points * 6.0)) / 3.0, 0, 1)
    return _to_bytes(rgb * (1 - cap[..., None]) + 235.0 * cap[..., None])


def sun(rng, width, height):
    """Granulation (fine noise over coarse cells), a few dark spots near the equator."""
    points, _ = sphere_points(width, height)
    noise = ValueNoise(rng)
    cells = _unit(noise.fbm(points * 24.0, octaves=3, gain=0.6))
    large = _unit(noise.fbm(points * 3.0, octaves=3))
    value = 0.55 * cells + 0.45 * large
    rgb = ramp(value, [(0, (200, 80, 10)), (0.45, (245, 150, 30)), (0.75, (255, 210, 80)),
                       (1, (255, 245, 190))])
    for _ in range(int(rng.integers(3, 7))):
        slat = np.radians(rng.uniform(8, 30) * rng.choice([-1, 1]))
        slon = rng.uniform(0, 2 * np.pi)
        c = np.array([np.cos(slat) * np.sin(slon), np.sin(slat), np.cos(slat) * np.cos(slon)])
        d = np.arccos(np.clip(points @ c, -1, 1)) / np.radians(rng.uniform(1.5, 4.0))
        rgb *= (1.0 - 0.6 * np.clip(1.0 - d, 0, 1) ** 0.5)[..., None]
    return _to_bytes(rgb)


def ice(rng, width, height, stops, cracks=0.5, craters=10):
    """An icy moon (Europa, Enceladus...): pale ramp with dark crack lines and a few craters."""
    points, _ = sphere_points(width, height)
    noise = ValueNoise(rng)
    rgb = ramp(_unit(noise.fbm(points * 3.0, octaves=5)), stops)
    if cracks:
        ridge = 1.0 - np.abs(noise.fbm(points * 5.0 + 9.0, octaves=4))
        lines = np.clip((ridge - 0.9) / 0.1, 0, 1) * cracks
        rgb *= (1.0 - 0.6 * lines)[..., None]
    if craters:
        rgb *= _craters(rng, points, craters, 1.0, 6.0)[..., None]
    return _to_bytes(rgb)


def volcanic(rng, width, height):
    """Io: sulphur yellows and oranges with dark volcanic spots."""
    points, _ = sphere_points(width, height)
    noise = ValueNoise(rng)
    rgb = ramp(_unit(noise.fbm(points * 3.5, octaves=5)),
               [(0, (170, 120, 40)), (0.5, (225, 205, 90)), (1, (245, 240, 170))])
    spots = np.clip((noise.fbm(points * 12.0 + 5.0, octaves=2) - 0.45) * 6.0, 0, 1)
    return _to_bytes(rgb * (1.0 - 0.8 * spots)[..., None])


def rings(rng, width, height, stops, gaps=((0.55, 0.035),)):
    """Planetary rings: bands along the image width (the ring primitive's radial s), dark gaps
    at (position, half-width) in [0, 1] from the inner to the outer edge."""
    s = (np.arange(width) + 0.5) / width
    freqs = rng.uniform(20, 140, 8)
    phases = rng.uniform(0, 2 * np.pi, 8)
    value = 0.5 + 0.5 * sum(np.sin(f * s + p) for f, p in zip(freqs, phases)) / 8 * 2.5
    rgb = ramp(value, stops) * np.clip(0.35 + 1.8 * s * (1.0 - s), 0, 1)[:, None]
    for centre, half in gaps:
        rgb *= (0.12 + 0.88 * np.clip(np.abs(s - centre) / half - 0.2, 0, 1) ** 2)[:, None]
    return _to_bytes(np.broadcast_to(rgb, (height, width, 3)))


RECIPES = {"rocky": rocky, "banded": banded, "earth": earth, "polar_rock": polar_rock,
           "sun": sun, "ice": ice, "volcanic": volcanic, "rings": rings}


def make_texture(kind: str, rng: np.random.Generator, size: tuple[int, int],
                 **params) -> np.ndarray:
    """The (h, w, 3) uint8 image of recipe ``kind`` at ``size`` = (width, height)."""
    return RECIPES[kind](rng, size[0], size[1], **params)


def save_png(path: str | os.PathLike, image: np.ndarray) -> None:
    """Write an (h, w, 3) uint8 image as PNG atomically; no metadata, so equal pixels give equal
    bytes (Pillow adds no timestamp unless asked)."""
    from PIL import Image

    with atomic_output(path) as out:
        Image.fromarray(np.ascontiguousarray(image), "RGB").save(out, format="PNG", optimize=False)
