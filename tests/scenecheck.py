"""Scene descriptions as plain nested values, for equality checks (plain functions, not fixtures).

Two descriptions are "the same scene" when :func:`plain` gives equal values: every field the
engine uses, with asset paths resolved to absolute normalised paths (a scene written elsewhere
names the same files by another relative path) and source positions, warnings and the list of
files read left out.
"""

from __future__ import annotations

import os

import numpy as np

from engine.core.steps import CurveTranslate, Rotate, Scale, TimedRotate, TimedScale, Translate


def _floats(values) -> tuple:
    return tuple(float(v) for v in np.asarray(values, dtype=np.float64).reshape(-1))


def asset(ref):
    if ref is None:
        return None
    return os.path.normpath(os.path.join(os.path.abspath(ref.base), ref.path))


def step(s) -> tuple:
    if isinstance(s, Translate):
        return ("translate", _floats(s.offset))
    if isinstance(s, Rotate):
        return ("rotate", float(s.angle_deg), _floats(s.axis))
    if isinstance(s, Scale):
        return ("scale", _floats(s.factors))
    if isinstance(s, TimedRotate):
        return ("timed_rotate", float(s.period), _floats(s.axis), bool(s.clockwise))
    if isinstance(s, CurveTranslate):
        return ("curve_translate", float(s.period), _floats(s.points), bool(s.align))
    if isinstance(s, TimedScale):
        return ("timed_scale", float(s.period), _floats(s.points))
    raise AssertionError(f"unknown step {s!r}")


def model(m) -> tuple:
    mat = m.material
    return (asset(m.file), m.name, asset(m.texture), _floats(mat.diffuse), _floats(mat.ambient),
            _floats(mat.specular), _floats(mat.emissive), float(mat.shininess))


def group(g) -> tuple:
    return (tuple(step(s) for s in g.steps), tuple(model(m) for m in g.models),
            tuple(group(c) for c in g.children))


def plain(desc) -> tuple:
    cam = desc.camera
    camera = None
    if cam is not None:
        camera = (_floats(cam.position), _floats(cam.look_at), _floats(cam.up), float(cam.fov_deg),
                  float(cam.near), float(cam.far), cam.kind,
                  None if cam.player is None else group(cam.player))
    lights = tuple((light.kind, _floats(light.position), _floats(light.direction),
                    float(light.cutoff_deg)) for light in desc.lights)
    return (tuple(desc.window), camera, lights, tuple(group(g) for g in desc.groups))


def count_models(desc) -> int:
    def walk(g):
        return len(g.models) + sum(walk(c) for c in g.children)
    return sum(walk(g) for g in desc.groups)


def iter_models(desc):
    stack = list(desc.groups)
    while stack:
        g = stack.pop()
        yield from g.models
        stack.extend(g.children)
