"""The XML scene schema as tables: which attributes and children each element may have, the
accepted light and camera types, the limits.  The readers (engine.io.scene_xml and
engine.io.scene_xml_view) check elements against these; docs/SCENE_FORMAT.md describes them."""

from __future__ import annotations

import math

import numpy as np

#: Groups nested deeper than this (includes count), and files including each other deeper than
#: this, are refused: it bounds the recursion.
MAX_GROUP_DEPTH = 100
#: Include directives processed for one scene at most (a diamond of includes grows fast).
MAX_INCLUDES = 1000
#: Largest accepted window side, in pixels.
MAX_WINDOW_SIDE = 100_000

INF = math.inf
XYZ = ("x", "y", "z")
POS = ("posx", "posy", "posz")
DIR = ("dirx", "diry", "dirz")
RGB = ("r", "g", "b")

ATTRS = {
    "world": frozenset(), "lights": frozenset(), "models": frozenset(), "xmls": frozenset(),
    "transform": frozenset(),
    "color": frozenset(RGB),    # <color r g b/>: the diffuse colour, as some engines write it
    "window": frozenset({"width", "height", "axis", "time"}),
    "camera": frozenset({"type"}),
    "position": frozenset(XYZ), "lookat": frozenset(XYZ), "up": frozenset(XYZ),
    "point": frozenset(XYZ),
    "projection": frozenset({"fov", "near", "far"}),
    "light": frozenset({"type", "cutoff", *POS, *DIR}),
    "group": frozenset({"file"}),
    "translate": frozenset({"time", "align", *XYZ}),
    "rotate": frozenset({"angle", "time", "clockwise", *XYZ}),
    "scale": frozenset({"time", *XYZ}),
    "model": frozenset({"file", "name", "color"}),   # color="#rrggbb": the diffuse colour
    "texture": frozenset({"file"}),
    "xml": frozenset({"file"}),
    "diffuse": frozenset(RGB), "ambient": frozenset(RGB), "specular": frozenset(RGB),
    "emissive": frozenset(RGB),
    "shininess": frozenset({"value"}),
}
CHILDREN = {
    "world": frozenset({"window", "camera", "lights", "group", "xmls"}),
    "camera": frozenset({"position", "lookat", "up", "projection", "group"}),
    "lights": frozenset({"light"}),
    "group": frozenset({"transform", "models", "group", "xmls"}),
    "xmls": frozenset({"xml"}),
    "transform": frozenset({"translate", "rotate", "scale"}),
    "curve": frozenset({"point"}),
    "models": frozenset({"model", "texture", "color"}),  # the last two: see scene_xml.models
    "model": frozenset({"texture", "color"}),
    "color": frozenset({"diffuse", "ambient", "specular", "emissive", "shininess"}),
}
LIGHT_KINDS = {"point": "point", "directional": "directional", "spot": "spot",
               "spotlight": "spot"}
CAMERA_KINDS = {"orbital": "orbital", "free": "free", "thirdperson": "thirdperson",
                "third_person": "thirdperson", "third-person": "thirdperson"}


def attr_text(el, key: str) -> str:
    """The value of attribute ``key`` (lower case) of ``el`` written in any case, or ""."""
    for k, v in el.items():
        if k.lower() == key:
            return v
    return ""


def as_array(values) -> np.ndarray:
    """float64 array of parsed values."""
    return np.asarray(values, dtype=np.float64)
