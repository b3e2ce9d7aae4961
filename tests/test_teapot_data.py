"""The bundled Newell teapot: what generator/data/teapot.py writes, the same surface as the
reference material's teapot.patch, found by name, and a file of one's own still wins."""

from __future__ import annotations

import numpy as np

from engine.io import read_obj
from engine.io.patch_file import read_patch
from generator.cli import main
from generator.data import TEAPOT, find_patch
from generator.data.teapot import patch_text, patches
from generator.registry import default_registry
from tests.test_compat import _nearest


def test_the_shipped_file_is_what_its_script_writes():
    assert TEAPOT.read_text() == patch_text()
    control = read_patch(TEAPOT).control
    assert control.shape == (32, 4, 4, 3)
    assert np.array_equal(control, patches())


def test_it_is_newells_teapot(shared):
    """Tessellated, the same surface (positions and normals) as the reference material's copy."""
    prim = default_registry().get("patch")
    ours = prim(patch_file=str(TEAPOT), tessellation=8)
    theirs = prim(patch_file=str(shared / "seed-tests" / "models" / "teapot.patch"),
                  tessellation=8)
    a, b = (np.unique(m.positions.round(9), axis=0) for m in (ours, theirs))
    assert _nearest(a, b).max() < 1e-8 and _nearest(b, a).max() < 1e-8
    # Orientation: at each of our vertices the reference has a vertex with the same normal.
    key = lambda m: np.hstack([m.positions.round(6), m.normals.round(3)])  # noqa: E731
    assert _nearest(key(ours), key(theirs)).max() < 2e-3


def test_found_by_name_from_any_folder(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in ("teapot", "teapot.patch"):
        assert main(["patch", name, "4", f"{name}.3d"]) == 0, capsys.readouterr().err
        assert read_obj(tmp_path / f"{name}.3d").triangle_count == 32 * 2 * 16
        assert (tmp_path / f"{name}.3d").read_text().startswith(f"# patch {name} 4\n")


def test_a_file_of_ones_own_wins(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    idx = ", ".join(str(i) for i in range(16))
    pts = "\n".join(f"{i % 4}, {i // 4}, 0" for i in range(16))
    (tmp_path / "teapot").write_text(f"1\n{idx}\n16\n{pts}\n")
    assert find_patch("teapot") == "teapot"
    assert main(["patch", "teapot", "2", "flat.3d"]) == 0
    assert read_obj(tmp_path / "flat.3d").triangle_count == 8  # one flat patch, not 32
    assert find_patch("sub/teapot") == "sub/teapot"  # a path with a folder is never replaced


def test_an_unknown_name_says_what_is_bundled(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["patch", "kettle", "4", "k.3d"]) == 2
    err = capsys.readouterr().err
    assert err == ("generator: kettle: cannot read patch file: no such file (bundled patch "
                   "sets, found by name: teapot)\n")
    assert list(tmp_path.iterdir()) == []
