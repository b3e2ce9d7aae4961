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
