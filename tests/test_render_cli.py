"""engine render and the Python render API: files, sizes, animations, picking, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from engine.cli import main as engine_main
from engine.core.frame import RenderOptions
from engine.ecs import load_scene
from engine.io import write_3d
from engine.render.offscreen import render, render_frame
from generator.registry import default_registry

SCENE = ("<world><window width='40' height='30'/><camera><position x='0' y='0' z='6'/>"
         "<lookAt x='0' y='0' z='0'/></camera>{lights}<group><transform>"
         "<translate time='4'><point x='-1' y='0' z='0'/><point x='0' y='1' z='0'/>"
         "<point x='1' y='0' z='0'/><point x='0' y='-1' z='0'/></translate></transform>"
         "<models><model file='ball.3d' name='ball'/></models></group></world>")
LIGHT = "<lights><light type='directional' dirX='0' dirY='0' dirZ='1'/></lights>"


@pytest.fixture
def scene_file(tmp_path):
    write_3d(tmp_path / "ball.3d", default_registry().get("sphere")(radius=0.5, slices=16, stacks=8))
    path = tmp_path / "s.xml"
    path.write_text(SCENE.format(lights=LIGHT))
    return path


def run(capsys, *argv):
    code = engine_main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_render_writes_the_window_size_or_the_asked_size(scene_file, tmp_path, capsys):
    code, out, _ = run(capsys, "render", scene_file, "-o", tmp_path / "a.png")
    assert code == 0 and "40x30" in out
    assert Image.open(tmp_path / "a.png").size == (40, 30)
    code, _, _ = run(capsys, "render", scene_file, "-o", tmp_path / "b.png", "--size", "64x48")
    assert code == 0 and Image.open(tmp_path / "b.png").size == (64, 48)


def test_a_scene_opens_at_its_own_time_and_can_hide_its_axes(scene_file, tmp_path, capsys):
    """<window time="1" axis="false">: engine render draws t = 1 without --time (the ball a
    quarter of its loop on, at the top), --time still wins; the axes' red and green are gone."""
    own = scene_file.read_text().replace("height='30'/>", "height='30' time='1' axis='false'/>")
    scene_file.with_name("own.xml").write_text(own)
    images = {}
    for name, path, extra in (("t0", scene_file, ["--time", "0"]),
                              ("own", scene_file.with_name("own.xml"), []),
                              ("own t1", scene_file, ["--time", "1", "--no-axes"])):
        code, out, _ = run(capsys, "render", path, "-o", tmp_path / f"{name}.png", *extra)
        assert code == 0, out
        images[name] = np.asarray(Image.open(tmp_path / f"{name}.png").convert("RGB")).astype(int)
    assert "at t = 1 s" in run(capsys, "render", scene_file.with_name("own.xml"), "-o",
                               tmp_path / "x.png")[1]
    assert np.array_equal(images["own"], images["own t1"])
    assert not np.array_equal(images["own"], images["t0"])
    reds = lambda im: ((im[..., 0] > 150) & (im[..., 1] < 60) & (im[..., 2] < 60)).sum()  # noqa: E731
    assert reds(images["t0"]) > 10 and reds(images["own"]) == 0


def test_animation_frames(scene_file, tmp_path, capsys):
    code, _, err = run(capsys, "render", scene_file, "-o", tmp_path / "a.gif", "--frames", "4",
                       "--fps", "2")
    assert code == 0, err
    gif = Image.open(tmp_path / "a.gif")
    assert gif.n_frames == 4
    code, _, _ = run(capsys, "render", scene_file, "-o", tmp_path / "f_%02d.png", "--frames", "3")
    assert code == 0 and sorted(p.name for p in tmp_path.glob("f_*.png")) == [
        "f_00.png", "f_01.png", "f_02.png"]
    frames = [np.asarray(Image.open(tmp_path / f"f_{i:02d}.png")) for i in range(3)]
    assert not np.array_equal(frames[0], frames[2])  # the ball moves


@pytest.mark.parametrize("argv, message", [
    (["--size", "10"], "size must be WIDTHxHEIGHT"),
    (["--size", "0x10"], "size must be WIDTHxHEIGHT"),
    (["--time", "nan"], "time must be finite"),
    (["--backend", "nope"], "unknown backend 'nope'"),
    (["--frames", "0"], "expected a whole number >= 1"),
    (["--frames", "2", "-o", "x.mp4"], "an animation is written as .gif"),
    (["--shading", "flat"], "--shading: invalid choice: 'flat'"),
    (["--texture-filter", "cubic"], "invalid choice: 'cubic'"),
])
def test_bad_render_arguments(scene_file, tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    if "-o" not in argv:
        argv = [*argv, "-o", "out.png"]
    code, _, err = run(capsys, "render", scene_file, *argv)
    assert code == 2 and message in err and err.count("\n") == 1
    assert not (tmp_path / "out.png").exists() and not (tmp_path / "x.mp4").exists()


def test_polygon_modes(scene_file):
    scene = load_scene(scene_file)
    lit = render(scene, 0.0, options=RenderOptions(axes=False, curves=False))
    wire = render(scene, 0.0, options=RenderOptions(polygon="line", axes=False, curves=False))
    assert len(np.unique(lit.reshape(-1, 3), axis=0)) > 5  # shaded: many grey levels
    assert set(map(tuple, np.unique(wire.reshape(-1, 3), axis=0))) <= {(0, 0, 0), (255, 255, 255)}


def test_auto_polygon_without_lights_is_a_white_wireframe(tmp_path):
    write_3d(tmp_path / "ball.3d", default_registry().get("sphere")(radius=0.5, slices=16, stacks=8))
    (tmp_path / "s.xml").write_text(SCENE.format(lights=""))
    image = render(load_scene(tmp_path / "s.xml"), 0.0, options=RenderOptions(axes=False, curves=False))
    assert set(map(tuple, np.unique(image.reshape(-1, 3), axis=0))) == {(0, 0, 0), (255, 255, 255)}


def test_pick_through_the_rendered_id_buffer(scene_file):
    scene = load_scene(scene_file)
    for t, where in ((0.0, (-1, 0)), (1.0, (0, 1))):  # the ball follows its path
        backend = render_frame(scene, t, size=(80, 80))
        ids = backend.read_ids()
        ys, xs = np.nonzero(ids)
        x, y = int(xs.mean()), int(ys.mean())
        assert scene.pick(x, y, ids).name == "ball"
        assert np.sign(x - 40) == np.sign(where[0]) or where[0] == 0
        assert np.sign(40 - y) == np.sign(where[1]) or where[1] == 0
        assert scene.pick(0, 0, ids) is None


def test_engine_bench_json(scene_file, capsys):
    import json

    code, out, _ = run(capsys, "bench", scene_file, "--backend", "soft", "--frames", "3", "--json")
    assert code == 0
    result = json.loads(out)
    for key in ("fps_mean", "frame_ms_median", "frame_ms_p95", "draw_calls", "drawn_entities",
                "total_entities", "first_frame_s", "backend"):
        assert key in result
    assert result["backend"] == "soft" and result["frames"] == 3
    assert result["total_entities"] == 1 and result["draw_calls"] >= 1
    assert 0 < result["frame_ms_median"] <= result["frame_ms_p95"] * 1.0001
    code, out, _ = run(capsys, "bench", scene_file, "--backend", "soft", "--frames", "2")
    assert code == 0 and "time to first frame" in out
    assert "pixels read back every frame" in out and result["readback"] is True


@pytest.mark.parametrize("backend", ["soft", "gl"])
def test_engine_bench_says_whether_it_reads_pixels_back_and_can_leave_it_out(scene_file, capsys,
                                                                            monkeypatch, backend):
    """--no-readback waits for the frame (Backend.finish) instead of reading it: the first
    frame is still read (time to first image), the others are not."""
    import json

    from engine.backends import backend_class
    from tests.glcheck import gl_or_skip

    if backend == "gl":
        gl_or_skip()
    cls = backend_class(backend)
    calls = {"read_color": 0, "finish": 0}
    for name in calls:
        original = getattr(cls, name)

        def counted(self, _original=original, _name=name):
            calls[_name] += 1
            return _original(self)
        monkeypatch.setattr(cls, name, counted)
    code, out, _ = run(capsys, "bench", scene_file, "--backend", backend, "--frames", "4",
                       "--no-readback", "--json")
    assert code == 0 and json.loads(out)["readback"] is False
    assert calls == {"read_color": 1, "finish": 4}
    code, out, _ = run(capsys, "bench", scene_file, "--backend", backend, "--frames", "4",
                       "--no-readback")
    assert "pixels not read back" in out


def test_warnings_follow_the_current_stderr_across_calls(tmp_path, capsys):
    """Each in-process main() call prints its warnings where stderr is now (capsys swaps it
    per test; a handler keeping the first stream would write to a closed one)."""
    from engine.cli import main

    scene = tmp_path / "s.xml"
    scene.write_text("<world><camera><position x='0' y='0' z='5'/><lookAt x='0' y='0' z='0'/>"
                     "</camera></world>")
    for _ in range(2):
        assert main(["validate", str(scene)]) == 0
        err = capsys.readouterr().err
        assert err.count("warning:") == 1 and "no <window>" in err, err
