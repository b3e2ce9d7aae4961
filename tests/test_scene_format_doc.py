"""docs/SCENE_FORMAT.md cannot drift from the loader: every ```xml block of it that is a whole
<world> document is read with ``read_scene`` and loaded with ``load_scene``.

A block must load with no warning (strict mode) unless the HTML comment on the line before its
fence says otherwise (the document's last section describes these markers):

* ``<!-- scene-test: warns N -->`` -- it loads with exactly N warnings;
* ``<!-- scene-test: error LINE:COL: MESSAGE -->`` -- reading it fails with exactly that;
* ``<!-- scene-test: file PATH ... -->`` -- it is also written as PATH (for the includes).

The models and textures a block names are not part of the document: the full load writes a small
placeholder for each (a triangle, a 2x2 PNG) where the loader looks for it first.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from engine.core.errors import FormatError
from engine.io.scene_xml import read_scene

DOC = Path(__file__).resolve().parents[1] / "docs" / "SCENE_FORMAT.md"

_FENCE = re.compile(r"^```xml[ \t]*\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)
_MARKER = re.compile(r"<!--\s*scene-test:\s*(.*?)\s*-->\s*$")
_PROLOG = re.compile(r"\A(?:\s+|<\?.*?\?>|<!--.*?-->)*", re.DOTALL)
_WORLD = re.compile(r"<world[\s/>]", re.IGNORECASE)

_TRIANGLE = ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n"
             "f 1/1/1 2/2/1 3/3/1\n")


class Example:
    """One complete <world> block of the document and what its marker expects."""

    def __init__(self, number: int, line: int, text: str, marker: str):
        self.number, self.line, self.text = number, line, text
        self.warns: int | None = 0
        self.error: str | None = None
        self.file: str | None = None
        if marker.startswith("error "):
            self.error = marker[len("error "):].strip()
            self.warns = None
            return
        words = marker.split()
        while words:
            word = words.pop(0)
            if word == "file":
                self.file = words.pop(0)
            elif word == "warns":
                self.warns = int(words.pop(0))
            else:
                raise AssertionError(f"SCENE_FORMAT.md:{line}: unknown scene-test marker word "
                                     f"{word!r}")

    @property
    def name(self) -> str:
        return self.file or f"example_{self.number}.xml"

    def __repr__(self) -> str:
        return f"SCENE_FORMAT.md:{self.line}"


def _examples() -> list[Example]:
    text = DOC.read_text(encoding="utf-8")
    out = []
    for match in _FENCE.finditer(text):
        body = match.group(1)
        if not _WORLD.match(body, _PROLOG.match(body).end()):
            continue                            # a fragment, not a whole document
        line = text.count("\n", 0, match.start()) + 1
        before = text[:match.start()].rstrip("\n").rsplit("\n", 1)[-1]
        marker = _MARKER.search(before)
        out.append(Example(len(out), line, body, marker.group(1) if marker else ""))
    return out


EXAMPLES = _examples()
LOADABLE = [e for e in EXAMPLES if e.error is None]


def _write_all(folder: Path) -> None:
    """Every example into ``folder`` (the included files under the names their markers give)."""
    for example in EXAMPLES:
        path = folder / example.name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(example.text, encoding="utf-8")


def _assets(desc):
    """Every AssetRef (model files and textures) a SceneDesc names, the player's included."""
    groups = list(desc.groups)
    if desc.camera is not None and desc.camera.player is not None:
        groups.append(desc.camera.player)
    while groups:
        group = groups.pop()
        groups.extend(group.children)
        for model in group.models:
            yield model.file, False
            if model.texture is not None:
                yield model.texture, True


def test_the_document_has_its_examples():
    assert len(LOADABLE) >= 5, EXAMPLES
    assert any(e.error for e in EXAMPLES)
    assert any(e.file for e in EXAMPLES)
    names = [e.name for e in EXAMPLES]
    assert len(names) == len(set(names)), "two examples are written to one file"


@pytest.mark.parametrize("example", LOADABLE, ids=repr)
def test_example_reads(example, tmp_path):
    _write_all(tmp_path)
    path = tmp_path / example.name
    desc = read_scene(path, strict=example.warns == 0)
    assert len(desc.warnings) == example.warns, desc.warnings


@pytest.mark.parametrize("example", [e for e in EXAMPLES if e.error], ids=repr)
def test_error_example_fails_with_the_documented_message(example, tmp_path):
    _write_all(tmp_path)
    path = tmp_path / example.name
    with pytest.raises(FormatError) as caught:
        read_scene(path)
    assert str(caught.value) == f"{path}:{example.error}"


@pytest.mark.parametrize("example", LOADABLE, ids=repr)
def test_example_loads_with_placeholder_assets(example, tmp_path):
    from PIL import Image

    from engine.ecs import load_scene

    _write_all(tmp_path)
    path = tmp_path / example.name
    desc = read_scene(path, strict=example.warns == 0)
    models = 0
    for ref, is_texture in _assets(desc):
        target = (ref.base / ref.path).resolve()
        assert tmp_path in target.parents, f"{ref.pos}: {ref.path} points outside the examples"
        target.parent.mkdir(parents=True, exist_ok=True)
        if is_texture:
            Image.new("RGB", (2, 2), (200, 100, 50)).save(target, format="PNG")
        else:
            target.write_text(_TRIANGLE, encoding="ascii")
            models += 1
    scene = load_scene(path, strict=example.warns == 0)
    assert scene.total_models == models
