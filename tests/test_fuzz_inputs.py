"""Fuzzing the readers and the command lines with real files and their mutations.

Every input -- a reference scene, model or patch from ../shared, or a synthetic one when that is
absent, mutated by truncation, deleted attributes, swapped or duplicated elements and lines,
garbage bytes, hostile numbers (1e308, 1e400, nan, inf, negative and huge counts) and deep
nesting -- ends in a result or in the project's own error (an ``EngineError`` with a one-line
message): never another exception, never a hang (each example has a hypothesis deadline), never
memory out of proportion to the input (numpy's and Python's allocations are traced).

The runs are derandomized, so CI sees the same examples every time (``FUZZ_EXAMPLES=5000
FUZZ_RANDOM=1`` explores further); tests/test_properties.py and
tests/test_scene_xml.py hold the grammar-level fuzzers this file does not repeat.
"""

from __future__ import annotations

import functools
import logging
import os
import re
import tracemalloc
from datetime import timedelta
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.control import currently_in_test_context
from lxml import etree

from engine.cli import main as engine_main
from engine.core.errors import EngineError
from engine.io import encode_3d, parse_obj, parse_patch
from engine.io.scene_xml import parse_scene
from generator.cli import main as generator_main
from generator.registry import default_registry

from .conftest import SHARED

#: CI runs a fixed set of examples; FUZZ_EXAMPLES=5000 FUZZ_RANDOM=1 explores further.
FUZZ = settings(max_examples=int(os.environ.get("FUZZ_EXAMPLES", "150")),
                derandomize=not os.environ.get("FUZZ_RANDOM"), deadline=timedelta(seconds=5),
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture])
#: Peak traced memory allowed for reading one fuzzed input of at most ~80 KB.
MEMORY_CAP = 64 * 2**20
#: ... and for loading a whole fuzzed scene (models of up to 0.5 MB, their levels of detail).
VALIDATE_MEMORY_CAP = 256 * 2**20

HOSTILE = ["1e308", "-1e308", "1e400", "-1e400", "1e-400", "1e100", "1e-300", "5e-324", "nan",
           "NaN", "-nan", "inf", "-inf", "Infinity", "-1", "0", "-0", "2147483648",
           "-2147483649", "9223372036854775808",
           "99999999999999999999999999", "0x10", "1_000", "1e", ".", "+", "", " ", "3abc",
           "\u0661", "\uff11"]
GARBAGE = st.one_of(st.binary(min_size=1, max_size=12),
                    st.sampled_from([b"\x00", b"\xff\xfe", b"<", b">", b"&", b"]]>", b"<!--",
                                     b"\r", b"/", b"//", b",", b"\xef\xbb\xbf", b"&amp;"]))
_NUMBER = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


# --------------------------------------------------------------------------- checks


def traced(fn, *args, cap: int = MEMORY_CAP):
    """fn(*args), asserting its traced peak memory (numpy and Python objects) stays under cap."""
    tracemalloc.start()
    try:
        return fn(*args)
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert peak < cap, f"a small input took {peak / 2**20:.0f} MiB"


def note(outcome: str) -> None:
    """Count an outcome in hypothesis's statistics (--hypothesis-show-statistics)."""
    if currently_in_test_context():
        event(outcome)


def assert_one_line(exc: BaseException, prefix: str) -> None:
    assert isinstance(exc, EngineError), f"{type(exc).__name__}: {exc}"
    note("an EngineError")
    text = str(exc)
    assert "\n" not in text and "\r" not in text and text.startswith(prefix), text


# --------------------------------------------------------------------------- mutations


@st.composite
def byte_mutations(draw, data: bytes) -> bytes:
    """1 to 4 of: truncation, deleted span, garbage bytes, a hostile number in place of one,
    a deleted/duplicated/swapped line."""
    out = bytearray(data)
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["truncate", "delete", "garbage", "number", "dup", "drop",
                                   "swap"]))
        at = draw(st.integers(0, len(out)))
        if op == "truncate":
            del out[at:]
        elif op == "delete":
            del out[at:at + draw(st.integers(1, 64))]
        elif op == "garbage":
            out[at:at] = draw(GARBAGE)
        elif op == "number":
            spans = [m.span() for m in _NUMBER.finditer(out, max(0, at - 2048), at + 2048)]
            if spans:
                a, b = draw(st.sampled_from(spans))
                out[a:b] = draw(st.sampled_from(HOSTILE)).encode()
        else:
            rows = bytes(out).split(b"\n")
            i, j = (draw(st.integers(0, len(rows) - 1)) for _ in range(2))
            if op == "dup":
                rows.insert(j, rows[i])
            elif op == "drop":
                del rows[i]
            else:
                rows[i], rows[j] = rows[j], rows[i]
            out = bytearray(b"\n".join(rows))
    return bytes(out)


_WRAPPERS = ["group", "transform", "models", "Group", "world", "color", "xmls", "camera", "foo"]


@st.composite
def xml_mutations(draw, data: bytes) -> bytes:
    """Tree edits of a scene (deleted or hostile attributes, removed, swapped, duplicated,
    renamed and deeply wrapped elements), then sometimes byte-level damage."""
    try:
        root = etree.fromstring(data, etree.XMLParser(remove_comments=True))
    except etree.XMLSyntaxError:
        return draw(byte_mutations(data))
    for _ in range(draw(st.integers(1, 5))):
        elements = list(root.iter())
        el = draw(st.sampled_from(elements))
        parent = el.getparent()
        op = draw(st.sampled_from(["del_attr", "attr", "remove", "swap", "dup", "rename", "wrap",
                                   "new_attr"]))
        keys = list(el.keys())
        if op == "del_attr" and keys:
            del el.attrib[draw(st.sampled_from(keys))]
        elif op == "attr" and keys:
            el.set(draw(st.sampled_from(keys)), draw(st.sampled_from(HOSTILE)))
        elif op == "new_attr":
            el.set(draw(st.sampled_from(["file", "time", "align", "type", "angle", "x", "width",
                                         "cutoff", "value", "fov", "near"])),
                   draw(st.sampled_from(HOSTILE + ["true", "../../../etc/passwd", "/dev/zero",
                                                   "scene.xml", "1"])))
        elif op == "remove" and parent is not None:
            parent.remove(el)
        elif op == "swap" and parent is not None and len(parent) > 1:
            other = draw(st.sampled_from(list(parent)))
            i, j = parent.index(el), parent.index(other)
            if i != j:
                parent[i], parent[j] = other.__copy__(), el.__copy__()
        elif op == "dup" and parent is not None:
            parent.insert(parent.index(el), el.__copy__())
        elif op == "rename":
            el.tag = draw(st.sampled_from(_WRAPPERS + ["point", "model", "light", "xml",
                                                       "translate", "rotate", "scale"]))
        elif op == "wrap" and parent is not None:
            depth = draw(st.sampled_from([1, 2, 50, 99, 100, 101, 254, 300]))
            tag = draw(st.sampled_from(_WRAPPERS))
            outer = inner = etree.Element(tag)
            for _ in range(depth - 1):
                inner = etree.SubElement(inner, tag)
            parent.replace(el, outer)
            inner.append(el)
    out = etree.tostring(root)
    if draw(st.integers(0, 3)) == 0:
        out = draw(byte_mutations(out))
    return out


# --------------------------------------------------------------------------- seeds

SYNTHETIC_SCENE = b"""<world><window width="64" height="48"/>
<camera type="free"><position x="1" y="2" z="3"/><lookAt x="0" y="0" z="0"/><up y="1"/>
<projection fov="50" near="1" far="50"/></camera>
<lights><light type="spot" posX="0" posY="3" posZ="0" dirX="0" dirY="-1" dirZ="0" cutoff="30"/>
<light type="point" posX="1" posY="1" posZ="1"/></lights>
<group><transform><translate time="4" align="true"><point x="1" y="0" z="0"/>
<point x="0" y="0" z="1"/><point x="-1" y="0" z="0"/><point x="0" y="0" z="-1"/></translate>
<rotate angle="30" x="0" y="1" z="0"/><scale x="2" y="2" z="2"/></transform>
<models><model file="ball.3d" name="M"><texture file="t.png"/><color><diffuse R="10" G="20" B="30"/>
<specular R="1" G="2" B="3"/><shininess value="3"/></color></model></models>
<group file="part.xml"/>
<group><transform><rotate time="3" x="1" y="0" z="0" clockwise="1"/>
<scale time="2"><point x="1" y="1" z="1"/><point x="2" y="2" z="2"/><point x="1" y="1" z="1"/>
<point x="0.5" y="0.5" z="0.5"/></scale></transform>
<models><model file="ball.3d"/></models></group></group>
<xmls><xml file="part.xml"/></xmls></world>
"""
SYNTHETIC_PART = b"""<world><lights><light type="directional" dirX="1" dirY="1" dirZ="1"/></lights>
<group><transform><translate x="3"/></transform><models><model file="ball.3d"/></models></group>
</world>
"""
SYNTHETIC_PATCH = (b"2\n0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15\n"
                   b"3, 16, 17, 18, 7, 19, 20, 21, 11, 22, 23, 24, 15, 25, 26, 27\n28\n"
                   + b"".join(b"%g, %g, %g\n" % (i % 4, i // 4, (i * 7) % 5 / 4) for i in range(28)))


@functools.cache
def synthetic_obj() -> bytes:
    mesh = default_registry().get("torus")(major_radius=1, minor_radius=0.25, slices=8, sides=6)
    return encode_3d(mesh, "torus 1 0.25 8 6")


def make_synthetic_scene(folder: Path) -> Path:
    from PIL import Image

    (folder / "ball.3d").write_bytes(synthetic_obj())
    (folder / "part.xml").write_bytes(SYNTHETIC_PART)
    Image.new("RGB", (4, 4), (200, 10, 10)).save(folder / "t.png")
    path = folder / "scene.xml"
    path.write_bytes(SYNTHETIC_SCENE)
    return path


def _shared_files(pattern: str) -> list[Path]:
    return sorted(p for tree in ("seed-tests", "seed-project")
                  for p in (SHARED / tree).glob(pattern))


@functools.cache
def scene_seeds() -> tuple[tuple[Path, bytes], ...]:
    """(path, bytes) of every reference scene; the 7 MB solar system cut to its first groups."""
    seeds = []
    for path in _shared_files("**/*.xml"):
        data = path.read_bytes()
        if len(data) > 65536:
            head = data[:65536]
            data = head[:head.rfind(b"\n        </group>")] + \
                b"\n        </group>\n    </group>\n</world>\n"
        seeds.append((path, data))
    return tuple(seeds)


def obj_head(data: bytes, budget: int = 12_000) -> bytes:
    """A model's first statements (about ``budget`` bytes of them) and the first faces that
    refer only to those, so that a large real model is a small seed that still has faces."""
    head, faces, counts = [], [], {b"v": 0, b"vt": 0, b"vn": 0}
    size = face_size = 0
    for line in data.split(b"\n"):
        word = line.split(None, 1)[0] if line.strip() else b""
        if word == b"f":
            try:
                refs = [[int(x) if x else 0 for x in corner.split(b"/")]
                        for corner in line.split()[1:]]
            except ValueError:
                continue
            limits = (counts[b"v"], counts[b"vt"], counts[b"vn"])
            if all(abs(r) <= lim for ref in refs for r, lim in zip(ref, limits)):
                faces.append(line)
                face_size += len(line)
                if face_size > budget // 3:
                    break
        elif size < budget:
            head.append(line)
            size += len(line) + 1
            if word in counts:
                counts[word] += 1
    return b"\n".join(head + faces) + b"\n"


@functools.cache
def model_seeds() -> tuple[tuple[str, bytes], ...]:
    return tuple((p.name, obj_head(p.read_bytes()))
                 for ext in ("3d", "obj") for p in _shared_files(f"**/*.{ext}"))


@functools.cache
def patch_seeds() -> tuple[tuple[str, bytes], ...]:
    return tuple((p.name, p.read_bytes()) for p in _shared_files("**/*.patch"))


# --------------------------------------------------------------------------- scenes


def check_scene_parse(data: bytes, path: Path) -> None:
    try:
        desc = traced(parse_scene, data, path)
    except Exception as exc:  # noqa: BLE001 - what is asserted is that it is an EngineError
        assert_one_line(exc, str(path))
        return
    for light in desc.lights:
        for v in (light.position, light.direction):
            assert v is None or np.isfinite(v).all()


@FUZZ
@given(st.data())
def test_fuzzed_reference_scenes_parse_or_raise_engine_error(shared, data):
    path, seed = data.draw(st.sampled_from(scene_seeds()), label="seed")
    mutated = data.draw(xml_mutations(seed) | byte_mutations(seed), label="mutated")
    check_scene_parse(mutated, path)           # includes and assets resolve beside the seed


@FUZZ
@given(st.data())
def test_fuzzed_synthetic_scenes_parse_or_raise_engine_error(tmp_path, data):
    path = tmp_path / "scene.xml"
    if not path.exists():
        make_synthetic_scene(tmp_path)
    mutated = data.draw(xml_mutations(SYNTHETIC_SCENE) | byte_mutations(SYNTHETIC_SCENE))
    check_scene_parse(mutated, path)


def _drop_cli_log_handlers() -> None:
    root = logging.getLogger()
    for handler in [h for h in root.handlers if getattr(h, "_engine_cli", False)]:
        root.removeHandler(handler)


def validate(capsys, scene: Path, *assets: Path) -> tuple[int, str]:
    argv = ["validate", str(scene)] + [f"--assets={a}" for a in assets]
    _drop_cli_log_handlers()         # `engine` keeps its first handler, on an older capsys stream
    try:
        code = traced(engine_main, argv, cap=VALIDATE_MEMORY_CAP)
    finally:
        _drop_cli_log_handlers()
    out, err = capsys.readouterr()
    assert code in (0, 2), (code, err)
    note(f"engine validate: exit {code}")
    assert "Traceback" not in err
    errors = [line for line in err.splitlines() if line.startswith("engine: ")]
    assert len(errors) == (code == 2), err
    if code == 0:
        assert out.startswith(f"{scene}: valid (")
    return code, err


#: Reference scenes that load in well under a second (the bunny's 2.4 MB model does not).
_QUICK = ("test_files_phase", "animated", "Texture", "plane", "cone", "gear", "teapot", "torus",
          "thirdPerson", "transformOrder", "iceCream", "sphere")


@FUZZ
@given(st.data())
def test_engine_validate_on_fuzzed_reference_scenes(shared, tmp_path, capsys, data):
    """The whole load (models, textures, build) through the command line, in-process."""
    seeds = [s for s in scene_seeds() if any(q in str(s[0]) for q in _QUICK)]
    path, seed = data.draw(st.sampled_from(seeds), label="seed")
    target = tmp_path / "fuzzed.xml"
    target.write_bytes(data.draw(xml_mutations(seed), label="mutated"))
    validate(capsys, target, path.parent)


@FUZZ
@given(st.data())
def test_engine_validate_on_fuzzed_synthetic_scenes(tmp_path, capsys, data):
    if not (tmp_path / "scene.xml").exists():
        make_synthetic_scene(tmp_path)
    target = tmp_path / "fuzzed.xml"
    target.write_bytes(data.draw(xml_mutations(SYNTHETIC_SCENE), label="mutated"))
    validate(capsys, target)


def test_unmutated_seeds_are_valid(tmp_path, capsys):
    assert validate(capsys, make_synthetic_scene(tmp_path))[0] == 0
    check_scene_parse(SYNTHETIC_SCENE, tmp_path / "scene.xml")
    parse_obj(synthetic_obj().decode(), "t.3d")
    assert parse_patch(SYNTHETIC_PATCH.decode()).count == 2


def test_reference_seeds_are_found_and_mostly_valid(shared):
    assert len(scene_seeds()) >= 40 and len(model_seeds()) >= 15 and len(patch_seeds()) >= 2
    meshes = [parse_obj(data.decode("utf-8", "replace"), name) for name, data in model_seeds()]
    assert sum(m.triangle_count > 0 for m in meshes) >= 15   # one reference model is empty
    solar = next(d for p, d in scene_seeds() if p.parent.name == "solar-system")
    assert len(parse_scene(solar, "s.xml").groups[0].children) >= 5


@pytest.mark.parametrize("depth", [100, 101, 255, 256, 10_000, 100_000])
@pytest.mark.parametrize("tag", ["group", "models", "transform"])
def test_deep_nesting_is_a_clear_error_never_a_recursion_error(tag, depth):
    inner = "<models><model file='m.3d'/></models>" if tag == "group" else ""
    text = f"<world>{f'<{tag}>' * depth}{inner}{f'</{tag}>' * depth}</world>"
    try:
        desc = parse_scene(text, "deep.xml")
    except Exception as exc:  # noqa: BLE001
        assert_one_line(exc, "deep.xml:")
        assert "nested more than" in str(exc) or "depth" in str(exc)
        assert depth > 100 if tag == "group" else depth >= 256
        return
    assert depth <= 100 if tag == "group" else depth < 256
    assert desc.groups or tag != "group"


def test_a_long_chain_of_includes_is_a_clear_error_never_a_recursion_error(tmp_path, capsys):
    """Found by this file: <xmls> at the top of each file does not nest groups, so a chain of
    600 files each including the next recursed until Python's recursion limit."""
    for kind in ("xmls", "group"):
        for i in range(600):
            include = (f'<xmls><xml file="{kind}{i + 1}.xml"/></xmls>' if kind == "xmls"
                       else f'<group file="{kind}{i + 1}.xml"/>')
            (tmp_path / f"{kind}{i}.xml").write_text(
                f"<world>{include}</world>" if i < 599 else "<world><group/></world>")
        code, err = validate(capsys, tmp_path / f"{kind}0.xml")
        assert code == 2 and "nested more than 100 deep" in err, err


# --------------------------------------------------------------------------- models


def check_obj(data: bytes, name: str) -> None:
    try:
        mesh = traced(parse_obj, data.decode("utf-8", "replace"), name)
    except Exception as exc:  # noqa: BLE001
        assert_one_line(exc, f"{name}:")
        return
    assert np.isfinite(mesh.positions).all()
    assert mesh.indices.size == 0 or 0 <= mesh.indices.min() <= mesh.indices.max() < \
        len(mesh.positions)
    for extra in (mesh.normals, mesh.texcoords):
        assert extra is None or (np.isfinite(extra).all() and len(extra) == len(mesh.positions))


@FUZZ
@given(st.data())
def test_fuzzed_reference_models_parse_or_raise_engine_error(shared, data):
    name, seed = data.draw(st.sampled_from(model_seeds()), label="seed")
    check_obj(data.draw(byte_mutations(seed), label="mutated"), name)


@FUZZ
@given(st.data())
def test_fuzzed_synthetic_models_parse_or_raise_engine_error(data):
    check_obj(data.draw(byte_mutations(synthetic_obj()), label="mutated"), "torus.3d")


@pytest.mark.parametrize("line", ["f 1 2 99999999999999999999", "f 1 2 -9223372036854775809",
                                  "f 1/99999999999999999999/1 2 3", "v 1e400 0 0",
                                  "vt 1e308 1e308", "vn 1e308 1e308 1e308", "f 1 2 3" + " 1" * 5000,
                                  "v " + "9" * 5000 + " 0 0", "f " + "/" * 5000])
def test_hostile_model_lines(line):
    check_obj(f"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n{line}\nf 1 2 3\n".encode(), "h.obj")


def check_patch(data: bytes, name: str) -> None:
    try:
        patches = traced(parse_patch, data.decode("utf-8", "replace"), name)
    except Exception as exc:  # noqa: BLE001
        assert_one_line(exc, name)
        return
    assert patches.control.shape[1:] == (4, 4, 3) and np.isfinite(patches.control).all()


@FUZZ
@given(st.data())
def test_fuzzed_reference_patches_parse_or_raise_engine_error(shared, data):
    name, seed = data.draw(st.sampled_from(patch_seeds()), label="seed")
    check_patch(data.draw(byte_mutations(seed), label="mutated"), name)


@FUZZ
@given(st.data())
def test_fuzzed_synthetic_patches_parse_or_raise_engine_error(data):
    check_patch(data.draw(byte_mutations(SYNTHETIC_PATCH), label="mutated"), "s.patch")


@pytest.mark.parametrize("count", ["-1", "1000001", "99999999999999999999", "1e3", "2.0", "0x2"])
def test_hostile_patch_counts(count):
    check_patch(SYNTHETIC_PATCH.replace(b"2\n", count.encode() + b"\n", 1), "c.patch")
    check_patch(SYNTHETIC_PATCH.replace(b"\n28\n", b"\n" + count.encode() + b"\n"), "c.patch")


@pytest.mark.parametrize("index", ["9223372036854775808", "-9223372036854775809", "28", "-1"])
def test_hostile_patch_indices(index):
    """Found by this file: an index beyond int64 raised OverflowError."""
    with pytest.raises(EngineError, match=f"patch 0 refers to control point {index} but only"):
        parse_patch(SYNTHETIC_PATCH.decode().replace("\n0, 1,", f"\n{index}, 1,", 1), "i.patch")


# --------------------------------------------------------------------------- generator CLI

_SMALL_NUMBERS = ["1", "2", "3", "4", "0.5", "2.5", "8"]
_WORDS = st.one_of(st.sampled_from(_SMALL_NUMBERS), st.sampled_from(HOSTILE),
                   st.sampled_from(["multi-textured", "--force", "--digits", "--digits=3",
                                    "--digits=99", "-h", "--help", "--", "-1e5", "list"]),
                   st.text(alphabet=st.characters(blacklist_categories=("Cs", "Cc")),
                           max_size=8))
_VALUES = {  # small valid values (so models get written, quickly)
    "float": st.sampled_from(["0.5", "1", "2", "3", "0.25"]),
    "int": st.sampled_from(["1", "2", "3", "4", "8", "12"]),
}


@st.composite
def generator_words(draw, prim, patch: str) -> list[str]:
    """A primitive's arguments: well formed from its declaration (then perhaps damaged), or
    random words."""
    if prim is None or draw(st.integers(0, 3)) == 0:
        return draw(st.lists(_WORDS, max_size=8))
    words = []
    for param in prim.params:
        if param.kind == "path":
            words.append(patch)
        elif param.kind == "flag":
            words.extend([param.name] if draw(st.booleans()) else [])
        elif draw(st.integers(0, 7)) == 0:
            words.append(draw(st.sampled_from(HOSTILE)))
        else:
            words.append(draw(_VALUES[param.kind]))
    if draw(st.integers(0, 3)) == 0:
        at = draw(st.integers(0, len(words)))
        op = draw(st.sampled_from(["drop", "insert", "dup"]))
        if op == "insert" or not words:
            words.insert(at, draw(_WORDS))
        elif op == "drop":
            del words[min(at, len(words) - 1)]
        else:
            words.insert(at, words[min(at, len(words) - 1)])
    return words


@FUZZ
@given(st.data())
def test_generator_command_lines_end_in_a_model_or_one_error_line(tmp_path, capsys, monkeypatch,
                                                                  data):
    registry = default_registry()
    names = sorted(p.name for p in registry) + ["shpere", "", "-x", "--version"]
    name = data.draw(st.sampled_from(names), label="primitive")
    prim = registry.get(name) if name in {p.name for p in registry} else None
    patch = tmp_path / "t.patch"
    if name == "patch":
        patch.write_bytes(data.draw(st.just(SYNTHETIC_PATCH) | byte_mutations(SYNTHETIC_PATCH),
                                    label="patch file"))
    words = data.draw(generator_words(prim, str(patch)), label="words")
    words = [w for w in words if w != "--force"]  # a forced huge model is a long wait, by choice
    folder = tmp_path / "out"
    folder.mkdir(exist_ok=True)
    monkeypatch.chdir(folder)              # where a last word taken as the output lands
    with_output = data.draw(st.integers(0, 4), label="output") > 0
    argv = [name, *words, "model.3d"] if with_output else [name, *words]
    code = generator_main(argv)
    stdout, err = capsys.readouterr()
    written = sorted(folder.iterdir())
    models = [p.read_text() for p in written if p.is_file()]
    for path in written:
        path.unlink()
    assert code in (0, 2), (code, err)
    note(f"generator: exit {code}" + (", model written" if written else ""))
    assert "Traceback" not in err
    errors = [line for line in err.splitlines() if not line.startswith("warning: ")]
    if code == 2:
        assert len(errors) == 1 and errors[0].startswith("generator: "), err
        assert written == [], "an error left a file behind"
        return
    assert errors == [], err
    assert len(written) <= 1 and not any(p.name.startswith(".") for p in written), written
    if written:
        assert stdout.startswith(f"wrote {argv[-1]}")
        assert parse_obj(models[0], "model.3d").triangle_count > 0


@pytest.mark.parametrize("argv", [
    ["box", "1e308", "2"], ["plane", "1e308", "2"], ["cone", "1", "1e308", "4", "4"],
    ["mobiusStrip", "1e308", "1", "1", "8", "4"], ["kleinBottle", "1e200", "8", "8"],
    ["cone", "1", "5e-324", "4", "4"], ["sphere", "1e-300", "4", "4"],
])
def test_sizes_whose_squares_overflow_or_underflow_are_refused(tmp_path, capsys, argv):
    """Found by this file: these raised ValueError (non-finite positions or normals) or
    OverflowError from inside the primitives."""
    code = generator_main([*argv, str(tmp_path / "o.3d")])
    err = capsys.readouterr().err
    assert code == 2 and "is out of the supported range 1e-100 to 1e+100 in magnitude" in err
    assert list(tmp_path.iterdir()) == []
    assert generator_main([argv[0], *(a.replace("308", "100").replace("200", "100")
                                     .replace("5e-324", "1e-100").replace("-300", "-100")
                                     for a in argv[1:]), str(tmp_path / "o.3d")]) == 0
    assert np.isfinite(parse_obj((tmp_path / "o.3d").read_text()).positions).all()


def test_the_depth_limit_holds_after_a_gl_context_too(gl):
    """Mesa's llvmpipe loads the system's libxml2, after which lxml's own depth limit no longer
    answers: the reader's limit must not depend on whether a GL context came first."""
    import subprocess
    import sys

    code = ("import moderngl; moderngl.create_standalone_context(backend='egl')\n"
            "from engine.io.scene_xml import parse_scene\n"
            "from engine.core.errors import FormatError\n"
            "text = '<world>' + '<models>' * 256 + '</models>' * 256 + '</world>'\n"
            "try:\n    parse_scene(text, 'deep.xml')\nexcept FormatError as exc:\n"
            "    print(exc)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert "nested more than 256 deep" in done.stdout
