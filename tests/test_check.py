"""``engine check SCENES --golden DIR``: golden-image checks for CI.

Verdicts and measures against images whose difference is known, the exit codes, a broken scene
as one line among the others, names that keep same-named scenes apart, the JSON report and the
HTML page, and the same verdicts with one worker, two, or a cluster.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from engine.cli import main
from engine.render.golden import golden_names

LIT = ("<world><window width='40' height='30'/><camera><position x='{x}' y='2' z='4'/>"
       "<lookAt x='0' y='0' z='0'/></camera><lights><light type='point' posX='3' posY='4' "
       "posZ='5'/></lights><group><transform><rotate time='4' x='0' y='1' z='0'/></transform>"
       "<models><model file='{model}'/></models></group></world>")
WIRE = ("<world><window width='40' height='30'/><camera><position x='0' y='1' z='3'/>"
        "<lookAt x='0' y='0' z='0'/></camera><group><models><model file='{model}'/></models>"
        "</group></world>")


@pytest.fixture
def box(examples) -> Path:
    return examples / "models" / "box_1_1.3d"


@pytest.fixture
def scenes(tmp_path, box):
    """Two scenes named scene.xml in two folders (a course's students), and a wireframe."""
    for who, x in (("ana", 2), ("rui", -2)):
        (tmp_path / who).mkdir()
        (tmp_path / who / "scene.xml").write_text(LIT.format(x=x, model=box))
    (tmp_path / "wire.xml").write_text(WIRE.format(model=box))
    return tmp_path


def _check(*argv) -> int:
    return main(["check", *map(str, argv)])


def test_update_then_check_passes_and_names_keep_same_named_scenes_apart(scenes, tmp_path,
                                                                         capsys):
    golden, report = tmp_path / "golden", tmp_path / "report"
    assert _check(scenes / "ana" / "scene.xml", scenes / "rui" / "scene.xml",
                  scenes / "wire.xml", "--golden", golden, "--update", "--report", report) == 0
    assert sorted(p.relative_to(golden).as_posix() for p in golden.rglob("*.png")) == [
        "ana/scene.png", "rui/scene.png", "wire.png"]
    assert not np.array_equal(np.asarray(Image.open(golden / "ana" / "scene.png")),
                              np.asarray(Image.open(golden / "rui" / "scene.png")))
    capsys.readouterr()
    assert _check(scenes / "ana", scenes / "rui", scenes / "wire.xml", "--golden", golden,
                  "--report", report) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in out[:3]] == ["PASS"] * 3
    assert "MAE 0.000" in out[0] and "chamfer 0.00 px" in out[2]  # line art gets a chamfer
    assert out[-1].startswith("3 scenes, 3 images: 3 passed in ")
    data = json.loads((report / "report.json").read_text())
    assert data["totals"]["pass"] == 3 and data["settings"]["backend"] == "soft"
    assert {r["golden"] for r in data["results"]} == {"ana/scene.png", "rui/scene.png",
                                                     "wire.png"}


def test_a_changed_scene_fails_with_its_measures_and_the_page_shows_it(scenes, tmp_path,
                                                                       capsys, box):
    golden, report = tmp_path / "golden", tmp_path / "report"
    ana = scenes / "ana" / "scene.xml"
    assert _check(ana, "--golden", golden, "--update", "--report", report) == 0
    ana.write_text(LIT.format(x=2.3, model=box))  # the camera moved a little
    capsys.readouterr()
    assert _check(ana, "--golden", golden, "--report", report) == 1
    line = capsys.readouterr().out.splitlines()[0]
    assert line.startswith("FAIL") and "over --max-mae 1" in line
    entry = json.loads((report / "report.json").read_text())["results"][0]
    now = np.asarray(Image.open(report / entry["images"]["render"]), dtype=float)
    before = np.asarray(Image.open(golden / "scene.png"), dtype=float)
    assert entry["mae"] == pytest.approx(np.abs(now - before).mean(), abs=1e-9)
    assert entry["over_32"] == pytest.approx(((np.abs(now - before) > 32).any(2)).mean())
    diff = np.asarray(Image.open(report / entry["images"]["diff"]))
    expected = np.minimum(np.abs(now - before).max(2) * 8, 255)
    assert np.array_equal(diff[..., 0], expected.astype(np.uint8))
    page = (report / "index.html").read_text()
    for kind in ("golden", "render", "diff"):
        assert f"images/scene.{kind}.png" in page
    # a looser threshold lets the same change through
    assert _check(ana, "--golden", golden, "--report", report, "--max-mae",
                  f"{entry['mae'] + 0.01}") == 0


def test_a_broken_scene_is_one_line_and_the_others_are_still_checked(scenes, tmp_path, capsys):
    golden, report = tmp_path / "golden", tmp_path / "report"
    (scenes / "broken.xml").write_text("<world>\n<group><models>\n<model/></models></group>"
                                       "</world>")
    assert _check(scenes / "ana", scenes / "broken.xml", scenes / "wire.xml", "--golden",
                  golden, "--update", "--report", report, "--workers", "2") == 1
    out = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in out[:3]] == ["UPDATED", "ERROR", "UPDATED"]
    assert "broken.xml:3:" in out[1] and 'missing required attribute "file"' in out[1]
    assert "1 error" in out[-1]
    data = json.loads((report / "report.json").read_text())
    assert [r["status"] for r in data["results"]] == ["updated", "error", "updated"]


def test_a_missing_golden_fails_until_update(scenes, tmp_path, capsys):
    assert _check(scenes / "wire.xml", "--golden", tmp_path / "none", "--report",
                  tmp_path / "r") == 1
    first = capsys.readouterr().out.splitlines()[0]
    assert first.startswith("MISSING") and "no golden image (--update writes it)" in first


def test_times_give_one_image_each(scenes, tmp_path, capsys):
    golden = tmp_path / "golden"
    assert _check(scenes / "ana" / "scene.xml", "--golden", golden, "--update", "--time", "0",
                  "--time", "1.5", "--report", tmp_path / "r") == 0
    assert sorted(p.name for p in golden.iterdir()) == ["scene.t0.png", "scene.t1.5.png"]
    a, b = (np.asarray(Image.open(golden / n)) for n in ("scene.t0.png", "scene.t1.5.png"))
    assert not np.array_equal(a, b)  # the box turned
    assert golden_names([Path("/x/a.xml")], [None, 2.0]) == [["a.png", "a.t2.png"]]


def test_one_worker_and_two_give_the_same_report(scenes, tmp_path, box):
    golden = tmp_path / "golden"
    assert _check(scenes, "--golden", golden, "--update", "--report", tmp_path / "r0") == 0
    (scenes / "rui" / "scene.xml").write_text(LIT.format(x=-2.4, model=box))
    reports = []
    for k in ("1", "2"):
        assert _check(scenes, "--golden", golden, "--workers", k, "--report",
                      tmp_path / f"r{k}") == 1
        data = json.loads((tmp_path / f"r{k}" / "report.json").read_text())
        reports.append([(r["golden"], r["status"], r["mae"], r["over_32"], r["chamfer"])
                        for r in data["results"]])
    assert reports[0] == reports[1]
    assert [r[1] for r in reports[0]] == ["pass", "fail", "pass"]


def test_usage_errors_exit_2(tmp_path, capsys):
    assert _check(tmp_path / "nowhere.xml", "--golden", tmp_path) == 2
    assert "no scene or folder at" in capsys.readouterr().err
    assert _check(tmp_path, "--golden", tmp_path) == 2  # an empty folder: nothing to check
    assert "no scenes given" in capsys.readouterr().err
    assert main(["check", str(tmp_path), "--golden", str(tmp_path), "--max-mae", "-1"]) == 2


@pytest.mark.parametrize("workers", ["1", "2"])
def test_warnings_are_reported_per_scene_not_printed(scenes, tmp_path, capsys, workers):
    (scenes / "lost.xml").write_text(LIT.format(x=1, model="nowhere.3d"))
    assert _check(scenes / "lost.xml", scenes / "wire.xml", "--golden", tmp_path / "g",
                  "--update", "--report", tmp_path / "r", "--workers", workers) == 0
    captured = capsys.readouterr()
    lost = captured.out.splitlines()[0]
    assert lost.startswith("UPDATED ") and "lost.xml (1 warning, the first: " in lost
    assert "nowhere.3d" in lost and "warning" not in captured.err
    data = json.loads((tmp_path / "r" / "report.json").read_text())
    assert len(data["results"][0]["warnings"]) == 1 and data["results"][1]["warnings"] == []


def test_a_moved_wireframe_gets_its_chamfer_distance(scenes, tmp_path, capsys, box):
    from engine.ecs.scene import load_scene
    from engine.render.metrics import chamfer, foreground
    from engine.render.offscreen import render

    wire, golden, report = scenes / "wire.xml", tmp_path / "golden", tmp_path / "report"
    assert _check(wire, "--golden", golden, "--update", "--report", report) == 0
    wire.write_text(WIRE.format(model=box).replace("x='0' y='1' z='3'", "x='0.1' y='1' z='3'"))
    assert _check(wire, "--golden", golden, "--report", report, "--max-mae", "255") == 0
    entry = json.loads((report / "report.json").read_text())["results"][0]
    now = render(load_scene(wire), 0.0, backend="soft")
    before = np.asarray(Image.open(golden / "wire.png").convert("RGB"))
    assert entry["status"] == "pass" and entry["chamfer"] > 0.1
    assert entry["chamfer"] == pytest.approx(chamfer(foreground(now), foreground(before)))
    assert f"chamfer {entry['chamfer']:.2f} px" in capsys.readouterr().out
