"""Reader of XML world files into a :class:`SceneDesc` (plain data; nothing is loaded or built).

The schema is the assignment's (SEED_FEATURES 4.1) with these tolerances and extensions:

* element and attribute names in any case (``posX``/``posx``, ``<LookAt>``), comments, whitespace
  around numbers, the children of an element in any order (``<models>`` before ``<transform>``),
  any number of top-level groups;
* booleans ``true``/``false``/``1``/``0`` in any case; anything else is an error;
* light ``type`` is ``point``, ``directional`` (the default), ``spot`` or ``spotlight``, any case;
  camera ``type`` is ``orbital`` (the default), ``free`` or ``thirdperson`` (also
  ``third_person``/``thirdPerson``), which needs a nested ``<group>``: the player;
* several ``<transform>`` elements, and several steps of one kind in one, are all applied in
  document order; ``<translate time=T>`` / ``<scale time=T>`` with >= 4 ``<point>`` children are
  closed Catmull-Rom loops; ``<rotate time=T>`` is a full turn every T seconds (``time`` wins over
  ``angle``); a rotate needs ``angle`` or ``time`` and a non-zero axis;
* missing coordinates are 0 (1 for scale factors, including timed-scale points); a missing
  ``<up>`` is (0, 1, 0); a ``<projection>`` without ``fov`` gives 60 degrees (the original's
  double-radians bug is fixed);
* a missing ``<window>`` (or width/height) is 512 with a warning; a missing ``<camera>`` gives
  ``camera = None`` with a warning (the camera will frame the scene);
* colours are 0-255 divided by 255 (not clamped); missing components keep the assignment defaults
  (diffuse 200, ambient 50, specular 0, emissive 0, shininess 0);
* includes: ``<group file="x.xml">`` adds x.xml's top-level groups as children of the group, and
  ``<xmls><xml file="x.xml"/></xmls>`` (in the world or a group) adds them at that level.  An
  included world contributes its groups only: its ``<lights>``, ``<camera>`` and ``<window>``
  are dropped with one warning per included file naming them (a wall included six times with
  its light would light the scene six times over).  Paths are found like models and textures:
  relative to the including file, then in each ``assets`` folder (the error lists each place
  tried once); a cycle is an error naming the chain.

Unknown elements and attributes are ignored with one warning per distinct name (logged on
``engine.io`` and kept in ``SceneDesc.warnings`` as ``file:line:col: message``); ``strict=True``
makes every warning an error.  Every other problem is a :class:`FormatError` at ``file:line:col``
that names the element or attribute and what was expected.  Parsing itself is
:mod:`engine.io.xml_safe` (no DTDs, no entities, no network, 256 MiB at most).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from engine.core.errors import FormatError
from engine.core.steps import (
    CurveTranslate, GrowScale, Rotate, Scale, TimedRotate, TimedScale, Translate,
)
from engine.io import scene_cache
from engine.io.assets import resolve
from engine.io.inputs import rooted
from engine.io.scene_desc import (
    DEFAULT_WINDOW, AssetRef, GroupDesc, LightDesc, MaterialDesc, ModelDesc, SceneDesc,
)
from engine.io.scene_schema import (
    ATTRS, CHILDREN, INF, MAX_GROUP_DEPTH, MAX_INCLUDES, RGB, XYZ, attr_text,
)
from engine.io.scene_xml_view import ViewReader
from engine.io.xml_fields import BOOLEAN_WORDS, XmlDoc, plain_points, quote
from engine.io.xml_safe import parse_xml, read_xml_bytes, to_bytes


def read_scene(path: str | os.PathLike, *, strict: bool = False,
               assets: list | None = None) -> SceneDesc:
    """Read an XML world file and its includes (looked for beside the including file, then in
    each folder of ``assets``, as models and textures are).  A big file read before with the
    same bytes is not parsed again (:mod:`engine.io.scene_cache`).

    Raises:
        FormatError: unreadable, unsafe or malformed XML, or a scene that breaks the schema (with
            file:line:col); with ``strict``, also anything that would only be a warning.
    """
    name = os.fspath(path)
    data = read_xml_bytes(name)
    desc = scene_cache.lookup(name, data, strict)  # a big file read before: its description
    if desc is None:
        desc = _Reader(name, strict, assets).scene(name, data)
        scene_cache.keep(name, data, strict, desc)
    return desc


def parse_scene(source: str | bytes, path: str | os.PathLike = "<string>", *,
                strict: bool = False, assets: list | None = None) -> SceneDesc:
    """Parse XML world text; ``path`` names it in messages and its folder is the base of the
    relative paths (assets and includes).  Raises FormatError like :func:`read_scene`."""
    name = os.fspath(path)
    return _Reader(name, strict, assets).scene(name, to_bytes(source))


class _Reader(ViewReader):
    """The state of one read: warnings so far, the include chain, lights from includes."""

    ATTRS = ATTRS
    CHILDREN = CHILDREN

    def __init__(self, name: str, strict: bool, assets: list | None = None):
        super().__init__(strict)
        self.files: list[Path] = []
        self.search = [Path(p) for p in (assets or [])]
        self.root_lights: list[LightDesc] = []
        self._dropped_said: set[str] = set()   # included files already warned about
        self._loose: dict[str, tuple] = {}     # file -> (loose <texture>/<color> count, first)
        self._loose_said: set[str] = set()
        self._stack: list[tuple[str, str]] = []      # (real path, display name) being read
        self._cache: dict[str, bytes] = {}
        self._includes = 0
        self._root_dir = os.path.dirname(os.path.abspath(name))

    # ------------------------------------------------------------------ files and includes

    def _display(self, path: str) -> str:
        try:
            return os.path.relpath(os.path.abspath(path), self._root_dir)
        except ValueError:          # another drive (Windows)
            return path

    def _remember(self, path: str, real: str, data: bytes) -> None:
        if real not in self._cache:
            self._cache[real] = data
            self.files.append(Path(path))

    def scene(self, name: str, data: bytes) -> SceneDesc:
        real = os.path.realpath(name)
        self._remember(name, real, data)
        doc = XmlDoc(name, data, parse_xml(data, name))
        root = self._root(doc)
        self._stack.append((real, self._display(name)))
        (window, axes, start), camera, groups = self.world(doc, root, depth=0, main=True)
        self._stack.pop()
        return SceneDesc(path=Path(name), window=window, axes=axes, start_time=start,
                         camera=camera,
                         lights=self.root_lights, groups=groups,
                         warnings=self.warnings, files=self.files)

    @staticmethod
    def _root(doc: XmlDoc):
        root = doc.src.root
        tag = root.tag if isinstance(root.tag, str) else "?"
        if tag.lower() != "world":
            raise FormatError(f"the root element must be <world>, got <{tag}>", doc.src.pos(root))
        return root

    def include(self, doc: XmlDoc, el, written: str, depth: int) -> list[GroupDesc]:
        """The top-level groups of the file ``written`` (relative to doc), lights set aside."""
        where = doc.src.pos(el)
        self._includes += 1
        if self._includes > MAX_INCLUDES:
            raise FormatError(f"more than {MAX_INCLUDES} includes in one scene", where)
        if len(self._stack) > MAX_GROUP_DEPTH:   # <xmls> chains nest files but not groups
            raise FormatError(f"includes are nested more than {MAX_GROUP_DEPTH} deep", where)
        path = os.path.join(doc.base, rooted(written))
        if not os.path.lexists(path):  # beside the includer first, then in each --assets folder
            try:
                path = os.fspath(resolve(AssetRef(written, Path(doc.base), where), self.search))
            except FormatError as exc:
                raise FormatError(f"included {exc.message}", where) from None
        real = os.path.realpath(path)
        if any(real == seen for seen, _ in self._stack):
            chain = [shown for _, shown in self._stack] + [self._display(path)]
            raise FormatError("include cycle: " + " -> ".join(chain), where)
        data = self._cache.get(real)
        if data is None:
            if os.path.exists(path) and not os.path.isfile(path):  # /dev/zero, a FIFO, a folder
                raise FormatError(f"included file '{path}' is not a regular file", where)
            data = read_xml_bytes(path, where, "included file")
            self._remember(path, real, data)
        sub = XmlDoc(path, data, parse_xml(data, path))
        root = self._root(sub)
        self._stack.append((real, self._display(path)))
        try:
            return self.world(sub, root, depth, main=False)[2]
        finally:
            self._stack.pop()

    # ------------------------------------------------------------------ world

    def world(self, doc: XmlDoc, root, depth: int, main: bool):
        """((size, axes, start time), camera, groups) of a <world>; an included world's
        lights, window and camera are dropped (one warning per included file)."""
        self.attrs(doc, root, "world")
        groups: list[GroupDesc] = []
        window = camera = None
        dropped: dict[str, int] = {}
        for name, child in self.children(doc, root, "world"):
            if name == "group":
                groups.append(self.group(doc, child, depth + 1))
            elif name == "xmls":
                self.xmls(doc, child, groups, depth)
            elif not main:
                if name == "lights":   # still checked: a broken light is an error anywhere
                    self.attrs(doc, child, "lights")
                    for _, light in self.children(doc, child, "lights"):
                        self.light(doc, light)
                        dropped["light"] = dropped.get("light", 0) + 1
                dropped.setdefault(name, 0)
            elif name == "lights":
                self.attrs(doc, child, "lights")
                self.root_lights.extend(self.light(doc, light) for _, light in
                                        self.children(doc, child, "lights"))
            elif (window if name == "window" else camera) is not None:
                self.warn(doc.src.pos(child),
                          f"duplicate <{child.tag}> in <{root.tag}> (only the first is used)")
            elif name == "window":
                window = self.window(doc, child)
            else:
                camera = self.camera(doc, child)
        if main:
            if window is None:
                self.warn(doc.src.pos(root), "no <window>: using "
                          f"{DEFAULT_WINDOW[0]}x{DEFAULT_WINDOW[1]}")
                window = (DEFAULT_WINDOW, True, 0.0)
            if camera is None:
                self.warn(doc.src.pos(root), "no <camera>: the camera will frame the scene")
        elif dropped and doc.name not in self._dropped_said:
            self._dropped_said.add(doc.name)
            what = [f"<{n}>" + (f" ({dropped['light']} light{'s' * (dropped['light'] != 1)})"
                                if n == "lights" else "")
                    for n in ("lights", "camera", "window") if n in dropped]
            self.warn(doc.src.pos(root), f"included world: dropped its {', '.join(what)} (an "
                                         "included file contributes its groups only)")
        self._said_loose_parts(doc)
        return window, camera, groups

    def group(self, doc: XmlDoc, el, depth: int) -> GroupDesc:
        if depth > MAX_GROUP_DEPTH:
            raise FormatError(f"groups are nested more than {MAX_GROUP_DEPTH} deep",
                              doc.src.pos(el))
        a = self.attrs(doc, el, "group")
        group = GroupDesc(pos=doc.src.pos(el))
        if "file" in a:
            group.children.extend(self.include(doc, el, self.required(doc, el, a, "file"),
                                               depth))
        steps: list = []
        for name, child in self.children(doc, el, "group"):
            if name == "group":
                group.children.append(self.group(doc, child, depth + 1))
            elif name == "transform":
                self.transform(doc, child, steps)
            elif name == "models":
                group.models.extend(self.models(doc, child))
            else:
                self.xmls(doc, child, group.children, depth)
        group.steps = tuple(steps)
        return group

    def xmls(self, doc: XmlDoc, el, out: list, depth: int) -> None:
        self.attrs(doc, el, "xmls")
        for _, child in self.children(doc, el, "xmls"):
            a = self.attrs(doc, child, "xml")
            out.extend(self.include(doc, child, self.required(doc, child, a, "file"), depth))

    def transform(self, doc: XmlDoc, el, steps: list) -> None:
        self.attrs(doc, el, "transform")
        for name, child in self.children(doc, el, "transform"):
            a = self.attrs(doc, child, name)
            if name == "translate":
                steps.append(self._translate(doc, child, a))
            elif name == "rotate":
                steps.append(self._rotate(doc, child, a))
            else:
                steps.append(self._scale(doc, child, a))

    def _translate(self, doc: XmlDoc, el, a: dict):
        if "time" not in a:
            self.no_children(doc, el, 'points need time="seconds"')
            return Translate(self.vec(doc, el, a, XYZ, 0.0))
        period = self._period(doc, el, a, backwards=True)
        word = a.get("align", "false").strip().lower()
        if word != "outward" and word not in BOOLEAN_WORDS:
            raise self.attr_error(doc, el, "align", "must be true, false (or 1, 0) or outward, "
                                                    f"got {quote(a['align'])}")
        points = _direction(self._curve(doc, el, 0.0), period)
        if word == "outward":
            return CurveTranslate(abs(period), points, outward=True)
        return CurveTranslate(abs(period), points, BOOLEAN_WORDS[word])

    def _scale(self, doc: XmlDoc, el, a: dict):
        if "time" not in a:
            self.no_children(doc, el, 'points need time="seconds"')
            return Scale(self.vec(doc, el, a, XYZ, 1.0))
        if not any(isinstance(child.tag, str) and child.tag.lower() == "point" for child in el):
            # no points: grow linearly from 0 to the factors written, then hold (an extension)
            return GrowScale(self._period(doc, el, a), self.vec(doc, el, a, XYZ, 1.0))
        period = self._period(doc, el, a, backwards=True)
        return TimedScale(abs(period), _direction(self._curve(doc, el, 1.0), period))

    def _rotate(self, doc: XmlDoc, el, a: dict):
        self.no_children(doc, el, "<rotate> has no children")
        timed = "time" in a
        if not timed and "angle" not in a:
            raise FormatError(f'<{el.tag}> is missing required attribute "angle" (or "time" for '
                              "a timed rotation)", doc.src.pos(el))
        period = self._period(doc, el, a, backwards=True) if timed else 0.0
        angle = 0.0 if timed else self.number(doc, el, "angle", a["angle"])
        axis = self.vec(doc, el, a, XYZ, 0.0)
        if axis == [0.0, 0.0, 0.0]:
            if not timed and angle == 0.0:  # "no rotation", as some exporters write it
                self.warn(doc.src.pos(el), f"<{el.tag}> with angle 0 and axis (0, 0, 0): "
                                           "the identity (no rotation)")
                return Rotate(0.0, (0.0, 1.0, 0.0))
            raise FormatError(f"<{el.tag}> axis (x, y, z) must not be (0, 0, 0)",
                              doc.src.pos(el))
        if timed:
            clockwise = self.boolean(doc, el, a, "clockwise", False)
            return TimedRotate(abs(period), axis, clockwise != (period < 0))
        return Rotate(angle, axis)

    def _period(self, doc: XmlDoc, el, a: dict, backwards: bool = False) -> float:
        """The ``time`` in seconds: > 0, or with ``backwards`` any non-zero value (a negative
        time runs the step backwards with the same period)."""
        period = self.number(doc, el, "time", a["time"])
        if period == 0 or (period < 0 and not backwards):
            raise self.attr_error(doc, el, "time", f"must be {'non-zero' if backwards else '> 0'}"
                                                   f" seconds, got {period:g}")
        return period

    def _curve(self, doc: XmlDoc, el, default: float):
        points = plain_points(el)
        if points is not None and len(points) >= 4 and np.isfinite(points).all():
            return points
        allowed = ATTRS["point"]
        points = []
        for _, point in self.children(doc, el, "curve"):
            a = {k.lower(): v for k, v in point.items()}
            if a.keys() != allowed:             # the common case is exactly x, y, z
                a = self.attrs(doc, point, "point")
            if len(point):
                self.no_children(doc, point, "<point> has no children")
            points.append(self.vec(doc, point, a, XYZ, default))
        if len(points) < 4:
            raise FormatError(f'<{el.tag} time="{attr_text(el, "time")}"> needs at least 4 '
                              f"<point> elements (a closed Catmull-Rom curve), got {len(points)}",
                              doc.src.pos(el))
        return points

    # ------------------------------------------------------------------ models

    def models(self, doc: XmlDoc, el) -> list[ModelDesc]:
        """The models of a <models>.  A <texture> or <color> written after a self-closed
        <model/>, as a sibling, belongs to that model (some engines' scenes are written so):
        taken, and counted for one warning per file (:meth:`_said_loose_parts`)."""
        self.attrs(doc, el, "models")
        out: list[ModelDesc] = []
        for name, child in self.children(doc, el, "models"):
            if name == "model":
                out.append(self.model(doc, child))
                continue
            last = out[-1] if out else None
            taken = last is not None and not (last.texture if name == "texture"
                                               else last.material.given)
            if not taken:
                what = "no <model> before it" if last is None else "its model has one already"
                self.warn(doc.src.pos(child), f"<{child.tag}> in <{el.tag}> (ignored: {what})")
                continue
            count, first = self._loose.get(doc.name, (0, doc.src.pos(child)))
            self._loose[doc.name] = (count + 1, first)
            if self.strict:
                self._said_loose_parts(doc)
            self._model_part(doc, last, name, child)
        return out

    def _said_loose_parts(self, doc: XmlDoc) -> None:
        """One warning per file (a file included twice is said once), with the count."""
        count, first = self._loose.pop(doc.name, (0, None))
        if count and doc.name not in self._loose_said:
            self._loose_said.add(doc.name)
            self.warn(first, f"{count} <texture>/<color> element{'s' * (count != 1)} written "
                             "after a self-closed <model/> instead of inside it: each taken as "
                             "that model's")

    def model(self, doc: XmlDoc, el) -> ModelDesc:
        a = self.attrs(doc, el, "model")
        pos = doc.src.pos(el)
        model = ModelDesc(AssetRef(self.required(doc, el, a, "file"), doc.base, pos),
                          name=a.get("name", ""), pos=pos)
        if "color" in a:
            model.material = MaterialDesc(diffuse=self._hex_colour(doc, el, a["color"]),
                                          given=True)
        for name, child in self.first_of_each(doc, el, "model").items():
            self._model_part(doc, model, name, child)
        return model

    def _model_part(self, doc: XmlDoc, model: ModelDesc, name: str, el) -> None:
        """A <texture> or <color> of ``model``."""
        if name == "texture":
            ta = self.attrs(doc, el, "texture")
            self.no_children(doc, el, f"<{el.tag}> has no children")
            model.texture = AssetRef(self.required(doc, el, ta, "file"), doc.base,
                                     doc.src.pos(el))
        else:
            model.material = self._material(doc, el, model.material)

    def _hex_colour(self, doc: XmlDoc, el, text: str) -> tuple:
        digits = text.strip().lstrip("#")
        if not text.strip().startswith("#") or len(digits) != 6 or not all(
                c in "0123456789abcdefABCDEF" for c in digits):
            raise self.attr_error(doc, el, "color", f"must be #rrggbb (hexadecimal), got "
                                                    f"{quote(text)}")
        return tuple(int(digits[i:i + 2], 16) / 255.0 for i in (0, 2, 4))

    def _material(self, doc: XmlDoc, el, start: MaterialDesc | None = None) -> MaterialDesc:
        """A <color>: its children, and r g b on it as the diffuse colour (lowercase, no
        <diffuse>, as some engines write it); a <diffuse> child wins over those."""
        a = self.attrs(doc, el, "color")
        material = MaterialDesc(given=True) if start is None else start
        material.given = True
        if any(k in a for k in RGB):
            rgb = self.vec(doc, el, a, RGB, INF)
            material.diffuse = tuple(o if v == INF else v / 255.0
                                     for o, v in zip(material.diffuse, rgb))
        for name, child in self.first_of_each(doc, el, "color").items():
            a = self.attrs(doc, child, name)
            self.no_children(doc, child, f"<{child.tag}> has no children")
            if name == "shininess":
                material.shininess = self.opt_number(doc, child, a, "value", material.shininess)
                continue
            old = getattr(material, name)
            rgb = self.vec(doc, child, a, RGB, INF)      # inf (never a value): keep the default
            setattr(material, name, tuple(o if v == INF else v / 255.0
                                          for o, v in zip(old, rgb)))
        return material


def _direction(points, period: float):
    """The loop's points for a path run backwards when ``period`` < 0: the same first point,
    then the others in reverse order (the same curve, travelled the other way)."""
    if period > 0:
        return points
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    return np.concatenate([p[:1], p[:0:-1]])
