"""``engine run`` as a user opens it: a real window on an X server (Xvfb), read back from the X
server, compared with ``engine render`` of the same scene, size and time -- as opened, after the
F key (wireframe) typed through the X server, and after a resize.  Plus: a window that cannot
draw says so in one line and exits 2.

The scene is the examples' lit, textured one (examples/textures.xml), built into a temporary
folder by examples/build.py.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tests.xserver import XServer, tools_or_skip

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SIZE = (800, 480)
T = 2.0


@pytest.fixture(scope="module")
def xserver():
    tools_or_skip()
    server = XServer()
    yield server
    server.close()


@pytest.fixture(scope="module")
def textured_scene(tmp_path_factory) -> Path:
    spec = importlib.util.spec_from_file_location("examples_build", EXAMPLES / "build.py")
    build = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build)
    folder = tmp_path_factory.mktemp("examples")
    shutil.copy(EXAMPLES / "textures.xml", folder)
    build.build(folder)
    return folder / "textures.xml"


@contextlib.contextmanager
def engine_run(xserver: XServer, folder: Path, command: list[str]):
    """``command`` (an ``engine run``) started on the X server from ``folder``; killed on the
    way out if it is still running (a failed assertion must not leave a window behind)."""
    proc = subprocess.Popen(command, env=xserver.env, cwd=folder, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        yield proc
    except Exception as exc:
        if proc.poll() is not None:  # the window went away by itself: say how it ended
            _, err = proc.communicate()
            raise AssertionError(f"engine run exited {proc.returncode} before the test was "
                                 f"done; its stderr:\n{err}") from exc
        raise
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def press_escape(xserver: XServer, proc, name: str) -> None:
    """Escape typed into the window named ``name``, found again first: in one run of the
    whole suite the id found at the start had become invalid (BadWindow) while engine run went
    on, once in several; the window is looked up anew (up to three times) and focused, and
    the key is typed as a user types it."""
    problems = []
    for _ in range(3):
        if proc.poll() is not None:
            break
        try:
            window = xserver.find_window(name, timeout=10)
            xserver.run("xdotool", "windowfocus", "--sync", window)
            xserver.run("xdotool", "key", "Escape")
            return
        except (RuntimeError, TimeoutError) as exc:
            problems.append(str(exc))
            time.sleep(0.5)
    raise AssertionError(f"could not type Escape into {name}: {problems}; engine run "
                         f"{'exited ' + str(proc.returncode) if proc.poll() is not None else 'runs'}")


def reference(scene: Path, backend: str, size, polygon: str = "auto",
              axes: bool = True) -> np.ndarray:
    """What ``engine render SCENE --time T --size WxH`` draws, with the same backend."""
    from engine.core.frame import RenderOptions
    from engine.ecs import load_scene
    from engine.render.offscreen import render

    loaded = load_scene(scene)
    try:
        return render(loaded, T, size, RenderOptions(polygon=polygon, axes=axes), backend)
    finally:
        loaded.close()


def wait_for_frame(xserver: XServer, window: str, size, timeout: float = 60) -> np.ndarray:
    """The window's pixels once it shows a frame of ``size`` that no longer changes outside
    its overlay (the left half, where the panel's FPS counter ticks)."""
    deadline, last = time.monotonic() + timeout, None
    while time.monotonic() < deadline:
        shot = xserver.capture(window)
        if shot.shape[:2] == (size[1], size[0]) and shot[:, size[0] // 2:].max() > 0:
            if last is not None and np.array_equal(shot[:, size[0] // 2:],
                                                   last[:, size[0] // 2:]):
                return shot
            last = shot
        time.sleep(0.5)
    raise TimeoutError(f"the window did not settle on a {size[0]}x{size[1]} frame")


def assert_shows(shot: np.ndarray, frame: np.ndarray) -> None:
    """The window shows ``frame`` everywhere but its overlay: the overlay is where the two
    differ, it sits in the left half (the panel at the top left, or the text HUD at the bottom
    left) and holds light text; everywhere else MAE <= 3 per channel."""
    assert shot.shape == frame.shape
    h, w = frame.shape[:2]
    diff = np.abs(shot.astype(int) - frame.astype(int)).max(axis=2)
    ys, xs = np.nonzero(diff > 48)
    assert len(ys) > 200, "no HUD or panel over the frame"
    x0, x1, y0, y1 = xs.min(), xs.max() + 1, ys.min(), ys.max() + 1
    assert x1 <= 0.55 * w, f"the frame differs outside the overlay (columns {x0}-{x1} of {w})"
    overlay = shot[y0:y1, x0:x1]
    assert (overlay.min(axis=2) > 180).sum() > 150, "the overlay holds no text"
    outside = np.ones((h, w), bool)
    outside[y0:y1, x0:x1] = False
    mae = np.abs(shot.astype(float) - frame)[outside].mean()
    assert mae <= 3.0, f"MAE {mae:.2f} outside the overlay"
    assert frame[outside].max() > 100  # a frame worth comparing: the scene is there


@pytest.mark.parametrize("backend", ["gl", "auto", "soft"])
@pytest.mark.parametrize("panel", [True, False], ids=["panel", "text-hud"])
def test_real_window_shows_the_scene(xserver, textured_scene, backend, panel, tmp_path):
    if panel:
        import importlib.util

        missing = [m for m in ("imgui_bundle",) if importlib.util.find_spec(m) is None]
        why = f"the panel needs {', '.join(missing)}" if missing else ""
        if why:
            if os.environ.get("CI"):
                pytest.fail(why)
            pytest.skip(why)
    elif backend == "auto":
        pytest.skip("the text HUD is checked with gl and soft")
    drawn_by = "soft" if backend == "soft" else "gl"
    command = [sys.executable, "-m", "engine.cli", "run", str(textured_scene), "--backend",
               backend, "--time", str(T), "--pause", "--size", f"{SIZE[0]}x{SIZE[1]}",
               "--quit-after", "120"] + ([] if panel else ["--no-panel"])
    with engine_run(xserver, tmp_path, command) as proc:
        window = xserver.find_window("textures.xml")
        assert_shows(wait_for_frame(xserver, window, SIZE), reference(textured_scene, drawn_by,
                                                                      SIZE))
        xserver.run("xdotool", "windowfocus", "--sync", window)
        xserver.run("xdotool", "key", "f")  # wireframe, through the X server like a user's key
        time.sleep(1.0)
        wire = reference(textured_scene, drawn_by, SIZE, "line")
        assert_shows(wait_for_frame(xserver, window, SIZE), wire)
        resized = (720, 450)
        xserver.run("xdotool", "windowsize", window, str(resized[0]), str(resized[1]))
        time.sleep(1.0)
        assert_shows(wait_for_frame(xserver, window, resized),
                     reference(textured_scene, drawn_by, resized, "line"))
        xserver.run("xdotool", "key", "Escape")
        out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    assert f"engine: using the {drawn_by} backend" in err  # which backend runs, and why
    assert not (tmp_path / "imgui.ini").exists()


def test_the_window_opens_at_the_scenes_time_without_its_axes(xserver, textured_scene,
                                                               tmp_path):
    """<window time="T" axis="false">: ``engine run`` without --time shows t = T, no axes."""
    text = textured_scene.read_text()
    own = textured_scene.with_name("own_view.xml")
    own.write_text(text.replace('<window width="640" height="480" />',
                                f'<window width="640" height="480" time="{T:g}" axis="false"/>'))
    assert own.read_text() != text
    command = [sys.executable, "-m", "engine.cli", "run", str(own), "--backend", "gl", "--pause",
               "--size", f"{SIZE[0]}x{SIZE[1]}", "--no-panel", "--quit-after", "120"]
    with engine_run(xserver, tmp_path, command) as proc:
        window = xserver.find_window("own_view.xml")
        shot = wait_for_frame(xserver, window, SIZE)
        assert_shows(shot, reference(own, "gl", SIZE, axes=False))
        with_axes = reference(own, "gl", SIZE, axes=True)
        right = slice(SIZE[0] // 2, None)
        assert np.abs(shot[:, right].astype(int) - with_axes[:, right]).max() > 100
        press_escape(xserver, proc, "own_view.xml")
        _, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err


def test_print_fps_says_when_the_first_frame_was_drawn(xserver, textured_scene, tmp_path):
    """``--print-fps`` prints the first frame's time from the process's start (the kernel's
    clock: interpreter start-up and imports included) once, before the per-second counts."""
    start = time.monotonic()
    done = subprocess.run([sys.executable, "-m", "engine.cli", "run", str(textured_scene),
                           "--backend", "gl", "--no-panel", "--print-fps", "--quit-after", "2"],
                          env=xserver.env, cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)
    wall = time.monotonic() - start
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    first = [line for line in lines if line.startswith("first frame ")]
    assert len(first) == 1 and lines[0] == first[0], done.stdout
    words = first[0].split()
    assert words[3:] == ["s", "after", "the", "process", "started"]
    assert 0.05 < float(words[2]) < wall - 1.5  # drawn before --quit-after's 2 s ran out


_POISONED = """
import sys
import moderngl
# glcontext releases an EGL context without unbinding it: the thread is left with a destroyed
# context current, which is what made the window black.  The window must now notice.
moderngl.create_standalone_context(require=330, backend="egl").release()
from engine.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("backend", ["gl", "auto"])
def test_a_window_that_cannot_draw_says_so_and_exits_2(xserver, textured_scene, backend,
                                                       tmp_path):
    script = tmp_path / "poisoned.py"
    script.write_text(_POISONED)
    done = subprocess.run([sys.executable, str(script), "run", str(textured_scene), "--backend",
                           backend, "--quit-after", "20"], env=xserver.env, cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("engine: OpenGL error in the window while drawing") and \
        "GL_INVALID_FRAMEBUFFER_OPERATION" in last, done.stderr


@pytest.mark.parametrize("signame, code, said", [("SIGINT", 130, "engine: interrupted"),
                                                  ("SIGTERM", 143, "engine: terminated")])
def test_ctrl_c_closes_the_window_in_one_line_and_130(xserver, textured_scene, tmp_path,
                                                      signame, code, said):
    import signal

    command = [sys.executable, "-m", "engine.cli", "run", str(textured_scene), "--quit-after",
               "60"]
    with engine_run(xserver, tmp_path, command) as proc:
        xserver.find_window("textures.xml")
        time.sleep(1.0)
        proc.send_signal(getattr(signal, signame))
        _, err = proc.communicate(timeout=30)
    assert proc.returncode == code, err
    assert "Traceback" not in err and err.strip().splitlines()[-1] == said
