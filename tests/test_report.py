"""``engine bench --report``: the quick report's contents and the properties its numbers must have.

The quick report runs once for the module (about 6 s here); the tests read its report.json rows.
Only robust properties are asserted: errors fall as tessellation and sample counts rise, the two
backends agree, soft frames take longer at 16x the pixels; no absolute timings.
"""

from __future__ import annotations

import itertools
import json
import math
import sys

import numpy as np
import pytest

from engine.cli import main as engine_main
from engine.core.curves import CurveSet
from engine.report import write_report
from engine.report.animation import chord_deviation
from engine.report.primitives import patch_centroid_normal_error
from engine.report.renderers import box_downsample


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    folder = tmp_path_factory.mktemp("report")
    result = write_report(folder, quick=True)
    return folder, result


def _decreasing(values) -> bool:
    return all(a > b for a, b in itertools.pairwise(values))


def test_quick_report_writes_the_three_sections(quick):
    folder, result = quick
    text = (folder / "report.md").read_text(encoding="utf-8")
    for heading in ("## 1. Primitives", "## 2. Renderers", "## 3. Animation"):
        assert heading in text
    assert text.count("|:--|") >= 4 + 3 + 2  # a table per primitive, per resolution, per kind
    data = json.loads((folder / "report.json").read_text(encoding="utf-8"))
    assert set(data["sections"]) == {"primitives", "renderers", "animation"}
    assert data["meta"]["mode"] == "quick"
    if result["plotted"]:
        for name in ("primitives.png", "renderers.png", "animation.png"):
            png = folder / name
            assert png.stat().st_size < 100_000
            assert f"]({name})" in text
    else:
        assert "Plots skipped" in text


def test_primitive_errors_fall_with_tessellation(quick):
    prims = {p["name"]: p["rows"] for p in quick[1]["sections"]["primitives"]["primitives"]}
    assert {"sphere", "torus", "cone", "cylinder"} <= set(prims)
    for name, rows in prims.items():
        assert _decreasing([-r["triangles"] for r in rows]), name
        assert _decreasing([r["pos_err"] for r in rows]), name
        if name in ("sphere", "cylinder"):  # interpolated normals point exactly radially
            assert max(r["normal_err_deg"] for r in rows) < 1e-9
        else:
            assert _decreasing([r["normal_err_deg"] for r in rows]), name
    for name in ("sphere", "torus", "cone", "cylinder"):  # second order: 1/n^2
        a, b = prims[name][-2:]
        rate = math.log(a["pos_err"] / b["pos_err"]) / math.log(b["level"] / a["level"])
        assert 1.8 < rate < 2.2, (name, rate)


def test_image_error_falls_with_triangles_and_backends_agree(quick):
    section = quick[1]["sections"]["renderers"]
    assert "soft" in section["backends"]
    rows = section["rows"]
    for backend in section["backends"]:
        for size in section["sizes"]:
            mine = sorted((r for r in rows if r["backend"] == backend and r["size"] == size),
                          key=lambda r: r["level"])
            assert len(mine) == len(section["levels"])
            assert _decreasing([r["mae"] for r in mine]), (backend, size)
            assert mine[0]["mae"] > 3 * mine[-1]["mae"]
    if "gl" in section["backends"]:
        soft = {(r["size"], r["level"]): r["mae"] for r in rows if r["backend"] == "soft"}
        for r in rows:
            if r["backend"] == "gl":
                assert abs(r["mae"] - soft[(r["size"], r["level"])]) < 0.2
    else:
        assert any("gl" in note for note in section["notes"])


def test_soft_frame_time_rises_with_resolution(quick):
    section = quick[1]["sections"]["renderers"]
    small, large = min(section["sizes"]), max(section["sizes"])
    assert large >= 4 * small  # 16x the pixels: far above timing noise
    soft = [r for r in section["rows"] if r["backend"] == "soft"]
    at = {size: np.median([r["frame_s"] for r in soft if r["size"] == size])
          for size in (small, large)}
    assert at[large] > at[small]


def test_curve_deviation_falls_with_samples_and_adaptive_keeps_its_bound(quick):
    loops = quick[1]["sections"]["animation"]["loops"]
    assert len(loops) >= 2
    for loop in loops:
        uniform = loop["uniform"]
        assert _decreasing([r["deviation"] for r in uniform]), loop["name"]
        a, b = uniform[-2:]
        rate = math.log(a["deviation"] / b["deviation"]) / math.log(b["samples"] / a["samples"])
        assert 1.8 < rate < 2.2, (loop["name"], rate)
        adaptive = sorted(loop["adaptive"], key=lambda r: -r["rel_error"])
        for r in adaptive:
            assert r["relative"] <= r["rel_error"], (loop["name"], r)
        assert _decreasing([-r["samples"] for r in adaptive])


def test_report_without_matplotlib(tmp_path, monkeypatch):
    # A None entry makes `import matplotlib` raise ImportError, as on a machine without it.
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", None)
    result = write_report(tmp_path, quick=True, sections=("primitives", "animation"))
    text = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert not result["plotted"]
    assert "Plots skipped: matplotlib is not installed" in text
    assert "## 1. Primitives" in text and "## 3. Animation" in text
    assert "| loop | samples S |" in text
    assert not list(tmp_path.glob("*.png"))


def test_unknown_section_and_unwritable_folder(tmp_path):
    from engine.core.errors import UsageError

    with pytest.raises(UsageError, match="unknown report section 'timing'; available"):
        write_report(tmp_path, sections=("timing",))
    (tmp_path / "file").write_text("x")
    with pytest.raises(UsageError, match="cannot write the report"):
        write_report(tmp_path / "file" / "sub", sections=("animation",))


def test_cli_report_option(tmp_path, monkeypatch, capsys):
    import engine.report

    calls = []

    def fake(out_dir, quick=False, progress=None, teapot=None):
        calls.append((out_dir, quick, teapot))
        return {"files": [str(out_dir / "report.md")]}

    monkeypatch.setattr(engine.report, "write_report", fake)
    assert engine_main(["bench", "--report", str(tmp_path), "--quick"]) == 0
    assert calls == [(tmp_path, True, None)]
    assert str(tmp_path / "report.md") in capsys.readouterr().out
    assert engine_main(["bench"]) == 2
    assert "give a SCENE.xml to time, or --report DIR" in capsys.readouterr().err
    assert engine_main(["bench", "--quick"]) == 2
    assert "--quick goes with --report DIR" in capsys.readouterr().err
    assert engine_main(["bench", "--report", str(tmp_path), "--shading", "gouraud",
                        "--no-lod"]) == 2
    err = capsys.readouterr().err
    assert "drop --no-lod, --shading" in err and err.count("\n") == 1
    assert engine_main(["bench", "--report", str(tmp_path), "--teapot", "nowhere.patch"]) == 2
    assert capsys.readouterr().err == "engine bench: no teapot file at nowhere.patch\n"
    assert engine_main(["bench", "--teapot", "nowhere.patch"]) == 2
    assert "--teapot goes with --report DIR" in capsys.readouterr().err
    assert calls == [(tmp_path, True, None)]  # nothing was run
    from generator.data import TEAPOT

    assert engine_main(["bench", "--report", str(tmp_path), "--teapot", str(TEAPOT)]) == 0
    assert calls[-1] == (tmp_path, False, TEAPOT)


# ---------------------------------------------------------------- kernels against naive references

def test_chord_deviation_matches_a_scalar_reference():
    rng = np.random.default_rng(7)
    curves = CurveSet([rng.normal(size=(5, 3))], [1.0])
    phase = np.sort(rng.uniform(0, 1, 7))
    dense = 700
    worst = 0.0
    for k in range(len(phase)):  # one chord at a time, one exact point at a time
        lo = phase[k]
        hi = phase[k + 1] if k + 1 < len(phase) else phase[0] + 1.0
        a = curves.evaluate_at(np.array([0]), np.array([lo]))[0][0]
        b = curves.evaluate_at(np.array([0]), np.array([hi % 1.0]))[0][0]
        per = max(32, -(-dense // len(phase)))
        for j in range(1, per):
            p = curves.evaluate_at(np.array([0]), np.array([(lo + (hi - lo) * j / per) % 1.0]))
            p = p[0][0]
            t = min(max(float((p - a) @ (b - a) / ((b - a) @ (b - a))), 0.0), 1.0)
            worst = max(worst, float(np.linalg.norm(p - (a + t * (b - a)))))
    assert chord_deviation(curves, phase[::-1], dense) == pytest.approx(worst, rel=1e-12)
    with pytest.raises(ValueError, match="expected"):
        chord_deviation(curves, np.array([0.5]))


def _bernstein(t, d=0):
    if d == 0:
        return [(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t * t * (1 - t), t**3]
    return [-3 * (1 - t) ** 2, 3 * (1 - t) ** 2 - 6 * t * (1 - t), 6 * t * (1 - t) - 3 * t * t,
            3 * t * t]


def test_patch_centroid_normal_error_matches_a_scalar_reference(tmp_path):
    from generator.registry import default_registry

    a, b = np.meshgrid(np.arange(4.0), np.arange(4.0), indexing="ij")
    bump = np.array([[0, 0, 0, 0], [0, 1.5, 0.7, 0], [0, 0.4, 1.2, 0], [0, 0, 0, 0]])
    control = np.stack([a, bump, b], axis=-1)  # (4, 4, 3): one curved patch
    path = tmp_path / "bump.patch"
    path.write_text("1\n" + ", ".join(map(str, range(16))) + "\n16\n"
                    + "".join(f"{x}, {y}, {z}\n" for x, y, z in control.reshape(-1, 3)))
    n = 3
    mesh = default_registry().get("patch").generate(patch_file=str(path), tessellation=n)
    worst = 0.0
    for tri in mesh.indices:
        i, j = np.divmod(tri.astype(int), n + 1)
        u, v = i.mean() / n, j.mean() / n
        pu = sum(_bernstein(u, 1)[p] * _bernstein(v)[q] * control[p, q]
                 for p in range(4) for q in range(4))
        pv = sum(_bernstein(u)[p] * _bernstein(v, 1)[q] * control[p, q]
                 for p in range(4) for q in range(4))
        exact = np.cross(pv, pu)
        mean = mesh.normals[tri].mean(axis=0)
        cosine = exact @ mean / np.linalg.norm(exact) / np.linalg.norm(mean)
        worst = max(worst, math.degrees(math.acos(min(1.0, cosine))))
    assert worst > 1.0  # the patch is curved: the check can fail
    got = patch_centroid_normal_error(control[None], mesh, n)
    assert got == pytest.approx(worst, rel=1e-6)
    with pytest.raises(ValueError, match="expected 1 patches of 9 vertices"):
        patch_centroid_normal_error(control[None], mesh, 2)


def test_box_downsample_rounds_block_means():
    image = np.zeros((4, 4, 3), np.uint8)
    image[:2, :2] = 255          # top-left block all white
    image[2, 2] = 3              # bottom-right block: mean 0.75 -> 1
    image[:2, 2:] = [[[1], [2]], [[2], [2]]]  # top-right: mean 1.75 -> 2
    out = box_downsample(image, 2)
    assert out.shape == (2, 2, 3) and out.dtype == np.uint8
    assert out[0, 0].tolist() == [255] * 3
    assert out[1, 1].tolist() == [1] * 3
    assert out[0, 1].tolist() == [2] * 3
    assert out[1, 0].tolist() == [0] * 3
