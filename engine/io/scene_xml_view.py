"""Reading the view of a scene: ``<window>``, ``<camera>`` (with ``<projection>`` and the
third-person player) and ``<light>``.  A mixin of the scene reader (engine.io.scene_xml), whose
``group`` reads the player's group."""

from __future__ import annotations

from engine.core.errors import FormatError
from engine.io.scene_desc import (
    DEFAULT_FAR, DEFAULT_FOV, DEFAULT_NEAR, DEFAULT_SPOT_CUTOFF, DEFAULT_WINDOW, CameraDesc,
    LightDesc,
)
from engine.io.scene_schema import (
    CAMERA_KINDS, DIR, LIGHT_KINDS, MAX_WINDOW_SIDE, POS, XYZ, as_array,
)
from engine.io.xml_fields import FieldReader, XmlDoc, quote


class ViewReader(FieldReader):
    """Window, camera and lights (the reader's ``group`` method reads the player)."""

    def window(self, doc: XmlDoc, el) -> tuple[tuple[int, int], bool, float]:
        """(size, axes shown, start time): ``axis="false"`` hides the axes (other engines'
        scenes write it; the original always drew them), ``time="T"`` opens the scene at T s."""
        a = self.attrs(doc, el, "window")
        self.no_children(doc, el, "<window> has no children")
        size = (self._side(doc, el, a, "width", DEFAULT_WINDOW[0]),
                self._side(doc, el, a, "height", DEFAULT_WINDOW[1]))
        return (size, self.boolean(doc, el, a, "axis", True),
                self.opt_number(doc, el, a, "time", 0.0))

    def _side(self, doc: XmlDoc, el, a: dict, key: str, default: int) -> int:
        text = a.get(key)
        if text is None:
            self.warn(doc.src.pos(el), f'<{el.tag}> has no "{key}": using {default}')
            return default
        try:
            value = float(text)
        except ValueError:
            value = 0.0
        if not 0 < value <= MAX_WINDOW_SIDE or not value.is_integer() or "_" in text:
            raise self.attr_error(doc, el, key, f"must be a positive integer (at most "
                                                f"{MAX_WINDOW_SIDE}), got {quote(text)}")
        return int(value)

    def camera(self, doc: XmlDoc, el) -> CameraDesc:
        a = self.attrs(doc, el, "camera")
        kind = "orbital"
        if "type" in a:
            kind = CAMERA_KINDS.get(a["type"].strip().lower())
            if kind is None:
                raise self.attr_error(doc, el, "type", "must be orbital, free or thirdperson, got "
                                      + quote(a["type"]))
        parts: dict[str, object] = {}
        players = []
        for name, child in self.children(doc, el, "camera"):
            if name == "group":
                players.append(child)
            elif name in parts:
                self.warn(doc.src.pos(child),
                          f"duplicate <{child.tag}> in <{el.tag}> (only the first is used)")
            else:
                parts[name] = child
        cam = CameraDesc(position=self._point(doc, el, parts, "position"),
                         look_at=self._point(doc, el, parts, "lookat"), kind=kind,
                         pos=doc.src.pos(el))
        if "up" in parts:
            up_el = parts["up"]
            up = self.vec(doc, up_el, self.attrs(doc, up_el, "up"), XYZ, 0.0)
            self.no_children(doc, up_el, f"<{up_el.tag}> has no children")
            if up == [0.0, 0.0, 0.0]:
                raise FormatError(f"<{up_el.tag}> must not be (0, 0, 0)", doc.src.pos(up_el))
            cam.up = as_array(up)
        if "projection" in parts:
            self._projection(doc, parts["projection"], cam)
        if kind == "thirdperson":
            if not players:
                raise FormatError(f'<{el.tag} type="{a["type"]}"> is missing required element '
                                  "<group> (the player)", doc.src.pos(el))
            for extra in players[1:]:
                self.warn(doc.src.pos(extra), f"duplicate <{extra.tag}> in <{el.tag}> (only the "
                                              "first is the player)")
            cam.player = self.group(doc, players[0], 1)
        elif players:
            self.warn(doc.src.pos(players[0]), f'<{players[0].tag}> in <{el.tag} type="{kind}"> '
                                               '(ignored: only type="thirdperson" has a player)')
        return cam

    def _point(self, doc: XmlDoc, cam_el, parts: dict, name: str):
        el = parts.get(name)
        if el is None:
            shown = "lookAt" if name == "lookat" else name
            raise FormatError(f"<{cam_el.tag}> is missing required element <{shown}>",
                              doc.src.pos(cam_el))
        self.no_children(doc, el, f"<{el.tag}> has no children")
        return as_array(self.vec(doc, el, self.attrs(doc, el, name), XYZ, 0.0))

    def _projection(self, doc: XmlDoc, el, cam: CameraDesc) -> None:
        a = self.attrs(doc, el, "projection")
        self.no_children(doc, el, f"<{el.tag}> has no children")
        fov = self.opt_number(doc, el, a, "fov", DEFAULT_FOV)
        near = self.opt_number(doc, el, a, "near", DEFAULT_NEAR)
        far = self.opt_number(doc, el, a, "far", DEFAULT_FAR)
        if not 0 < fov < 180:
            raise self.attr_error(doc, el, "fov", f"must be between 0 and 180 degrees "
                                                  f"(exclusive), got {fov:g}")
        if near <= 0:
            raise self.attr_error(doc, el, "near", f"must be > 0, got {near:g}")
        if far <= near:
            key = "far" if "far" in a else "near"
            raise self.attr_error(doc, el, key, f"must give far > near, got near={near:g} "
                                                f"far={far:g}")
        cam.fov_deg, cam.near, cam.far = fov, near, far

    def light(self, doc: XmlDoc, el) -> LightDesc:
        a = self.attrs(doc, el, "light")
        self.no_children(doc, el, "<light> has no children")
        kind = "directional"
        if "type" in a:
            kind = LIGHT_KINDS.get(a["type"].strip().lower())
            if kind is None:
                raise self.attr_error(doc, el, "type", "must be point, directional, spot or "
                                      f"spotlight, got {quote(a['type'])}")
        light = LightDesc(kind, pos=doc.src.pos(el))
        if kind == "directional":  # no direction written: lit from straight above
            light.direction = as_array([0.0, 1.0, 0.0])
        if kind != "directional":
            light.position = as_array(self.vec(doc, el, a, POS, 0.0))
        if kind != "point" and any(k in a for k in DIR):
            direction = self.vec(doc, el, a, DIR, 0.0)
            if direction == [0.0, 0.0, 0.0]:
                raise FormatError(f"<{el.tag}> direction (dirX, dirY, dirZ) must not be "
                                  "(0, 0, 0)", doc.src.pos(el))
            light.direction = as_array(direction)
        if kind == "spot":
            cutoff = self.opt_number(doc, el, a, "cutoff", DEFAULT_SPOT_CUTOFF)
            if not 0 < cutoff <= 180:
                raise self.attr_error(doc, el, "cutoff", f"must be in (0, 180] degrees, got "
                                                         f"{cutoff:g}")
            light.cutoff_deg = cutoff
        return light

    # ------------------------------------------------------------------ groups
