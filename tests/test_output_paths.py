"""What is at an output path is respected (engine.io.atomic): a character device or a FIFO is
written through and stays what it is, a symlink stays a link and its target gets the output, a
directory is refused by name, a long legal name works, an existing file keeps its permissions,
and a name without an extension is a PNG.  Every writer goes through the same door: the
generator, ``engine render`` (one image, numbered frames) and the scene writer.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from PIL import Image

from engine.cli import main as engine_main
from engine.io import SceneBuilder, read_obj
from generator.cli import main as generator_main
from tests.litball import lit_ball_scene

ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))


@pytest.fixture(scope="module")
def scene(tmp_path_factory) -> Path:
    return lit_ball_scene(tmp_path_factory.mktemp("scene"), 8, (32, 24))


def write_model(path: Path) -> int:
    return generator_main(["box", "1", "1", str(path)])


def write_image(path: Path, scene: Path) -> int:
    return engine_main(["render", str(scene), "-o", str(path), "--backend", "soft"])


def write_scene(path: Path) -> int:
    builder = SceneBuilder(path)
    builder.group().model("ball.3d")
    builder.write()
    return 0


SUFFIX = {"generator": ".3d", "render": ".png", "scene writer": ".xml"}
WRITERS = {"generator": lambda path, scene: write_model(path),
           "render": write_image,
           "scene writer": lambda path, scene: write_scene(path)}


def check_written(kind: str, path: Path) -> None:
    if kind == "generator":
        assert read_obj(path).triangle_count == 12
    elif kind == "render":
        assert Image.open(path).size == (32, 24)
    else:
        assert "ball.3d" in path.read_text()


@pytest.mark.parametrize("kind", WRITERS)
def test_a_symlink_stays_a_link_and_its_target_gets_the_output(kind, scene, tmp_path):
    (tmp_path / "real").mkdir()
    suffix = SUFFIX[kind]
    target = tmp_path / "real" / f"out{suffix}"
    target.write_text("old")
    link = tmp_path / f"link{suffix}"
    link.symlink_to(target)
    assert WRITERS[kind](link, scene) == 0
    assert link.is_symlink() and os.readlink(link) == str(target)
    check_written(kind, target)
    dangling = tmp_path / f"dangling{suffix}"  # a link to a file not there yet: made
    dangling.symlink_to(tmp_path / "real" / f"new{suffix}")
    assert WRITERS[kind](dangling, scene) == 0
    assert dangling.is_symlink()
    check_written(kind, tmp_path / "real" / f"new{suffix}")
    assert sorted(p.name for p in (tmp_path / "real").iterdir()) == [f"new{suffix}",
                                                                     f"out{suffix}"]


def test_numbered_frames_follow_their_symlinks(scene, tmp_path):
    (tmp_path / "real").mkdir()
    (tmp_path / "f_0.png").symlink_to(tmp_path / "real" / "first.png")
    assert engine_main(["render", str(scene), "-o", str(tmp_path / "f_%d.png"), "--frames", "2",
                        "--backend", "soft"]) == 0
    assert (tmp_path / "f_0.png").is_symlink()
    assert Image.open(tmp_path / "real" / "first.png").size == (32, 24)
    assert Image.open(tmp_path / "f_1.png").size == (32, 24)


@pytest.mark.parametrize("kind", WRITERS)
def test_a_fifo_is_written_through_and_stays_a_fifo(kind, scene, tmp_path):
    fifo = tmp_path / f"pipe{SUFFIX[kind]}"
    os.mkfifo(fifo)
    got = bytearray()
    reader = threading.Thread(target=lambda: got.extend(fifo.read_bytes()), daemon=True)
    reader.start()
    assert WRITERS[kind](fifo, scene) == 0
    reader.join(30)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    copy = tmp_path / f"copy{SUFFIX[kind]}"
    copy.write_bytes(bytes(got))
    check_written(kind, copy)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([copy.name, fifo.name])


@pytest.mark.parametrize("kind", WRITERS)
def test_a_character_device_stays_a_device(kind, scene, tmp_path):
    """A twin of /dev/null made in the test's folder (root only), so that a regression can
    never replace the real one."""
    null = tmp_path / "null"
    try:
        os.mknod(null, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    except (PermissionError, OSError) as exc:
        pytest.skip(f"cannot make a device here: {exc}")
    assert WRITERS[kind](null, scene) == 0
    assert stat.S_ISCHR(os.lstat(null).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["null"]


def test_dev_null_works_for_a_user_who_cannot_write_dev(scene):
    """As a non-root user the temporary could not even be made in /dev: the writers open a
    device directly."""
    if os.geteuid() != 0 or shutil.which("setpriv") is None:
        pytest.skip("needs root and setpriv to run as another user")
    import tempfile

    shared = Path(tempfile.mkdtemp())  # pytest's folders are 0700: the other user reads here
    shared.chmod(0o755)
    for name in ("s.xml", "ball.3d"):
        shutil.copy(scene.parent / name, shared / name)
    scene = shared / "s.xml"
    for argv in (["-m", "generator.cli", "box", "1", "1", "/dev/null"],
                 ["-m", "engine.cli", "render", str(scene), "-o", "/dev/null", "--backend",
                  "soft"]):
        done = subprocess.run(["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups",
                               sys.executable, *argv], capture_output=True, text=True,
                              env=ENV, cwd="/", timeout=120)
        assert done.returncode == 0, done.stderr
        assert "wrote /dev/null" in done.stdout
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    shutil.rmtree(shared)


@pytest.mark.parametrize("kind", WRITERS)
def test_a_directory_is_refused_by_name(kind, scene, tmp_path, capsys):
    folder = tmp_path / "a folder"
    folder.mkdir()
    if kind == "scene writer":
        from engine.core.errors import UsageError

        with pytest.raises(UsageError, match="a folder: it is a directory"):
            write_scene(folder)
    else:
        assert WRITERS[kind](folder, scene) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"cannot write {folder}: it is a directory" in err
    assert folder.is_dir() and not any(folder.iterdir())


@pytest.mark.parametrize("kind", ["generator", "render"])
def test_a_250_byte_name_works(kind, scene, tmp_path):
    """The folder takes 255-byte names: the temporary's prefix and suffix must not push a
    legal name over that (some of these bytes are two-byte letters)."""
    name = ("é" * 100 + "x" * 46 + (".3d" if kind == "generator" else ".png"))
    assert len(os.fsencode(name)) in (249, 250)
    assert WRITERS[kind](tmp_path / name, scene) == 0
    assert [p.name for p in tmp_path.iterdir()] == [name]
    check_written(kind, tmp_path / name)


def test_an_overwritten_file_keeps_its_permissions(tmp_path):
    out = tmp_path / "box.3d"
    out.write_text("old")
    out.chmod(0o640)
    assert write_model(out) == 0
    assert stat.S_IMODE(out.stat().st_mode) == 0o640
    fresh = tmp_path / "fresh.3d"
    assert write_model(fresh) == 0
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(fresh.stat().st_mode) == 0o666 & ~umask


def test_an_image_without_an_extension_is_a_png(scene, tmp_path):
    out = tmp_path / "picture"
    assert write_image(out, scene) == 0
    assert Image.open(out).format == "PNG"


# ---------------------------------------------------------------------- numbered frames

def test_numbered_frames_need_their_folder_before_the_first_frame(scene, tmp_path, capsys,
                                                                  monkeypatch):
    import engine.render.offscreen as offscreen

    drawn = []
    real = offscreen.render
    monkeypatch.setattr(offscreen, "render", lambda *a, **k: drawn.append(1) or real(*a, **k))
    assert engine_main(["render", str(scene), "-o", str(tmp_path / "missing" / "f_%d.png"),
                        "--frames", "3", "--backend", "soft", "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "does not exist" in err
    assert drawn == []  # failed before any frame was rendered


def test_numbered_frames_are_all_or_nothing_on_an_error(scene, tmp_path, monkeypatch):
    import engine.render.offscreen as offscreen
    from engine.core.errors import BackendError

    real, calls = offscreen.render, []

    def failing(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise BackendError("the driver gave up")
        return real(*args, **kwargs)

    monkeypatch.setattr(offscreen, "render", failing)
    assert engine_main(["render", str(scene), "-o", str(tmp_path / "f_%d.png"), "--frames",
                        "5", "--backend", "soft", "--workers", "1"]) == 2
    assert list(tmp_path.iterdir()) == []  # not two frames and a hidden folder


@pytest.mark.parametrize("signal_name", ["SIGINT", "SIGTERM"])
def test_numbered_frames_are_all_or_nothing_on_a_signal(scene, tmp_path, signal_name):
    import signal
    import time

    proc = subprocess.Popen([sys.executable, "-m", "engine.cli", "render", str(scene), "-o",
                             str(tmp_path / "f_%04d.png"), "--frames", "100000", "--backend",
                             "soft"], env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:  # until frames are being made in the hidden folder
        hidden = [p for p in tmp_path.iterdir() if p.is_dir()]
        if hidden and len(list(hidden[0].iterdir())) >= 3:
            break
        time.sleep(0.05)
    proc.send_signal(getattr(signal, signal_name))
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == (130 if signal_name == "SIGINT" else 143), err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("pattern, fmt", [("f_%d.jpg", "JPEG"), ("f_%d.bmp", "BMP"),
                                          ("f_%d", "PNG")])
def test_numbered_frames_are_written_in_their_names_format(scene, tmp_path, pattern, fmt):
    assert engine_main(["render", str(scene), "-o", str(tmp_path / pattern), "--frames", "2",
                        "--backend", "soft"]) == 0
    for i in range(2):
        assert Image.open(tmp_path / (pattern % i)).format == fmt
