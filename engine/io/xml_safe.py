"""Safe XML loading for scene files, and ``file:line:col`` positions of elements and attributes.

The contract:

* :func:`read_xml_bytes` refuses files over :data:`MAX_XML_BYTES` (256 MiB) before reading them
  (and never reads more than that, so ``/dev/zero`` or a FIFO cannot exhaust memory).
* :func:`parse_xml` parses with lxml configured to resolve no entities, load no DTD and touch no
  network, and refuses ANY document with a DOCTYPE: that covers entity expansion bombs ("billion
  laughs"), external entities (``file:///etc/passwd``) and network DTDs.  A scene never needs one.
  A not-well-formed document is a :class:`FormatError` at lxml's ``line:col``.
* :class:`SourceLines` turns an element into a :class:`SourcePos`.  lxml gives no column, and its
  line is where the start tag *ends* (and only an estimate past line 65535), so the start tags of
  the source are indexed and matched with the elements; failing that, ``<tag`` (any case) is
  looked for on lxml's line and just above.  Attributes are found as ``name=`` inside the start
  tag.  When nothing is found the column is 0 (unknown).

Everything here works on bytes; ``str`` input is encoded as UTF-8 (an ``encoding=`` declaration in
it is dropped, since the text is already decoded).
"""

from __future__ import annotations

import os
import re

import numpy as np

from engine.core.errors import FormatError, SourcePos
from engine.io.inputs import open_input, read_at_most

MAX_XML_BYTES = 256 * 1024 * 1024
_MIB = 1024 * 1024

#: How far above lxml's line a multi-line start tag's ``<tag`` is looked for.
_LOOKBACK_LINES = 64

_DOCTYPE_FORMS = tuple(
    "<!DOCTYPE".encode(codec) for codec in ("utf-8", "utf-16-le", "utf-16-be", "utf-32-le",
                                            "utf-32-be")
)
_BOMS = (b"\xff\xfe", b"\xfe\xff")
_FIRST_START_TAG = re.compile(rb"<[A-Za-z_:\x80-\xff]")
_ENCODING_DECL = re.compile(r"""^(\ufeff?\s*<\?xml[^>]*?)\s+encoding\s*=\s*(["'])[^"']*\2""")
_LXML_SUFFIX = re.compile(r",? line \d+, column \d+$")
_NAME_CHARS = frozenset(b"abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.:")
_IS_NAME_CHAR = np.zeros(256, dtype=bool)
_IS_NAME_CHAR[list(_NAME_CHARS)] = True
#: Tags whose elements all get a position when a scene is read (indexed together).
_BULK_TAGS = ("group", "model", "texture", "light", "camera", "world")


def read_xml_bytes(path: str | os.PathLike, pos: SourcePos | None = None,
                   what: str = "scene file") -> bytes:
    """The bytes of an XML file, refusing more than :data:`MAX_XML_BYTES`.

    ``pos`` is where the error is reported (the including element for an include); by default
    the file itself.
    """
    name = os.fspath(path)
    where = pos or SourcePos(name)
    try:
        handle, size = open_input(name)  # a FIFO or a device is refused, never waited on
        with handle:
            if size > MAX_XML_BYTES:
                raise FormatError(f"{what} '{name}' is too large ({size / _MIB:.0f} MiB; the "
                                  f"limit is {MAX_XML_BYTES // _MIB} MiB)", where)
            data = read_at_most(handle, size, MAX_XML_BYTES + 1)
    except OSError as exc:
        raise FormatError(f"cannot read {what} '{name}': {exc.strerror}", where) from None
    if len(data) > MAX_XML_BYTES:
        raise FormatError(f"{what} '{name}' is too large (the limit is "
                          f"{MAX_XML_BYTES // _MIB} MiB)", where)
    return data


def to_bytes(source: str | bytes | bytearray | memoryview) -> bytes:
    """XML text as bytes (``str`` becomes UTF-8, without its now wrong ``encoding=``)."""
    if isinstance(source, str):
        head = _ENCODING_DECL.sub(r"\1", source[:512], count=1)
        return (head + source[512:]).encode("utf-8", "surrogatepass")
    return bytes(source)


#: An element 257 levels down.  libxml2 refuses those itself, but which libxml2 answers depends
#: on the process: once Mesa's llvmpipe has loaded the system's (through LLVM), lxml's parser
#: accepts them, so the same file was an error before the first GL context and not after.
_TOO_DEEP = "boolean(/*" + "/*" * 256 + ")"


def parse_xml(data: bytes, name: str) -> etree._Element:
    """Parse XML bytes safely and return the root element.

    Raises:
        FormatError: too large, has a DOCTYPE/DTD, or is not well-formed (with file:line:col).
    """
    if len(data) > MAX_XML_BYTES:
        raise FormatError(f"XML document is too large (the limit is {MAX_XML_BYTES // _MIB} MiB)",
                          SourcePos(name))
    _refuse_doctype(data, name)
    # lxml is imported here, not with the module: a scene read from the cache needs none of it.
    # One parser per document: lxml parsers are not thread-safe, and they are cheap to make.
    from lxml import etree

    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False,
                             dtd_validation=False, huge_tree=False, remove_comments=True,
                             remove_pis=True)
    try:
        root = etree.fromstring(data, parser)
    except etree.XMLSyntaxError as exc:
        _refuse_doctype(data, name, whole=True)
        line, column = exc.position if exc.position else (0, 0)
        message = _LXML_SUFFIX.sub("", exc.msg or "not well-formed").strip()
        if "Excessive depth" in message:  # libxml2's own limit; its advice is not the user's
            message = "elements are nested more than 256 deep"
        raise FormatError(f"malformed XML: {message}",
                          SourcePos(name, line or 0, column or 0)) from None
    if root.xpath(_TOO_DEEP):  # libxml2's own limit is not to be relied on: see _TOO_DEEP
        raise FormatError("malformed XML: elements are nested more than 256 deep",
                          SourcePos(name))
    info = root.getroottree().docinfo
    if info.doctype or info.internalDTD is not None or info.externalDTD is not None:
        # The prolog scan missed it (after a comment holding a '<name', or in UTF-16 without a
        # BOM): nothing of it was processed, but it is refused all the same.
        _refuse_doctype(data, name, whole=True)
        raise FormatError("DTDs and entities are not allowed in scene files (found a DOCTYPE)",
                          SourcePos(name, 1))
    return root


def _refuse_doctype(data: bytes, name: str, whole: bool = False) -> None:
    """Refuse a DOCTYPE before parsing, so that nothing of a DTD is ever processed.

    A DOCTYPE can only come before the root element, so only that prolog is scanned (``whole``:
    the whole document, used to explain a parse error); UTF-16/32 forms are looked for when the
    first bytes say so.  What a scan misses, the check after parsing still refuses.
    """
    if whole:
        prolog = data
    else:
        first = _FIRST_START_TAG.search(data)
        prolog = data[:first.start()] if first else data
    forms = _DOCTYPE_FORMS if (data[:4].count(0) or data[:2] in _BOMS) else _DOCTYPE_FORMS[:1]
    for form in forms:
        at = prolog.find(form)
        if at >= 0:
            pos = SourcePos(name)
            if form is _DOCTYPE_FORMS[0]:
                line = data.count(b"\n", 0, at) + 1
                column = at - (data.rfind(b"\n", 0, at) + 1) + 1
                pos = SourcePos(name, line, column)
            raise FormatError("DTDs and entities are not allowed in scene files (found "
                              "<!DOCTYPE>)", pos)


class SourceLines:
    """The bytes of one parsed XML document, to give elements and attributes a ``SourcePos``.

    The start tags of the source are indexed (byte offsets of each ``<name``, in document order,
    skipping comments, CDATA and processing instructions) and the n-th ``<tag`` is matched with
    the n-th ``tag`` element; the tags of scene nodes (:data:`_BULK_TAGS`) are indexed in one
    walk, others when first asked.  This is exact, and needed past line 65535, where libxml2's
    line numbers are estimates (a neighbouring text node's line, often a few lines late).  When
    the counts do not match (a namespaced or UTF-16 document) the ``<tag`` is looked for on
    lxml's line (where the start tag ends) and the lines just above.
    """

    __slots__ = ("name", "root", "_data", "_nl", "_needles", "_exact", "_starts")

    def __init__(self, data: bytes, name: str, root=None):
        self.name = name
        self.root = root
        self._data = data
        self._nl: np.ndarray | None = None
        self._needles: dict[str, bytes] = {}
        self._exact: dict[str, dict] = {}
        self._starts: np.ndarray | None = None

    # ---------------------------------------------------------------- public

    def pos(self, el) -> SourcePos:
        """Where element ``el`` starts: the line and column of its ``<tag``."""
        table = self._exact.get(el.tag)
        hit = table.get(el) if table else None
        if hit is None:
            hit = self._locate(el)
        return SourcePos(self.name, hit[0], hit[1])

    def attr_pos(self, el, attr: str) -> SourcePos:
        """Where attribute ``attr`` (any case) of ``el`` is written; else the element's position."""
        line, col, off = self._locate(el)
        if off >= 0:
            tag = _START_TAG.match(self._data, off)
            stop = tag.end() if tag else len(self._data)
            want = attr.encode("utf-8", "replace").lower()
            for found in _ATTRIBUTE.finditer(self._data, off + 1, stop):
                if found.group(1).lower() == want:
                    return SourcePos(self.name, *self._offset_pos(found.start(1)))
        return SourcePos(self.name, line, col)

    # ---------------------------------------------------------------- lines

    def _newlines(self) -> np.ndarray:
        """Offsets of the line ends as XML counts them: LF, and CR not followed by LF."""
        if self._nl is None:
            arr = np.frombuffer(self._data, dtype=np.uint8)
            nl = np.flatnonzero(arr == 10)
            if b"\r" in self._data:
                cr = np.flatnonzero(arr == 13)
                after = np.append(arr, np.uint8(0))[cr + 1]
                nl = np.union1d(nl, cr[after != 10])
            self._nl = nl
        return self._nl

    def _line_start(self, lineno: int) -> int:
        """Byte offset of line ``lineno``'s start, or -1 past the end."""
        nl = self._newlines()
        if lineno == 1:
            return 0
        if 2 <= lineno <= len(nl) + 1:
            return int(nl[lineno - 2]) + 1
        return -1

    def _line(self, lineno: int) -> tuple[int, bytes]:
        start = self._line_start(lineno)
        if start < 0:
            return -1, b""
        nl = self._newlines()
        stop = int(nl[lineno - 1]) if lineno <= len(nl) else len(self._data)
        return start, self._data[start:stop]

    def _offset_pos(self, off: int) -> tuple[int, int]:
        line = int(np.searchsorted(self._newlines(), off)) + 1
        start = self._line_start(line)
        return line, _column(self._data[start:off])

    # ---------------------------------------------------------------- elements

    def _locate(self, el) -> tuple[int, int, int]:
        """(line, column, byte offset of the ``<``) of ``el``; column 0 and offset -1 when the
        tag is not found."""
        tag = el.tag
        end = el.sourceline or 0
        if not end or not isinstance(tag, str):
            return end, 0, -1
        table = self._exact.get(tag)
        if table is None:
            tags = _BULK_TAGS if tag in _BULK_TAGS else (tag,)
            self._exact.update(self._index_tags(tags))
            table = self._exact[tag]
        hit = table.get(el)
        if hit is not None:
            return hit
        if end >= _BIG_LINE:
            return end, 0, -1       # libxml2's line is only an estimate here
        return self._search(el, tag, end)

    def _search(self, el, tag: str, end: int) -> tuple[int, int, int]:
        """Look for ``<tag`` on lxml's line, then above it (a start tag over several lines)."""
        exact = self._needles.get(tag)
        if exact is None:
            exact = self._needles[tag] = b"<" + tag.encode("utf-8", "replace")
        needle = exact.lower()
        for lineno in range(end, max(0, end - _LOOKBACK_LINES), -1):
            start, text = self._line(lineno)
            lower = text.lower()
            at = _find_tag(lower, needle, 0)
            if at < 0:
                if lineno != end and b"<" in text:
                    break           # another tag starts on this line: ours is not above it
                continue
            if lineno == end and _find_tag(lower, needle, at + 1) >= 0:
                at = _nth_on_line(el, lower, needle, at, end)
            return lineno, _column(text[:at]), start + at
        return end, 0, -1

    def _start_tags(self) -> np.ndarray:
        """Byte offsets of every start tag's '<' (comments, CDATA and PIs skipped)."""
        if self._starts is None:
            data = self._data
            arr = np.frombuffer(data, dtype=np.uint8)
            lt = np.flatnonzero(arr[:-1] == 60)                             # '<'
            after = arr[lt + 1]
            starts = lt[(after != 33) & (after != 47) & (after != 63)]     # not '!', '/', '?'
            if b"<!--" in data or b"<![CDATA[" in data or b"<?" in data:
                spans = np.array([m.span() for m in _SKIPPED.finditer(data)] or [(0, 0)],
                                 dtype=np.int64)
                k = np.searchsorted(spans[:, 0], starts, side="right") - 1
                inside = (k >= 0) & (starts < spans[np.maximum(k, 0), 1])
                starts = starts[~inside]
            self._starts = starts
        return self._starts

    def _index_tags(self, tags: tuple[str, ...]) -> dict[str, dict]:
        """{tag: {element: (line, column, offset)}} for the elements named ``tags``; an empty
        table for a tag whose count in the source differs from the tree's."""
        out: dict[str, dict] = {tag: {} for tag in tags}
        if self.root is None:
            return out
        found: dict[str, list] = {tag: [] for tag in tags}
        for el in self.root.iter(*tags):
            found[el.tag].append(el)
        if not any(found.values()):
            return out
        starts = self._start_tags()
        data = self._data
        arr = np.frombuffer(data + b" " * 64, dtype=np.uint8)
        nl = self._newlines()
        ascii_only = data.isascii()
        for tag, elements in found.items():
            name = np.frombuffer(tag.encode("utf-8", "replace"), dtype=np.uint8)
            if not elements or len(name) > 60:
                continue
            cand = starts[arr[starts + 1] == name[0]]
            chars = arr[cand[:, None] + 1 + np.arange(len(name) + 1)]
            same = (chars[:, :-1] == name).all(axis=1) & ~_IS_NAME_CHAR[chars[:, -1]]
            offsets = cand[same]
            if len(offsets) != len(elements):
                continue
            lines = np.searchsorted(nl, offsets) + 1
            line_starts = np.concatenate(([0], nl + 1))[lines - 1]
            offs = offsets.tolist()
            if ascii_only:
                cols = (offsets - line_starts + 1).tolist()
            else:
                cols = [_column(data[a:b]) for a, b in zip(line_starts.tolist(), offs)]
            out[tag] = dict(zip(elements, zip(lines.tolist(), cols, offs)))
        return out


_BIG_LINE = 65535
_START_TAG = re.compile(rb"""<[^\s/>]+(?:\s+[^\s=/>]+\s*=\s*(?:"[^"]*"|'[^']*'))*\s*/?>""")
_ATTRIBUTE = re.compile(rb"""([^\s=<>/"']+)\s*=\s*(?:"[^"]*"|'[^']*')""")
_SKIPPED = re.compile(rb"<!--.*?-->|<!\[CDATA\[.*?\]\]>|<\?.*?\?>", re.DOTALL)


def _ends_name(text: bytes, after: int) -> bool:
    return after >= len(text) or text[after] not in _NAME_CHARS


def _find_tag(lower: bytes, needle: bytes, start: int) -> int:
    """Index of ``needle`` ('<tag') in ``lower`` not followed by a name character, or -1."""
    while True:
        at = lower.find(needle, start)
        if at < 0 or _ends_name(lower, at + len(needle)):
            return at
        start = at + 1


def _nth_on_line(el, lower: bytes, needle: bytes, first: int, lineno: int) -> int:
    """Several ``<tag`` on one line: pick the one matching el's rank among its siblings."""
    rank = 0
    prev = el.getprevious()
    while prev is not None and prev.sourceline == lineno:
        if prev.tag == el.tag:
            rank += 1
        prev = prev.getprevious()
    at = first
    for _ in range(rank):
        nxt = _find_tag(lower, needle, at + 1)
        if nxt < 0:
            break
        at = nxt
    return at


def _column(prefix: bytes) -> int:
    """1-based character column after ``prefix`` (the bytes of the line before the point)."""
    if prefix.isascii():
        return len(prefix) + 1
    return len(prefix.decode("utf-8", "replace")) + 1
