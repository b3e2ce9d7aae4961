"""The bodies of the generated solar system: real periods and tilts, a compressed layout.

Periods are real and relative: a planet's orbit takes ``years * YEAR_S`` seconds and a spin or a
moon's orbit ``days * DAY_S`` seconds, both times the time scale.  Two clocks, because one would
make either the outer planets still or the Earth spin 365 times a lap (a blur); within each clock
every ratio is the real one.  Moons are tidally locked (they keep their face to the planet,
which is what an aligned path does), so they have no spin of their own.

Distances and radii are not to scale (a real-scale solar system is empty black space): orbits
follow the original project's layout (Mercury 200 ... Neptune 3330 units), radii are chosen so
each body is visible.  Planets' orbits are ellipses with their real eccentricities and
inclinations, traversed at Kepler's speeds; axial tilts are real (Venus and Uranus roll on their
sides or upside down, which also makes Venus spin retrograde).

Table columns are documented on the dataclasses; sources: NASA planetary fact sheets (rounded).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Seconds of animation per Earth year (planet orbits) and per Earth day (spins, moon orbits).
YEAR_S = 60.0
DAY_S = 4.0
#: Display radius of the Sun, and its real rotation period and tilt.
SUN_RADIUS = 80.0
SUN_ROTATION_DAYS = 25.38
SUN_TILT_DEG = 7.25


@dataclass(frozen=True, slots=True)
class Planet:
    """name; kind 'rocky' or 'gas' (which size scale applies); display radius and orbit's
    semi-major axis in scene units; real semi-major axis in AU, eccentricity, inclination (deg),
    orbital period (years), sidereal rotation (days) and axial tilt (deg); texture recipe."""

    name: str
    kind: str
    radius: float
    distance: float
    au: float
    eccentricity: float
    inclination: float
    years: float
    rotation_days: float
    tilt: float
    texture: tuple = ("rocky", {})


@dataclass(frozen=True, slots=True)
class Moon:
    """name; the planet it orbits; display radius; orbit radius in units of the planet's size
    scale; real orbital period (days), negative for a retrograde orbit; texture recipe."""

    name: str
    planet: str
    radius: float
    distance: float
    days: float
    texture: tuple = ("rocky", {})


@dataclass(frozen=True, slots=True)
class Belt:
    """A belt of small bodies between two layout radii (and the real AU they stand for, for
    the periods), in ``bands`` concentric rings, each orbiting at Kepler's rate for its radius;
    ``share`` of the asteroids; ``thickness`` the spread of heights (scene units, 1 sigma);
    ``size`` a factor on the bodies' sizes (far belts need bigger bodies to show)."""

    name: str
    label: str
    inner: float
    outer: float
    au: tuple[float, float]
    bands: int
    share: float
    thickness: float
    size: float = 1.0
    texture: tuple = field(default=("rocky", {}))


_GREY = [(0, (70, 68, 66)), (0.5, (130, 126, 120)), (1, (190, 186, 178))]
_DARK = [(0, (50, 44, 38)), (0.5, (95, 85, 75)), (1, (140, 128, 115))]
_ICE = [(0, (170, 175, 180)), (0.6, (215, 218, 222)), (1, (245, 247, 250))]

PLANETS = (
    Planet("Mercury", "rocky", 3.9, 200, 0.387, 0.2056, 7.00, 0.2408, 58.65, 0.03,
           ("rocky", {"stops": _GREY, "craters": 90})),
    Planet("Venus", "rocky", 6.8, 370, 0.723, 0.0068, 3.39, 0.6152, 243.02, 177.4,
           ("banded", {"stops": [(0, (180, 140, 80)), (0.5, (220, 190, 130)),
                                 (1, (245, 225, 175))], "bands": 5.0, "turbulence": 0.25,
                       "contrast": 0.5})),
    Planet("Earth", "rocky", 7.0, 550, 1.0, 0.0167, 0.0, 1.0, 0.9973, 23.44, ("earth", {})),
    Planet("Mars", "rocky", 4.8, 730, 1.524, 0.0934, 1.85, 1.8808, 1.026, 25.19,
           ("polar_rock", {"stops": [(0, (90, 40, 20)), (0.45, (170, 80, 40)),
                                     (1, (220, 140, 90))]})),
    Planet("Jupiter", "gas", 35.0, 1900, 5.203, 0.0484, 1.30, 11.862, 0.4135, 3.13,
           ("banded", {"stops": [(0, (120, 80, 55)), (0.35, (190, 150, 110)),
                                 (0.7, (230, 215, 190)), (1, (250, 245, 235))],
                       "storm": (-22.0, 40.0, 9.0, (190, 90, 60))})),
    Planet("Saturn", "gas", 29.2, 2400, 9.537, 0.0539, 2.49, 29.457, 0.444, 26.73,
           ("banded", {"stops": [(0, (170, 140, 90)), (0.5, (215, 190, 140)),
                                 (1, (240, 225, 190))], "bands": 10.0, "contrast": 0.6})),
    Planet("Uranus", "gas", 12.7, 2850, 19.19, 0.0473, 0.77, 84.011, 0.718, 97.77,
           ("banded", {"stops": [(0, (140, 200, 210)), (1, (185, 230, 235))], "bands": 6.0,
                       "contrast": 0.25})),
    Planet("Neptune", "gas", 12.3, 3330, 30.07, 0.0086, 1.77, 164.79, 0.671, 28.32,
           ("banded", {"stops": [(0, (40, 70, 170)), (0.6, (70, 110, 210)), (1, (130, 170, 235))],
                       "bands": 8.0, "contrast": 0.5,
                       "storm": (-20.0, 120.0, 7.0, (25, 35, 110))})),
)

MOONS = (
    Moon("Moon", "Earth", 1.9, 15, 27.32, ("rocky", {"stops": _GREY, "craters": 70})),
    Moon("Phobos", "Mars", 0.5, 7.5, 0.319, ("rocky", {"stops": _DARK, "craters": 15})),
    Moon("Deimos", "Mars", 0.4, 10.5, 1.263, ("rocky", {"stops": _DARK, "craters": 10})),
    Moon("Io", "Jupiter", 2.0, 48, 1.769, ("volcanic", {})),
    Moon("Europa", "Jupiter", 1.7, 58, 3.551,
         ("ice", {"stops": [(0, (180, 160, 130)), (1, (240, 235, 220))], "cracks": 1.0,
                  "craters": 0})),
    Moon("Ganymede", "Jupiter", 2.9, 70, 7.155,
         ("rocky", {"stops": [(0, (90, 80, 70)), (0.6, (150, 140, 125)), (1, (205, 200, 190))],
                    "craters": 40})),
    Moon("Callisto", "Jupiter", 2.6, 85, 16.69, ("rocky", {"stops": _DARK, "craters": 120})),
    Moon("Mimas", "Saturn", 0.7, 72, 0.942, ("ice", {"stops": _ICE, "cracks": 0.0, "craters": 20})),
    Moon("Enceladus", "Saturn", 0.8, 78, 1.370, ("ice", {"stops": _ICE, "cracks": 0.6})),
    Moon("Tethys", "Saturn", 1.1, 86, 1.888, ("ice", {"stops": _ICE, "cracks": 0.2})),
    Moon("Dione", "Saturn", 1.2, 95, 2.737, ("ice", {"stops": _ICE, "cracks": 0.4})),
    Moon("Rhea", "Saturn", 1.5, 108, 4.518, ("ice", {"stops": _ICE, "cracks": 0.1, "craters": 30})),
    Moon("Titan", "Saturn", 2.8, 135, 15.95,
         ("banded", {"stops": [(0, (190, 130, 50)), (1, (225, 170, 80))], "bands": 3.0,
                     "contrast": 0.2})),
    Moon("Iapetus", "Saturn", 1.4, 175, 79.32, ("rocky", {"stops": [(0, (40, 30, 25)),
                                                                    (1, (225, 220, 210))],
                                                          "craters": 30})),
    Moon("Miranda", "Uranus", 0.6, 19, 1.413, ("ice", {"stops": _ICE, "cracks": 0.8})),
    Moon("Ariel", "Uranus", 1.0, 24, 2.520, ("ice", {"stops": _ICE, "cracks": 0.3})),
    Moon("Umbriel", "Uranus", 1.0, 29, 4.144, ("rocky", {"stops": _DARK, "craters": 40})),
    Moon("Titania", "Uranus", 1.3, 35, 8.706, ("ice", {"stops": _ICE, "cracks": 0.3})),
    Moon("Oberon", "Uranus", 1.3, 42, 13.46, ("rocky", {"stops": _GREY, "craters": 50})),
    Moon("Triton", "Neptune", 1.5, 25, -5.877,
         ("ice", {"stops": [(0, (190, 170, 165)), (1, (245, 230, 225))], "cracks": 0.3})),
)

#: Saturn's rings, in units of Saturn's radius (C ring inner edge to A ring outer edge), with
#: the Cassini division as a gap.
RINGS_INNER, RINGS_OUTER = 1.24, 2.27
RINGS_TEXTURE = ("rings", {"stops": [(0, (120, 105, 85)), (0.5, (200, 180, 145)),
                                     (1, (235, 220, 190))],
                           "gaps": ((0.62, 0.035), (0.9, 0.008))})

BELTS = (
    Belt("asteroids", "Asteroid", 1000, 1600, (2.1, 3.3), 4, 0.55, 12.0, 1.0,
         ("rocky", {"stops": _DARK, "craters": 25, "crater_deg": (4.0, 25.0)})),
    Belt("kuiper", "KBO", 3500, 3800, (39.0, 48.0), 2, 0.45, 30.0, 1.3,
         ("ice", {"stops": [(0, (120, 100, 95)), (0.6, (175, 150, 140)), (1, (215, 200, 195))],
                  "cracks": 0.0, "craters": 15})),
)

#: The comet: semi-major axis (scene units), eccentricity, inclination (deg), nucleus radius.
COMET_ORBIT = (850.0, 0.7, 18.0)
COMET_RADIUS = 3.0


def layout_au(distance) -> np.ndarray:
    """AU for a layout distance: piecewise linear through the planets, extended outwards, so a
    body placed between planets (the comet) gets a period consistent with theirs."""
    d = np.array([0.0] + [p.distance for p in PLANETS], dtype=np.float64)
    au = np.array([0.0] + [p.au for p in PLANETS], dtype=np.float64)
    x = np.asarray(distance, dtype=np.float64)
    slope = (au[-1] - au[-2]) / (d[-1] - d[-2])
    return np.where(x > d[-1], au[-1] + (x - d[-1]) * slope, np.interp(x, d, au))


def kepler_years(au) -> np.ndarray:
    """Orbital period in years of a semi-major axis in AU (Kepler's third law, solar masses)."""
    return np.asarray(au, dtype=np.float64) ** 1.5


def other_models() -> int:
    """Models besides the belts: Sun, planets, moons, Saturn's rings, comet nucleus and tail."""
    return 1 + len(PLANETS) + len(MOONS) + 1 + 2


#: The original generator wrote 4016 models; by default the belts make up the same total.
TOTAL_MODELS = 4016
DEFAULT_ASTEROIDS = TOTAL_MODELS - other_models()
