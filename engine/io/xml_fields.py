"""Typed access to the elements and attributes of one XML document, for the scene reader.

:class:`FieldReader` holds what a read shares (warnings, strict mode) and gives, for an lxml
element: its attributes with lower-case names, its known children, numbers (finite, whitespace
allowed), booleans (``true``/``false``/``1``/``0``, any case) and required attributes.  Unknown
names are warned about once per (element, name); a warning in strict mode is an error.  Every
error is a :class:`FormatError` at the element's or attribute's ``file:line:col`` whose message
names the element or attribute and what was expected.

The subclass supplies the schema as ``ATTRS`` ({element: allowed attribute names}) and
``CHILDREN`` ({element: allowed child names}), all lower-case.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np

from engine.core.errors import FormatError, SourcePos
from engine.io.xml_safe import SourceLines

log = logging.getLogger("engine.io")

_INF = math.inf
_XYZ_LIST = ["x", "y", "z"]
BOOLEAN_WORDS = {"true": True, "1": True, "false": False, "0": False}


class XmlDoc:
    """One XML file being read: its name for messages, its folder, its lines for positions."""

    __slots__ = ("name", "base", "src")

    def __init__(self, name: str, data: bytes, root):
        self.name = name
        self.base = Path(name).parent
        self.src = SourceLines(data, name, root)


def quote(text: str) -> str:
    text = " ".join(text.split()) if len(text) < 200 else text[:40]
    return repr(text[:40] + ("..." if len(text) > 40 else ""))


def written(el, key: str) -> str:
    """An attribute's name as the file writes it (``key`` is lower-case)."""
    for k in el.keys():
        if k.lower() == key:
            return k
    return key


class FieldReader:
    """Generic, schema-driven access to elements; see the module docstring."""

    ATTRS: dict[str, frozenset] = {}
    CHILDREN: dict[str, frozenset] = {}

    def __init__(self, strict: bool):
        self.strict = strict
        self.warnings: list[str] = []
        self._warned: set[tuple] = set()

    # ------------------------------------------------------------------ reporting

    def warn(self, pos: SourcePos, message: str) -> None:
        if self.strict:
            raise FormatError(f"{message} (strict mode)", pos)
        text = f"{pos}: {message}"
        self.warnings.append(text)
        log.warning("%s", text)

    def warn_once(self, key: tuple, pos_fn, message: str) -> None:
        if key in self._warned:
            return
        self._warned.add(key)
        self.warn(pos_fn(), message)

    @staticmethod
    def attr_error(doc: XmlDoc, el, key: str, what: str) -> FormatError:
        return FormatError(f'<{el.tag}> attribute "{written(el, key)}" {what}',
                           doc.src.attr_pos(el, key))

    # ------------------------------------------------------------------ generic access

    def attrs(self, doc: XmlDoc, el, kind: str) -> dict[str, str]:
        """el's attributes with lower-case names; unknown names are warned about once."""
        a = {k.lower(): v for k, v in el.items()}
        allowed = self.ATTRS[kind]
        if a and not a.keys() <= allowed:
            for key in a:
                if key not in allowed:
                    self.warn_once(("attr", kind, key), lambda: doc.src.attr_pos(el, key),
                                   f'unknown attribute "{written(el, key)}" on <{el.tag}> '
                                   "(ignored)")
        return a

    def children(self, doc: XmlDoc, el, kind: str) -> list[tuple[str, object]]:
        """(lower-case name, element) of el's known children; unknown ones are warned about."""
        allowed = self.CHILDREN[kind]
        out = []
        for child in el:
            tag = child.tag
            if not isinstance(tag, str):
                continue
            name = tag.lower()
            if name in allowed:
                out.append((name, child))
            else:
                self.warn_once(("element", kind, name), lambda: doc.src.pos(child),
                               f"unknown element <{tag}> in <{el.tag}> (ignored)")
        return out

    def no_children(self, doc: XmlDoc, el, why: str) -> None:
        for child in el:
            if isinstance(child.tag, str):
                self.warn_once(("child", el.tag.lower(), child.tag.lower()),
                               lambda: doc.src.pos(child),
                               f"<{child.tag}> in <{el.tag}> (ignored: {why})")

    def first_of_each(self, doc: XmlDoc, el, kind: str) -> dict[str, object]:
        """The first child of each known name; later duplicates are warned about."""
        first: dict[str, object] = {}
        for name, child in self.children(doc, el, kind):
            if name in first:
                self.warn(doc.src.pos(child),
                          f"duplicate <{child.tag}> in <{el.tag}> (only the first is used)")
            else:
                first[name] = child
        return first

    def number(self, doc: XmlDoc, el, key: str, text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise self.attr_error(doc, el, key, f"must be a number, got {quote(text)}") from None
        if not -_INF < value < _INF or "_" in text:
            what = "a finite number" if "_" not in text else "a number"
            raise self.attr_error(doc, el, key, f"must be {what}, got {quote(text)}")
        return value

    def opt_number(self, doc: XmlDoc, el, a: dict, key: str, default: float) -> float:
        text = a.get(key)
        return default if text is None else self.number(doc, el, key, text)

    def vec(self, doc: XmlDoc, el, a: dict, keys: tuple, default: float) -> list[float]:
        out = []
        for key in keys:
            text = a.get(key)
            if text is None:
                out.append(default)
                continue
            try:
                value = float(text)
            except ValueError:
                value = _INF
            if not -_INF < value < _INF or "_" in text:
                self.number(doc, el, key, text)     # raises the right message
            out.append(value)
        return out

    def boolean(self, doc: XmlDoc, el, a: dict, key: str, default: bool) -> bool:
        text = a.get(key)
        if text is None:
            return default
        value = BOOLEAN_WORDS.get(text.strip().lower())
        if value is None:
            raise self.attr_error(doc, el, key, f"must be true or false (or 1 or 0), got "
                                                f"{quote(text)}")
        return value

    def required(self, doc: XmlDoc, el, a: dict, key: str) -> str:
        text = a.get(key)
        if text is None:
            raise FormatError(f'<{el.tag}> is missing required attribute "{key}"',
                              doc.src.pos(el))
        if not text.strip():
            raise self.attr_error(doc, el, key, "is empty")
        return text


def plain_points(el) -> np.ndarray | None:
    """The (N, 3) points of a curve whose children are all exactly ``<point x="" y="" z=""/>``
    (generated scenes have tens of thousands), or None: then the general path runs and says what
    is wrong.  Finiteness is checked by the caller."""
    values: list[str] = []
    for point in el:
        if point.tag != "point" or point.keys() != _XYZ_LIST or len(point):
            return None
        values.extend(point.values())
    if "_" in "".join(values):
        return None
    try:
        return np.array(list(map(float, values)), dtype=np.float64).reshape(-1, 3)
    except ValueError:
        return None
