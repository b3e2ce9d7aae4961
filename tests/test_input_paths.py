"""Input paths from the environment: a FIFO or a device as a scene, model, patch file, texture or
include never hangs (engine.io.inputs opens without blocking and refuses what is not a regular
file); a 300-character name is one line, not a traceback.  Each command runs as a process with
a timeout, so a regression fails instead of hanging the suite.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from generator.cli import main as generator_main
from tests.litball import lit_ball_scene

ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
LONG = "m" * 300


def run(*argv: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *argv], cwd=cwd, env=ENV, capture_output=True,
                          text=True, timeout=60)


def one_error_line(done: subprocess.CompletedProcess, *expected: str) -> None:
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    last = done.stderr.strip().splitlines()[-1]
    for text in expected:
        assert text in last, last


def scene_with(model: str, texture: str | None = None) -> str:
    inner = f"<texture file='{texture}'/>" if texture else ""
    return (f"<world><window width='16' height='16'/><group><models><model file='{model}'>"
            f"{inner}</model></models></group></world>")


@pytest.fixture
def folder(tmp_path):
    assert generator_main(["box", "1", "1", str(tmp_path / "box.3d")]) == 0
    os.mkfifo(tmp_path / "pipe")
    return tmp_path


def test_a_fifo_as_the_scene_file_is_refused_at_once(folder):
    one_error_line(run("engine.cli", "validate", "pipe", cwd=folder),
                   "cannot read scene file 'pipe': is not a regular file (a FIFO)")


def test_a_fifo_or_a_device_as_a_model_is_refused_at_once(folder):
    for model, kind in (("pipe", "a FIFO"), ("/dev/zero", "a character device"),
                        (".", "a directory")):
        (folder / "s.xml").write_text(scene_with(model))
        one_error_line(run("engine.cli", "validate", "s.xml", cwd=folder), f"{model}: {kind}")


def test_a_fifo_as_a_texture_is_a_warning_and_the_fallback(folder):
    (folder / "s.xml").write_text(scene_with("box.3d", "pipe"))
    done = run("engine.cli", "render", "s.xml", "-o", "out.png", "--backend", "soft",
               cwd=folder)
    assert done.returncode == 0, done.stderr
    assert "pipe: a FIFO" in done.stderr and "using the fallback texture" in done.stderr
    assert (folder / "out.png").is_file()


def test_a_fifo_as_a_patch_file_is_refused_at_once(folder):
    one_error_line(run("generator.cli", "patch", "pipe", "4", "out.3d", cwd=folder),
                   "cannot read patch file: is not a regular file (a FIFO)")
    assert not (folder / "out.3d").exists()


def test_a_fifo_as_an_include_is_refused_at_once(folder):
    (folder / "s.xml").write_text("<world><group file='pipe'/></world>")
    one_error_line(run("engine.cli", "validate", "s.xml", cwd=folder), "not a regular file")


def test_names_too_long_are_one_line(folder):
    (folder / "s.xml").write_text(scene_with(f"{LONG}.3d"))
    one_error_line(run("engine.cli", "validate", "s.xml", cwd=folder), "File name too long")
    (folder / "t.xml").write_text(scene_with("box.3d", f"{LONG}.png"))
    done = run("engine.cli", "render", "t.xml", "-o", "out.png", "--backend", "soft",
               cwd=folder)
    assert done.returncode == 0 and "File name too long" in done.stderr, done.stderr
    assert "using the fallback texture" in done.stderr
    one_error_line(run("engine.cli", "render", "t.xml", "-o", f"{LONG}.png", "--backend",
                       "soft", cwd=folder), "cannot write", "File name too long")
    one_error_line(run("generator.cli", "box", "1", "1", f"{LONG}.3d", cwd=folder),
                   "cannot write", "File name too long")
    one_error_line(run("engine.cli", "validate", f"{LONG}.xml", cwd=folder),
                   "File name too long")


def test_unreadable_files_and_folders_are_one_line_as_another_user(tmp_path):
    """As a user who may not read them (root reads everything): a model, an --assets folder,
    the scene itself, a patch file; a texture is a warning and the fallback."""
    import shutil
    import tempfile

    if os.geteuid() != 0 or shutil.which("setpriv") is None:
        pytest.skip("needs root and setpriv to run as another user")
    folder = Path(tempfile.mkdtemp())
    try:
        folder.chmod(0o755)
        assert generator_main(["box", "1", "1", str(folder / "box.3d")]) == 0
        shutil.copy(folder / "box.3d", folder / "secret.3d")
        (folder / "secret.3d").chmod(0o600)
        (folder / "private").mkdir(mode=0o700)
        shutil.copy(folder / "box.3d", folder / "private" / "hidden.3d")
        (folder / "private" / "teapot.patch").write_text("1\n")
        from PIL import Image

        Image.new("RGB", (4, 4)).save(folder / "t.png")
        (folder / "t.png").chmod(0o600)
        scenes = {"model": scene_with("secret.3d"), "assets": scene_with("hidden.3d"),
                  "texture": scene_with("box.3d", "t.png"), "scene": scene_with("box.3d")}
        for name, text in scenes.items():
            (folder / f"{name}.xml").write_text(text)
        (folder / "scene.xml").chmod(0o600)

        def as_nobody(*argv):
            return subprocess.run(["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups",
                                   sys.executable, "-m", *argv], cwd=folder, env=ENV,
                                  capture_output=True, text=True, timeout=60)

        one_error_line(as_nobody("engine.cli", "validate", "model.xml"),
                       "secret.3d: cannot read model: Permission denied")
        one_error_line(as_nobody("engine.cli", "validate", "assets.xml", "--assets", "private"),
                       "private/hidden.3d: Permission denied")
        one_error_line(as_nobody("engine.cli", "validate", "scene.xml"),
                       "cannot read scene file 'scene.xml': Permission denied")
        one_error_line(as_nobody("generator.cli", "patch", "private/teapot.patch", "3", "/tmp/x"),
                       "Permission denied")
        done = as_nobody("engine.cli", "validate", "texture.xml")
        assert done.returncode == 0 and "Permission denied" in done.stderr, done.stderr
        assert "using the fallback texture" in done.stderr
    finally:
        shutil.rmtree(folder)


@pytest.mark.parametrize("word", ["+-5", "--5", "²", "٣", "1_0", "0x10", "5.0", ""])
def test_integer_arguments_are_ascii_digits_with_one_sign(word, capsys):
    assert generator_main(["sphere", "1", word, "4", "out.3d"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "slices must be an integer" in err and "Traceback" not in err


@pytest.mark.parametrize("argv", [["render", "--size", "²x4"], ["render", "--time", "1_0"],
                                  ["render", "--frames", "+-2"], ["bench", "--orbit", "٣"]])
def test_engine_number_arguments_refuse_what_python_would_half_take(argv, capsys, folder):
    from engine.cli import main

    command, *flags = argv
    extra = ["-o", str(folder / "x.png")] if command == "render" else []
    assert main([command, str(folder / "s.xml"), *extra, *flags]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and "invalid" not in err


def _bytes_read(pid: int) -> int:
    """What process ``pid`` has read so far (/proc/PID/io rchar; 0 once it is gone)."""
    try:
        with open(f"/proc/{pid}/io") as io:
            return int(io.read().split()[1])
    except (OSError, IndexError, ValueError):
        return 0


@pytest.fixture(scope="module")
def big_scene(tmp_path_factory):
    """A scene that takes seconds to load and to draw: time for a Ctrl-C to land in the work
    (eight files, each read: one loads in well under a second with the compiled scanner)."""
    return lit_ball_scene(tmp_path_factory.mktemp("big"), 400, (256, 256), copies=8)


@pytest.mark.parametrize("argv", [["info"], ["validate"], ["render", "-o", "anim.gif", "--frames",
                                                          "500", "--backend", "soft"],
                                  ["bench", "--frames", "100000", "--backend", "soft"]],
                         ids=lambda a: a[0])
def test_ctrl_c_in_every_engine_command_is_one_line_and_130(argv, big_scene):
    import signal
    import time

    command, *flags = argv
    proc = subprocess.Popen([sys.executable, "-m", "engine.cli", command, str(big_scene), *flags],
                            cwd=big_scene.parent, env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    # into the loading: once two of the eight model files are read (imports read ~5 MB)
    deadline = time.monotonic() + 60
    while proc.poll() is None and time.monotonic() < deadline and _bytes_read(proc.pid) < 2 * (
            big_scene.parent / "ball.3d").stat().st_size:
        time.sleep(0.02)
    if proc.poll() is not None:
        pytest.fail(f"{command} finished before the Ctrl-C: make the scene bigger")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "engine: interrupted"
    assert not (big_scene.parent / "anim.gif").exists()


def test_a_30_gb_sparse_model_is_refused_before_it_is_read(folder):
    huge = folder / "huge.3d"
    with open(huge, "wb") as handle:
        handle.truncate(30 * 2**30)  # sparse: no disk used, 30 GiB to read
    (folder / "s.xml").write_text(scene_with("huge.3d"))
    # the scene's memory budget refuses it first; the reader's own cap holds for direct reads
    from engine.io.budget import MODEL_KEPT_PER_BYTE, parse_bytes

    need = (parse_bytes(30 * 2**30) + 30 * 2**30 * MODEL_KEPT_PER_BYTE) / 2**30  # by the reader
    one_error_line(run("engine.cli", "validate", "s.xml", cwd=folder),
                   f"loading would need about {need:.1f} GiB", "1 model of 30,720 MiB")
    from engine.core.errors import FormatError
    from engine.io import read_obj

    with pytest.raises(FormatError, match=r"model file is too large \(30,720 MiB; the limit "
                                          r"is 1024 MiB\)"):
        read_obj(huge)
