"""Writer of a :class:`SceneDesc` as an XML world file that :mod:`engine.io.scene_xml` reads back.

The contract is the round trip: ``read_scene(write_scene(desc))`` equals ``desc`` field for field
(source positions, warnings and the list of files read aside), so generated scenes and edited
scenes have one data model and no second schema.  To make that hold exactly:

* numbers are written with ``repr`` (the shortest text that parses back to the same float64),
  ``80.0`` shortened to ``80``; NaN and infinities are refused, since the reader refuses them;
* colours are stored as 0-255 / 255 and written as the 0-255 number whose division by 255 gives
  the stored float back (searched among its neighbours; every colour the reader can produce has
  one, an arbitrary float may be off by one unit in the last place);
* every step is written, in order, inside one ``<transform>`` (the reader applies several in
  document order, so one is enough); curve points are exactly ``<point x= y= z=/>``, the form the
  reader parses in bulk;
* what the reader fills in by default is written anyway (window, up, projection), except a
  material equal to the defaults (no ``<color>``) or a default component of one;
* included files were merged by the reader, so the output is one flat file.

Asset paths are written as they are when the file goes to the folder they are relative to
(``AssetRef.base``); written elsewhere, relative paths are rewritten relative to the new folder,
so the written scene names the same files.  Strings are escaped (``&``, ``<``, quotes, and tabs and
newlines, which XML would otherwise turn into spaces); characters XML cannot hold are refused.

Every refusal is a :class:`UsageError` naming the element and the value.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import numpy as np

from engine.core.errors import UsageError
from engine.core.steps import (
    CurveTranslate, GrowScale, Rotate, Scale, TimedRotate, TimedScale, Translate,
)
from engine.io.atomic import atomic_output
from engine.io.scene_desc import AssetRef, CameraDesc, GroupDesc, LightDesc, MaterialDesc, SceneDesc

INDENT = "    "
_DEFAULT_MATERIAL = MaterialDesc()
_COLOURS = ("diffuse", "ambient", "specular", "emissive")
#: Characters XML 1.0 cannot contain at all (not even as character references).
_NOT_XML = re.compile("[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")
_ESCAPES = str.maketrans({"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;",
                          "\t": "&#9;", "\n": "&#10;", "\r": "&#13;"})


# ---------------------------------------------------------------------- values as text

def number_text(value, what: str = "number") -> str:
    """The shortest text that reads back as the same float64 (``80`` rather than ``80.0``).

    Raises:
        UsageError: the value is NaN or infinite (the reader accepts neither).
    """
    v = float(value)
    if not math.isfinite(v):
        raise UsageError(f"{what} must be a finite number, got {v!r}")
    text = repr(v)
    return text.removesuffix(".0")


def colour_text(value: float, what: str = "colour") -> str:
    """The 0-255 text ``s`` with ``float(s) / 255 == value`` (the reader's conversion)."""
    v = float(value)
    x = v * 255.0
    number_text(x, what)
    for candidate in (round(x), round(x, 6)):
        if float(candidate) / 255.0 == v:
            return number_text(candidate)
    below = above = x
    for _ in range(8):      # the exact preimage, when one exists, is within a few ulps
        for c in (below, above):
            if c / 255.0 == v:
                return number_text(c)
        below, above = np.nextafter(below, -math.inf), np.nextafter(above, math.inf)
    return number_text(x)


def check_text(text: str, what: str) -> str:
    """``text`` if XML can hold it; raises UsageError naming the first character it cannot."""
    if not isinstance(text, str):
        raise UsageError(f"{what} must be a string, got {type(text).__name__}")
    bad = _NOT_XML.search(text)
    if bad:
        raise UsageError(f"{what} contains U+{ord(bad.group()):04X}, which XML cannot hold")
    return text


def _attr(text: str) -> str:
    return text.translate(_ESCAPES)


def _vec_attrs(values, keys, what: str) -> str:
    return " ".join(f'{k}="{number_text(v, f"{what} {k}")}"' for k, v in zip(keys, values))


# ---------------------------------------------------------------------- the writer

class _Writer:
    """Accumulates lines; ``folder`` is where the file will live (for rebasing asset paths)."""

    def __init__(self, folder: Path | None):
        self.lines: list[str] = []
        self.folder = None if folder is None else os.path.abspath(folder)

    def emit(self, depth: int, text: str) -> None:
        self.lines.append(INDENT * depth + text)

    def asset(self, ref: AssetRef, what: str) -> str:
        path = check_text(ref.path, what)
        if not path.strip():
            raise UsageError(f"{what} is empty")
        if self.folder is None or os.path.isabs(path):
            return path
        base = os.path.abspath(ref.base)
        if base == self.folder:
            return path
        target = os.path.join(base, path)
        try:
            return os.path.relpath(target, self.folder)
        except ValueError:      # another drive (Windows): only an absolute path can name it
            return target

    # ------------------------------------------------------------------ scene parts

    def scene(self, desc: SceneDesc, comment: str | None) -> None:
        if comment:
            text = check_text(comment, "comment")
            while "--" in text:     # XML comments cannot contain "--"
                text = text.replace("--", "- -")
            self.emit(0, f"<!-- {text.rstrip('-')} -->")
        self.emit(0, "<world>")
        width, height = (int(v) for v in desc.window)
        if not (width > 0 and height > 0):
            raise UsageError(f"window must be positive, got {width}x{height}")
        extra = "" if desc.axes else ' axis="false"'
        if desc.start_time:
            extra += f' time="{number_text(desc.start_time, "window time")}"'
        self.emit(1, f'<window width="{width}" height="{height}"{extra}/>')
        if desc.camera is not None:
            self.camera(desc.camera)
        if desc.lights:
            self.emit(1, "<lights>")
            for light in desc.lights:
                self.light(light)
            self.emit(1, "</lights>")
        for group in desc.groups:
            self.group(group, 1)
        self.emit(0, "</world>")

    def camera(self, cam: CameraDesc) -> None:
        xyz = ("x", "y", "z")
        self.emit(1, f'<camera type="{cam.kind}">')
        self.emit(2, f'<position {_vec_attrs(cam.position, xyz, "camera position")}/>')
        self.emit(2, f'<lookAt {_vec_attrs(cam.look_at, xyz, "camera lookAt")}/>')
        self.emit(2, f'<up {_vec_attrs(cam.up, xyz, "camera up")}/>')
        self.emit(2, f'<projection fov="{number_text(cam.fov_deg, "fov")}" '
                     f'near="{number_text(cam.near, "near")}" '
                     f'far="{number_text(cam.far, "far")}"/>')
        if cam.kind == "thirdperson":
            if cam.player is None:
                raise UsageError('a camera of type "thirdperson" needs a player group')
            self.group(cam.player, 2)
        self.emit(1, "</camera>")

    def light(self, light: LightDesc) -> None:
        parts = [f'type="{light.kind}"']
        if light.kind not in ("point", "directional", "spot"):
            raise UsageError(f"light type must be point, directional or spot, got {light.kind!r}")
        if light.kind != "directional":
            parts.append(_vec_attrs(light.position, ("posX", "posY", "posZ"), "light position"))
        if light.kind != "point":
            if not np.any(np.asarray(light.direction, dtype=np.float64)):
                raise UsageError(f"{light.kind} light direction must not be (0, 0, 0)")
            parts.append(_vec_attrs(light.direction, ("dirX", "dirY", "dirZ"), "light direction"))
        if light.kind == "spot":
            parts.append(f'cutoff="{number_text(light.cutoff_deg, "spot cutoff")}"')
        self.emit(2, f"<light {' '.join(parts)}/>")

    def group(self, group: GroupDesc, depth: int) -> None:
        if not (group.steps or group.models or group.children):
            self.emit(depth, "<group/>")
            return
        self.emit(depth, "<group>")
        if group.steps:
            self.emit(depth + 1, "<transform>")
            for step in group.steps:
                self.step(step, depth + 2)
            self.emit(depth + 1, "</transform>")
        if group.models:
            self.emit(depth + 1, "<models>")
            for model in group.models:
                self.model(model, depth + 2)
            self.emit(depth + 1, "</models>")
        for child in group.children:
            self.group(child, depth + 1)
        self.emit(depth, "</group>")

    def step(self, step, depth: int) -> None:
        xyz = ("x", "y", "z")
        if isinstance(step, Translate):
            self.emit(depth, f'<translate {_vec_attrs(step.offset, xyz, "translate")}/>')
        elif isinstance(step, Scale):
            self.emit(depth, f'<scale {_vec_attrs(step.factors, xyz, "scale")}/>')
        elif isinstance(step, (Rotate, TimedRotate)):
            if not np.any(step.axis):
                raise UsageError("rotate axis (x, y, z) must not be (0, 0, 0)")
            axis = _vec_attrs(step.axis, xyz, "rotate axis")
            if isinstance(step, Rotate):
                self.emit(depth, f'<rotate angle="{number_text(step.angle_deg, "angle")}" {axis}/>')
            else:
                spin = ' clockwise="true"' if step.clockwise else ""
                self.emit(depth, f'<rotate time="{self.period(step)}" {axis}{spin}/>')
        elif isinstance(step, (CurveTranslate, TimedScale)):
            tag = "translate" if isinstance(step, CurveTranslate) else "scale"
            if len(step.points) < 4:
                raise UsageError(f"a timed {tag} needs at least 4 points (a closed Catmull-Rom "
                                 f"curve), got {len(step.points)}")
            align = ""
            if isinstance(step, CurveTranslate):
                word = "outward" if step.outward else "true" if step.align else "false"
                align = f' align="{word}"'
            self.emit(depth, f'<{tag} time="{self.period(step)}"{align}>')
            for point in step.points:
                self.emit(depth + 1, f"<point {_vec_attrs(point, xyz, f'{tag} point')}/>")
            self.emit(depth, f"</{tag}>")
        elif isinstance(step, GrowScale):
            self.emit(depth, f'<scale time="{self.period(step)}" '
                             f'{_vec_attrs(step.target, xyz, "scale")}/>')
        else:
            raise UsageError(f"unknown transform step {type(step).__name__}")

    @staticmethod
    def period(step) -> str:
        if not step.period > 0:
            raise UsageError(f"a timed step needs time > 0 seconds, got {step.period!r}")
        return number_text(step.period, "time")

    def model(self, model, depth: int) -> None:
        what = f"model {model.name!r}" if model.name else "model"
        head = f'<model file="{_attr(self.asset(model.file, f"{what} file"))}"'
        if model.name:
            head += f' name="{_attr(check_text(model.name, f"{what} name"))}"'
        inner = []
        if model.texture is not None:
            inner.append(f'<texture file="{_attr(self.asset(model.texture, f"{what} texture"))}"/>')
        if model.material != _DEFAULT_MATERIAL:
            inner.extend(self.material(model.material, what))
        if not inner:
            self.emit(depth, head + "/>")
            return
        self.emit(depth, head + ">")
        for line in inner:
            self.emit(depth + 1, line)
        self.emit(depth, "</model>")

    @staticmethod
    def material(m: MaterialDesc, what: str) -> list[str]:
        lines = ["<color>"]
        for name in _COLOURS:
            value = tuple(getattr(m, name))
            if value != tuple(getattr(_DEFAULT_MATERIAL, name)):
                rgb = " ".join(f'{k}="{colour_text(v, f"{what} {name} {k}")}"'
                               for k, v in zip("RGB", value))
                lines.append(f"{INDENT}<{name} {rgb}/>")
        if m.shininess != _DEFAULT_MATERIAL.shininess:
            lines.append(f'{INDENT}<shininess value="{number_text(m.shininess, "shininess")}"/>')
        lines.append("</color>")
        return lines


def scene_text(desc: SceneDesc, folder: str | os.PathLike | None = None,
               comment: str | None = None) -> str:
    """The XML text of ``desc`` for a file in ``folder`` (default: the folder of ``desc.path``).

    ``comment`` becomes a leading ``<!-- ... -->`` line (the original generator's preamble).

    Raises:
        UsageError: a value the reader would refuse (non-finite number, zero axis, fewer than 4
            curve points, non-positive time, empty file name, a character XML cannot hold).
    """
    writer = _Writer(Path(desc.path).parent if folder is None else Path(folder))
    writer.scene(desc, comment)
    return "\n".join(writer.lines) + "\n"


def write_scene(desc: SceneDesc, path: str | os.PathLike | None = None,
                comment: str | None = None) -> Path:
    """Write ``desc`` to ``path`` (default ``desc.path``) atomically; returns the path written.

    Relative asset paths are rebased when ``path`` is in another folder than they are relative
    to, so the file names the same models and textures.

    Raises:
        UsageError: see :func:`scene_text`; also an unwritable path
            (:func:`engine.io.atomic.atomic_output`).
    """
    target = Path(desc.path if path is None else path)
    data = scene_text(desc, target.parent if str(target.parent) else Path("."), comment)
    with atomic_output(target) as out:
        out.write(data.encode("utf-8"))
    return target
