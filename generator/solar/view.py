"""The view the solar system opens on: the README's picture, as the scene's own camera and time.

The scene starts at ``OPENING_TIME`` seconds of the default clock (times the time scale, so every
body is where it would be at 630 s; a frozen clock starts at 0), when Jupiter and Saturn stand
about 12 degrees apart on the far side of the Sun.  The camera is behind and above the Sun,
looking out along longitude 22 degrees with a long lens (``OPENING_CAMERA``), the axes hidden
(``<window axis="false">``) and the window 16:9, as the README's picture.

:func:`opening_camera` keeps that camera's direction and lens, centres the view on the eight
planets and moves as close as it can with every planet's sphere inside (``MARGIN`` of the
half-width spare): the planets stand elsewhere with another seed or time scale, and the picture
still holds them all.
"""

from __future__ import annotations

import math

import numpy as np

from engine.core.curves import CurveSet

#: The window of the generated scene: 16:9 like the README's picture (960 x 540).
WINDOW = (1024, 576)
#: Seconds of the default clock (time scale 1) the scene opens at.
OPENING_TIME = 630.0
#: The README's camera: position, lookAt, vertical fov (degrees), near, far.
OPENING_CAMERA = {"position": (-1529.9, 700.0, -618.1), "look_at": (1205.3, -260.0, 487.0),
                  "fov": 31.0, "near": 1.0, "far": 10000.0}
#: Fraction of the half-width (and half-height) kept clear around the outermost planet.
MARGIN = 0.05


def opening_time(time_scale: float) -> float:
    """The start time for a clock ``time_scale`` times slower than the default (0: frozen)."""
    return OPENING_TIME * time_scale if time_scale > 0 else 0.0


def _extent(position, axes, centres, radii):
    """Per planet the view-space depth and the tangents of its sphere's left, right, bottom
    and top edges: (depth, x0, x1, y0, y1), each (n,)."""
    forward, right, up = axes
    rel = centres - position
    depth = rel @ forward
    x, y = rel @ right, rel @ up
    safe = np.maximum(depth, 1e-9)
    return depth, (x - radii) / safe, (x + radii) / safe, (y - radii) / safe, (y + radii) / safe


def _centred(look_at, back, k, axes, centres, radii):
    """The camera at ``k`` times ``back`` from a lookAt shifted so that the planets' extent is
    centred in the view (two passes suffice: the shift changes the depths only a little)."""
    forward, right, up = axes
    for _ in range(2):
        position = look_at + k * back
        depth, x0, x1, y0, y1 = _extent(position, axes, centres, radii)
        distance = float(np.linalg.norm(k * back))
        shift = 0.5 * (x0.min() + x1.max()) * right + 0.5 * (y0.min() + y1.max()) * up
        look_at = look_at + distance * shift
    return look_at + k * back, look_at


def _fits(position, axes, tan_x, tan_y, centres, radii) -> bool:
    depth, x0, x1, y0, y1 = _extent(position, axes, centres, radii)
    if (depth - radii <= OPENING_CAMERA["near"]).any():
        return False
    limit_x, limit_y = (1 - MARGIN) * tan_x, (1 - MARGIN) * tan_y
    return bool(x0.min() >= -limit_x and x1.max() <= limit_x
                and y0.min() >= -limit_y and y1.max() <= limit_y)


def opening_camera(orbits, periods, radii, t: float, aspect: float = WINDOW[0] / WINDOW[1]):
    """(position, look_at, fov, near, far) showing every planet at time ``t``: the README's
    direction and lens, centred on the planets and as close as they all fit.

    ``orbits``: each planet's Catmull-Rom loop (N, 3) as written in the scene, ``periods``
    their periods (0: frozen at the first point), ``radii`` the planets' radii."""
    moving = [i for i, p in enumerate(periods) if p > 0]
    centres = np.array([loop[0] for loop in orbits], dtype=np.float64)
    if moving:
        curves = CurveSet([orbits[i] for i in moving], [periods[i] for i in moving])
        centres[moving] = curves.evaluate(t)[0]
    radii = np.asarray(radii, dtype=np.float64)
    look_at = np.array(OPENING_CAMERA["look_at"])
    back = np.array(OPENING_CAMERA["position"]) - look_at
    forward = -back / np.linalg.norm(back)
    right = np.cross(forward, (0.0, 1.0, 0.0))
    right /= np.linalg.norm(right)
    axes = (forward, right, np.cross(right, forward))
    tan_y = math.tan(math.radians(OPENING_CAMERA["fov"]) / 2)
    tan_x = tan_y * aspect
    near, far = 0.05, 1.0
    while not _fits(*_centred(look_at, back, far, axes, centres, radii)[:1], axes, tan_x, tan_y,
                    centres, radii) and far < 1e6:
        near, far = far, 2 * far
    for _ in range(40):  # bisection on the distance: the closest view that holds them all
        mid = 0.5 * (near + far)
        position, _ = _centred(look_at, back, mid, axes, centres, radii)
        fits = _fits(position, axes, tan_x, tan_y, centres, radii)
        near, far = (near, mid) if fits else (mid, far)
    position, look_at = _centred(look_at, back, far, axes, centres, radii)
    clip = max(OPENING_CAMERA["far"], 2.0 * float(np.linalg.norm(look_at - position)))
    return position, look_at, OPENING_CAMERA["fov"], OPENING_CAMERA["near"], clip
