"""Newell's teapot (Martin Newell, 1975; public domain) as 32 bicubic Bezier patches, Z up.

``python -m generator.data.teapot`` writes ``teapot.patch`` beside this file, the copy the
generator finds by name (``generator patch teapot 10 out.3d``); tests/test_teapot_data.py checks
that the shipped file is what this writes.

The data is built here from the design's own description rather than listed point by point: the
rim, body, lid and bottom are profile curves turned about the Z axis, each quarter turn a cubic
whose middle control points stand KAPPA = 0.56 of the radius out (Newell's circle
approximation, rounded to three decimals as his table is); the handle and the spout are tubes
swept through four stations, each cross-section half a rounded box of the given half-width.  Rows
of a patch (u) run along the profile or the sweep, columns (v) round the part, so the normal
P_v x P_u points outwards (the generator's convention for patches).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

KAPPA = 0.56
HERE = Path(__file__).resolve().parent
PATCH_FILE = HERE / "teapot.patch"

#: Profile curves (radius, height), each four Bezier control points, turned about Z.
PROFILES = {
    "rim": ((1.4, 2.4), (1.3375, 2.53125), (1.4375, 2.53125), (1.5, 2.4)),
    "upper body": ((1.5, 2.4), (1.75, 1.875), (2.0, 1.35), (2.0, 0.9)),
    "lower body": ((2.0, 0.9), (2.0, 0.45), (1.5, 0.225), (1.5, 0.15)),
    "lid knob": ((0.0, 3.15), (0.8, 3.15), (0.0, 2.85), (0.2, 2.7)),
    "lid": ((0.2, 2.7), (0.4, 2.55), (1.3, 2.55), (1.3, 2.4)),
    "bottom": ((1.5, 0.15), (1.5, 0.075), (1.425, 0.0), (0.0, 0.0)),
}
#: Round the middle points' offset (KAPPA r) as Newell's table does: 0.448 is written 0.45.
OFFSET_OVERRIDES = {0.8: 0.45}

#: Swept tubes: per station (x, z) of the section's two edges and its half-width in y.
SWEEPS = {
    "upper handle": [((-1.6, 2.025), (-1.5, 2.25), 0.3), ((-2.3, 2.025), (-2.5, 2.25), 0.3),
                     ((-2.7, 2.025), (-3.0, 2.25), 0.3), ((-2.7, 1.8), (-3.0, 1.8), 0.3)],
    "lower handle": [((-2.7, 1.8), (-3.0, 1.8), 0.3), ((-2.7, 1.575), (-3.0, 1.35), 0.3),
                     ((-2.5, 1.125), (-2.65, 0.9375), 0.3), ((-2.0, 0.9), (-1.9, 0.6), 0.3)],
    "lower spout": [((1.7, 1.425), (1.7, 0.6), 0.66), ((2.6, 1.425), (3.1, 0.825), 0.66),
                    ((2.3, 2.1), (2.4, 2.025), 0.25), ((2.7, 2.4), (3.3, 2.4), 0.25)],
    "upper spout": [((2.7, 2.4), (3.3, 2.4), 0.25), ((2.8, 2.475), (3.525, 2.49375), 0.25),
                    ((2.9, 2.475), (3.45, 2.5125), 0.15), ((2.8, 2.4), (3.2, 2.4), 0.15)],
}


def _offset(r: float) -> float:
    return OFFSET_OVERRIDES.get(r, round(KAPPA * r, 3))


def _turned(profile) -> list[np.ndarray]:
    """Four patches (4, 4, 3), one per quarter turn, starting at +X and turning towards -Y."""
    quarter = np.array([[(r, 0.0, z), (r, -_offset(r), z), (_offset(r), -r, z), (0.0, -r, z)]
                        for r, z in profile])
    patches = []
    for k in range(4):
        c, s = round(np.cos(-k * np.pi / 2)), round(np.sin(-k * np.pi / 2))
        x, y = quarter[..., 0], quarter[..., 1]
        patches.append(np.stack([c * x - s * y, s * x + c * y, quarter[..., 2]], -1) + 0.0)
    return patches


def _swept(stations) -> list[np.ndarray]:
    """Two patches: the -Y half of the tube and its mirror image, rows along the sweep."""
    half = np.array([[(a[0], 0.0, a[1]), (a[0], -w, a[1]), (b[0], -w, b[1]), (b[0], 0.0, b[1])]
                     for a, b, w in stations])
    mirror = half[:, ::-1] * [1.0, -1.0, 1.0] + 0.0  # reversed columns keep the normals outside
    return [half, mirror]


def patches() -> np.ndarray:
    """The 32 patches: (32, 4, 4, 3) float64."""
    out = []
    for name in ("rim", "upper body", "lower body"):
        out += _turned(PROFILES[name])
    for name in ("upper handle", "lower handle", "lower spout", "upper spout"):
        out += _swept(SWEEPS[name])
    for name in ("lid knob", "lid", "bottom"):
        out += _turned(PROFILES[name])
    return np.array(out)


def patch_text() -> str:
    """The .patch file: shared control points written once, in order of first use."""
    control = patches().reshape(-1, 3)
    points, index = {}, []
    for p in control:
        key = tuple(float(v) for v in p)
        index.append(points.setdefault(key, len(points)))
    lines = ["# Newell's teapot (1975, public domain): 32 bicubic Bezier patches, Z up.",
             "# Written by generator/data/teapot.py.", str(len(control) // 16)]
    lines += [", ".join(str(i) for i in index[k:k + 16]) for k in range(0, len(index), 16)]
    lines.append(str(len(points)))
    lines += [", ".join(f"{v:g}" for v in p) for p in points]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    PATCH_FILE.write_text(patch_text())
    print(f"wrote {PATCH_FILE}")
