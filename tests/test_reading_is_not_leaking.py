"""A scene is not a way to read files: a model path naming a file that is not a model
(/etc/passwd, a 0600 secrets file, /proc/self/environ) is an error that quotes nothing of it, a
model's unsupported lines are counted, not quoted, and every message is printable: no control
character or terminal escape from a path or a file reaches the terminal."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path), SECRET_TOKEN="hunter2-env")


def validate(folder, scene_text: str, *extra: str) -> subprocess.CompletedProcess:
    (folder / "s.xml").write_text(scene_text)
    return subprocess.run([sys.executable, "-m", "engine.cli", "validate", "s.xml", *extra],
                          cwd=folder, env=ENV, capture_output=True, text=True, timeout=60)


def model_scene(path: str) -> str:
    return f"<world><group><models><model file='{path}'/></models></group></world>"


@pytest.mark.parametrize("which", ["/etc/passwd", "secrets", "/proc/self/environ"])
def test_a_file_that_is_not_a_model_is_an_error_quoting_nothing(tmp_path, which):
    if which == "secrets":
        secret = tmp_path / "secrets"
        secret.write_text("password = hunter2\napi_key: hunter2-key\n")
        secret.chmod(0o600)
        which = str(secret)
    if not os.path.exists(which):
        pytest.skip(f"{which} is not on this system")
    done = validate(tmp_path, model_scene(which))
    assert done.returncode == 2
    assert done.stderr.strip().splitlines()[-1].endswith(
        "not a model file (no line is an OBJ statement such as 'v' or 'f')")
    warnings = [w for w in done.stderr.splitlines() if w.startswith("warning")]
    assert all("no <window>" in w or "no <camera>" in w for w in warnings), warnings
    for leaked in ("root:", "hunter2", "PATH="):
        assert leaked not in done.stderr + done.stdout


def test_unsupported_lines_are_counted_never_quoted(tmp_path):
    (tmp_path / "m.3d").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nvp 0.5\n"
                                   "password = hunter2\nhunter2 again\nf 1 2 3\n")
    done = validate(tmp_path, model_scene("m.3d"))
    assert done.returncode == 0, done.stderr
    assert "m.3d:4: ignored unsupported OBJ statements: l, vp" in done.stderr
    assert "m.3d:6: ignored 2 lines that are not OBJ statements" in done.stderr
    assert "hunter2" not in done.stderr


def test_no_control_character_reaches_the_terminal(tmp_path):
    """Paths from the command line and names from files, with ESC, a bidi override and a C1
    NEL in them, come out as escapes."""
    evil = "a\x1b[2Jb\u202e\x85.xml"
    done = subprocess.run([sys.executable, "-m", "engine.cli", "validate", evil], cwd=tmp_path,
                          env=ENV, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert "a\\x1b[2Jb\\u202e\\x85.xml" in done.stderr
    done = validate(tmp_path, model_scene("x&#x202E;y&#x9b;.3d"))  # RLO, and C1's CSI
    assert done.returncode == 0  # a missing model: a warning, the model skipped
    assert "file 'x\\u202ey\\x9b.3d' not found" in done.stderr
    for stream in (done.stderr, done.stdout):
        assert not any(c in stream for c in "\x1b\u202e\x9b")
