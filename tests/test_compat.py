"""Compatibility with the original generator: the command in each original model's header,
run through our generator, describes the same surface."""

from __future__ import annotations

import shlex

import numpy as np
import pytest

from engine.io import read_obj
from generator.params import parse_arguments
from generator.registry import default_registry

REGISTRY = default_registry()

#: Models whose surface we changed on purpose (SEED_FEATURES.md section 9), with the reason.
FIXED = {"mobiusStrip": "width range and twist count fixed (section 9, item 3)"}


def _nearest(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """For each row of a, the distance to the nearest row of b (chunked brute force)."""
    out = np.empty(len(a))
    for start in range(0, len(a), 512):
        chunk = a[start:start + 512]
        d2 = ((chunk[:, None, :] - b[None, :, :]) ** 2).sum(axis=2)
        out[start:start + 512] = np.sqrt(d2.min(axis=1))
    return out


def _tolerance(values: np.ndarray) -> float:
    """1e-5, relative to the model's size: the original wrote 6 significant digits."""
    return 1e-5 * max(1.0, float(np.abs(values).max()))


def _ours(header: str, folder):
    words = shlex.split(header.lstrip("#"))
    name, args = words[0], words[1:]
    prim = REGISTRY.get(name)
    if name == "patch":  # the header echoes the original's path; the file sits beside the model
        args[0] = str(folder / args[0].rsplit("/", 1)[-1])
        if not (folder / args[0]).exists():
            args[0] = str(folder.parent.parent / "seed-project" / "patches" / args[0].rsplit("/", 1)[-1])
    return name, prim(uv="original", **parse_arguments(name, prim.params, args))


def _models(shared):
    for folder in (shared / "seed-tests" / "models", shared / "seed-project" / "models",
                   shared / "seed-project" / "solar-system"):
        for path in sorted(folder.glob("*.3d")):
            header = path.read_text().split("\n", 1)[0]
            if header.startswith("# "):
                yield path, header


def test_every_original_model_describes_the_same_surface(shared):
    checked = []
    for path, header in _models(shared):
        name, mesh = _ours(header, path.parent)
        if name in FIXED:
            continue
        theirs = np.unique(read_obj(path).positions, axis=0)
        ours = np.unique(mesh.positions.round(9), axis=0)
        tol = _tolerance(theirs)
        assert _nearest(ours, theirs).max() < tol, f"{path.name}: we generate extra positions"
        assert _nearest(theirs, ours).max() < tol, f"{path.name}: we miss positions"
        checked.append(path.name)
    assert {"sphere_1_10_10.3d", "box_2_3.3d", "cone_1_2_4_3.3d", "plane_2_3.3d",
            "bezier_10.3d", "kleinBottle.3d", "gear.3d", "torus.3d"} <= set(checked)


@pytest.mark.parametrize("model", ["plane.3d", "boxSingleTexture.3d", "boxMultiTexture.3d",
                                   "cylinderSingleTexture.3d", "cylinderMultiTexture.3d",
                                   "torus.3d", "teapot.3d"])
def test_texture_coordinates_agree_with_the_original(shared, model):
    """Same (position, texcoord) pairs with ``--uv original``, so textures painted for the
    original's layouts map the same way."""
    path = shared / "seed-project" / "models" / model
    _, mesh = _ours(path.read_text().split("\n", 1)[0], path.parent)
    theirs = read_obj(path)
    a = np.hstack([mesh.positions, mesh.texcoords])
    b = np.hstack([theirs.positions, theirs.texcoords])
    assert _nearest(a, b).max() < _tolerance(b)
    assert _nearest(b, a).max() < _tolerance(b)


def test_sphere_texcoords_agree_except_the_fixed_south_cap(shared):
    path = shared / "seed-tests" / "models" / "sphere_1_10_10.3d"
    _, mesh = _ours("# sphere 1 10 10", path.parent)
    theirs = read_obj(path)
    keep = lambda m: m.positions[:, 1] > -0.999  # noqa: E731 - all but the south pole
    a = np.hstack([mesh.positions, mesh.texcoords])[keep(mesh)]
    b = np.hstack([theirs.positions, theirs.texcoords])[keep(theirs)]
    assert _nearest(a, b).max() < 1e-5
