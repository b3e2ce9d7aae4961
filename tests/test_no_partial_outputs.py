"""Every file the project writes appears whole or not at all, even when the process is killed.

Each command runs as a real process and is SIGKILLed the moment its hidden temporary file
appears (so the kill lands while the file is being written, flushed or renamed), and again at a
time into its run; then the output must be absent, still the previous file, or complete (a model
that parses with the expected counts, an image that decodes at its size, an animation with all
its frames), and the only leftovers are hidden ``.NAME.*.tmp`` files, never anything under the
final name.  A complete run must leave no temporary file at all.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from engine.io import read_obj, write_3d
from engine.io.scene_xml import read_scene
from generator.registry import default_registry

ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
SCENE = ("<world><window width='40' height='30'/><camera><position x='0' y='1' z='4'/>"
         "<lookAt x='0' y='0' z='0'/></camera><lights><light type='point' posX='2' posY='3' "
         "posZ='4'/></lights><group><transform><rotate time='2' x='0' y='1' z='0'/></transform>"
         "<models><model file='ball.3d'><texture file='noise.png'/></model></models></group>"
         "</world>")
_TMP = re.compile(r"\..+\.tmp")


def _start(argv, cwd) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, *argv], cwd=cwd, env=ENV,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _kill_when_writing(proc: subprocess.Popen, folder: Path, min_bytes: int,
                       writing: re.Pattern = _TMP, timeout: float = 60) -> bool:
    """SIGKILL proc as soon as a hidden temporary file in folder (one named like ``writing``)
    holds min_bytes (0: as soon as it exists); True if the kill landed so."""
    deadline = time.monotonic() + timeout
    seen = False
    while not seen and proc.poll() is None and time.monotonic() < deadline:
        with os.scandir(folder) as entries:
            for entry in entries:
                if writing.fullmatch(entry.name):
                    try:
                        seen = entry.stat().st_size >= min_bytes
                    except FileNotFoundError:    # renamed away just now
                        continue
                    if seen:
                        break
        time.sleep(0.0002)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    return seen


def _kill_after(proc: subprocess.Popen, seconds: float) -> None:
    try:
        proc.wait(timeout=seconds)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)


def _only_hidden_temporaries(folder: Path, keep: set[str]) -> None:
    stray = [p.name for p in folder.iterdir() if p.name not in keep]
    assert all(_TMP.fullmatch(name) for name in stray), f"partial files left: {stray}"


def _check_kills(argv, folder: Path, outputs, complete, old=None, writing=_TMP) -> None:
    """Run ``argv`` to the end, then kill it mid-write (as the temporary file named like
    ``writing`` opens, and once it holds data) and at half its run time.

    outputs: the file names it writes; complete(path) asserts that a file is whole; old: bytes
    each output holds before the run (then it must hold them still, or be complete)."""
    def reset():
        for p in folder.iterdir():
            if p.is_dir() and _TMP.fullmatch(p.name):  # the hidden folder of numbered frames
                shutil.rmtree(p)
            elif p.name in outputs or _TMP.fullmatch(p.name):
                p.unlink()
        for name in outputs if old is not None else ():
            (folder / name).write_bytes(old)

    def check():
        for name in outputs:
            path = folder / name
            if path.exists() and (old is None or path.read_bytes() != old):
                complete(path)
        _only_hidden_temporaries(folder, keep)

    keep = {p.name for p in folder.iterdir()} | set(outputs)
    reset()
    start = time.monotonic()
    proc = _start(argv, folder)
    _, err = proc.communicate(timeout=120)
    run_time = time.monotonic() - start
    assert proc.returncode == 0, err.decode()
    for name in outputs:
        complete(folder / name)
    assert sorted(p.name for p in folder.iterdir()) == sorted(keep), "a finished run left a tmp"

    for min_bytes in (0, 1):     # kill as the temporary file opens, then as data reaches it
        for _ in range(5):
            reset()
            caught = _kill_when_writing(_start(argv, folder), folder, min_bytes, writing)
            check()
            if caught:
                break
        assert caught, f"the kill never landed while a file held {min_bytes}+ bytes"
    reset()
    _kill_after(_start(argv, folder), run_time * 0.5)
    check()


@pytest.fixture
def scene_folder(tmp_path) -> Path:
    write_3d(tmp_path / "ball.3d", default_registry().get("sphere")(radius=1, slices=24,
                                                                     stacks=12))
    rng = np.random.default_rng(7)
    Image.fromarray(rng.integers(0, 256, (64, 64, 3), dtype=np.uint8)).save(
        tmp_path / "noise.png")
    (tmp_path / "scene.xml").write_text(SCENE)
    return tmp_path


def _image_complete(size):
    def check(path: Path) -> None:
        with Image.open(path) as img:
            img.load()                       # decodes every byte: a truncated file raises
            assert img.size == size
    return check


def test_a_killed_generator_leaves_no_partial_model(tmp_path):
    def complete(path):
        mesh = read_obj(path)
        assert mesh.vertex_count == 299 * 301 + 2 * 300 and mesh.normals is not None
    _check_kills(["-m", "generator.cli", "sphere", "1", "300", "300", "model.3d"], tmp_path,
                 ["model.3d"], complete, old=b"v 0 0 0\n")


def test_a_killed_render_leaves_no_partial_image(scene_folder):
    _check_kills(["-m", "engine.cli", "render", "scene.xml", "-o", "out.png", "--size", "1200x900",
                  "--backend", "soft"], scene_folder, ["out.png"], _image_complete((1200, 900)),
                 old=b"not an image")


@pytest.mark.parametrize("suffix", ["gif", "webp"])
def test_a_killed_animation_leaves_no_partial_file(scene_folder, suffix):
    def complete(path):
        with Image.open(path) as img:
            assert img.n_frames == 12 and img.size == (320, 240)
            for i in range(img.n_frames):
                img.seek(i)
                img.load()
    _check_kills(["-m", "engine.cli", "render", "scene.xml", "-o", f"anim.{suffix}", "--frames", "12",
                  "--size", "320x240", "--backend", "soft"], scene_folder, [f"anim.{suffix}"],
                 complete)


def test_a_killed_frame_sequence_leaves_only_whole_frames(scene_folder):
    names = [f"frame_{i:04d}.png" for i in range(6)]
    _check_kills(["-m", "engine.cli", "render", "scene.xml", "-o", "frame_%04d.png", "--frames", "6",
                  "--size", "800x600", "--backend", "soft"], scene_folder, names,
                 _image_complete((800, 600)), writing=re.compile(r"\.frame_0003\.png\..+\.tmp"))


def test_a_killed_scene_writer_leaves_no_partial_scene(tmp_path):
    pytest.importorskip("engine.io.scene_write")
    groups = "".join(f"<group><transform><translate x='{i}'/><rotate time='{i + 1}' y='1'/>"
                     f"</transform><models><model file='m{i % 7}.3d' name='n{i}'/></models>"
                     "</group>" for i in range(10000))
    (tmp_path / "big.xml").write_text(f"<world><window width='8' height='8'/>{groups}</world>")
    script = ("from engine.io.scene_xml import read_scene; from engine.io.scene_write import "
              "write_scene; write_scene(read_scene('big.xml'), 'copy.xml')")

    def complete(path):
        assert len(read_scene(path).groups) == 10000

    _check_kills(["-c", script], tmp_path, ["copy.xml"], complete,
                 old=b"<world/>")
