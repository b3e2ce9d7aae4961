"""The generator command line: the original's argument orders, help, and bad input."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from engine.io import read_obj
from generator.cli import main

COMMANDS = {
    "plane": ["2", "3"],
    "box": ["2", "3"],
    "sphere": ["1", "10", "10"],
    "cone": ["1", "2", "4", "3"],
    "cylinder": ["1", "2", "8", "2"],
    "torus": ["1", "0.3", "8", "6"],
    "mobiusStrip": ["3", "1", "1", "16", "4"],
    "kleinBottle": ["1", "8", "8"],
    "gear": ["2.5", "1", "1", "1", "10", "2"],
    "ring": ["1", "2", "16"],
}


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_primitive_writes_a_readable_model(tmp_path, capsys, name):
    out = tmp_path / f"{name}.3d"
    code, stdout, err = run(capsys, name, *COMMANDS[name], str(out))
    assert code == 0, err
    assert stdout.startswith(f"wrote {out}")
    assert out.read_text().split("\n", 1)[0] == f"# {name} {' '.join(COMMANDS[name])}"
    mesh = read_obj(out)
    assert mesh.triangle_count > 0 and mesh.normals is not None and mesh.texcoords is not None


def test_multi_textured_word_and_patch(tmp_path, capsys, teapot):
    assert run(capsys, "box", "1", "2", "multi-textured", str(tmp_path / "b.3d"))[0] == 0
    assert run(capsys, "cylinder", "1", "2", "8", "2", "multi-textured", str(tmp_path / "c.3d"))[0] == 0
    code, _, err = run(capsys, "patch", str(teapot), "4", str(tmp_path / "t.3d"))
    assert code == 0, err
    assert read_obj(tmp_path / "t.3d").triangle_count == 32 * 2 * 16


def test_uv_original_writes_the_original_layout_and_says_so_in_the_header(tmp_path, capsys):
    from generator.registry import default_registry

    code, _, err = run(capsys, "box", "2", "1", str(tmp_path / "b.3d"), "--uv", "original")
    assert code == 0, err
    assert (tmp_path / "b.3d").read_text().split("\n", 1)[0] == "# box 2 1 --uv original"
    original = default_registry().get("box")(length=2.0, divisions=1, uv="original")
    written = read_obj(tmp_path / "b.3d")
    assert abs(written.texcoords - original.texcoords).max() < 1e-6
    # The default is the readable layout; a primitive with one layout writes it under either name.
    assert run(capsys, "box", "2", "1", str(tmp_path / "r.3d"), "--uv=readable")[0] == 0
    assert abs(read_obj(tmp_path / "r.3d").texcoords - written.texcoords).max() > 0.5
    assert run(capsys, "sphere", "1", "8", "4", str(tmp_path / "s.3d"), "--uv", "original")[0] == 0
    assert (tmp_path / "s.3d").read_text().startswith("# sphere 1 8 4\n")


def test_list_and_help(capsys):
    code, out, _ = run(capsys, "list")
    assert code == 0
    for name in [*COMMANDS, "patch"]:
        assert f"\n{name}\n" in f"\n{out}" and f"generator {name} " in out
    assert "[plugin plugins.ring:ring]" in out  # the in-repo plugin comes through entry points
    code, out, _ = run(capsys, "--help")
    assert code == 0 and "generator gear MAJOR MINOR TOOTH-HEIGHT HEIGHT TEETH STACKS OUTPUT" in out
    code, out, _ = run(capsys, "sphere", "--help")
    assert code == 0 and "usage: generator sphere RADIUS SLICES STACKS OUTPUT" in out
    assert "stacks: " not in out and "(int >= 2)" in out


@pytest.mark.parametrize(
    "argv, message",
    [
        ([], "usage: generator"),
        (["sphere", "1", "10", "out.3d"], "sphere takes 3 arguments before the output file"),
        (["sphere", "1", "ten", "10", "out.3d"], "slices must be an integer, got 'ten'"),
        (["sphere", "1", "10.5", "10", "out.3d"], "slices must be an integer"),
        (["sphere", "nan", "10", "10", "out.3d"], "radius must be a finite number"),
        (["sphere", "inf", "10", "10", "out.3d"], "radius must be a finite number"),
        (["sphere", "-1", "10", "10", "out.3d"], "radius must be > 0, got -1"),
        (["sphere", "1", "0", "10", "out.3d"], "slices must be >= 3, got 0"),
        (["plane", "2", "0", "out.3d"], "divisions must be >= 1, got 0"),
        (["box", "1", "2", "multitextured", "out.3d"], "unknown option 'multitextured'"),
        (["shpere", "1", "10", "10", "out.3d"], "did you mean 'sphere'?"),
        (["Sphere", "1", "10", "10", "out.3d"], "did you mean 'sphere'?"),
        (["gear", "1", "2", "0.5", "1", "8", "1", "out.3d"], "minor radius (2) must be smaller"),
        (["patch", "missing.patch", "4", "out.3d"], "missing.patch: cannot read patch file"),
        (["sphere", "1", "10", "10", "/no/such/dir/out.3d"], "folder /no/such/dir does not exist"),
        (["sphere", "1", "100000", "100000", "out.3d"], "use --force"),
        (["sphere", "1", "10", "10", "out.3d", "--digits", "0"], "--digits takes an integer"),
        (["box", "1", "2", "out.3d", "--uv", "mirrored"], "--uv takes readable or original, "
                                                         "got 'mirrored'"),
        (["box", "1", "2", "out.3d", "--uv"], "--uv takes readable or original, got ''"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert message in err
    if argv:
        assert err.count("\n") == 1 and err.startswith("generator: ")
    assert not (tmp_path / "out.3d").exists()
    assert list(tmp_path.iterdir()) == []  # no temporary file left either


def test_malformed_patch_names_file_and_line(tmp_path, capsys):
    bad = tmp_path / "bad.patch"
    bad.write_text("1\n0, 1, 2\n")
    code, _, err = run(capsys, "patch", str(bad), "4", str(tmp_path / "o.3d"))
    assert code == 2 and f"{bad}:2:" in err and not (tmp_path / "o.3d").exists()


def test_budget_message_carries_the_estimate(tmp_path, capsys):
    code, _, err = run(capsys, "sphere", "1", "100000", "100000", str(tmp_path / "o.3d"))
    vertices = 99_999 * 100_001 + 2 * 100_000
    assert code == 2 and f"{vertices:,} vertices" in err and "TiB of memory" in err


def test_output_directory_and_existing_file_left_intact_on_error(tmp_path, capsys):
    target = tmp_path / "keep.3d"
    target.write_text("old")
    assert run(capsys, "sphere", "1", "x", "10", str(target))[0] == 2
    assert target.read_text() == "old"
    assert run(capsys, "sphere", "1", "10", "10", str(tmp_path))[0] == 2  # a directory


def test_console_script_no_traceback_and_kill_leaves_no_partial_file(tmp_path):
    """As a real process: bad input is one stderr line; a kill mid-write leaves the old file."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    bad = subprocess.run([sys.executable, "-m", "generator.cli", "torus", "1", "x", "8", "8", "o.3d"],
                         cwd=tmp_path, capture_output=True, text=True, env=env, timeout=60)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and bad.stderr.count("\n") == 1

    target = tmp_path / "big.3d"
    target.write_text("previous content\n")
    proc = subprocess.Popen([sys.executable, "-m", "generator.cli", "sphere", "1", "1500", "1500",
                             str(target)], cwd=tmp_path, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(0.8)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert target.read_text() == "previous content\n"


def test_patch_budget_sees_past_leading_comments_and_special_files_are_refused(tmp_path, capsys):
    """The memory estimate reads the patch count past blank and comment lines (it used to read
    only the first line, estimate 0 and run out of memory), and /dev/zero is not read at all."""
    from generator.cli import main

    lines = ["# a comment", "", "1", ",".join(str(i) for i in range(16)), "16"]
    lines += [f"{i}, 0, {i % 4}" for i in range(16)]
    (tmp_path / "c.patch").write_text("\n".join(lines) + "\n")
    code = main(["patch", str(tmp_path / "c.patch"), "50000", str(tmp_path / "t.3d")])
    err = capsys.readouterr().err
    assert code == 2 and "would need about" in err and not (tmp_path / "t.3d").exists()
    if os.path.exists("/dev/zero"):
        code = main(["patch", "/dev/zero", "4", str(tmp_path / "o.3d")])
        assert code == 2 and "is not a regular file" in capsys.readouterr().err


def test_a_torus_whose_tube_is_wider_than_its_ring_warns_in_one_line(tmp_path, capsys):
    from generator.cli import main

    assert main(["torus", "1", "2", "8", "8", str(tmp_path / "spindle.3d")]) == 0
    err = capsys.readouterr().err
    assert err == ("warning: torus: the tube (minor radius 2) is wider than the ring (major "
                   "radius 1): the surface passes through itself\n")
    for major, minor in (("2", "1"), ("1", "1")):  # a ring torus; a horn torus only touches
        assert main(["torus", major, minor, "8", "8", str(tmp_path / "ring.3d")]) == 0
        assert capsys.readouterr().err == ""


_IMPORTED = """
import sys
from generator.cli import main
assert main(sys.argv[1:]) == 0
heavy = ("lxml", "importlib.metadata", "engine.io.scene_xml", "engine.io.obj_read",
         "engine.io.patch_file", "ctypes.util", "moderngl", "PIL")
print(" ".join(name for name in heavy if name in sys.modules))
"""


def test_a_built_in_primitive_imports_only_what_it_needs(tmp_path):
    """Start-up (issue 16, part 5): ``generator plane`` loads neither the scene reader (lxml),
    nor the plugin entry points, nor the model reader; a plugin's name still finds it."""
    done = subprocess.run([sys.executable, "-c", _IMPORTED, "plane", "1", "1",
                           str(tmp_path / "p.3d")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split("\n")[-2] == ""  # the last line: no heavy module was imported
    done = subprocess.run([sys.executable, "-c", _IMPORTED, "ring", "1", "2", "8",
                           str(tmp_path / "r.3d")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "importlib.metadata" in done.stdout.split("\n")[-2]


#: The generator's own peak: VmHWM, not ru_maxrss, which a child inherits from the process it
#: was forked from (under pytest, a parent bigger than any model: every peak read the same)
_PEAK = ("import sys; from generator.cli import main; code = main(sys.argv[1:]); "
         "hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')][0]; "
         "print(int(hwm.split()[1]) * 1024, file=sys.stderr); sys.exit(code)")


def _peak(tmp_path, *words) -> tuple[int, int]:
    out = tmp_path / "m.3d"
    done = subprocess.run([sys.executable, "-c", _PEAK, *words, str(out)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    size = out.stat().st_size
    out.unlink()
    return int(done.stderr.strip().splitlines()[-1]), size


@pytest.mark.parametrize("words, limit", [(("sphere", "1", "400", "400"), 0.93),
                                          (("torus", "1", "0.3", "400", "400"), 0.93),
                                          (("box", "2", "240"), 0.9),
                                          (("cone", "1", "2", "400", "400"), 0.93),
                                          (("cylinder", "1", "2", "640", "240"), 0.93),
                                          (("mobiusStrip", "1", "0.5", "1", "560", "140"),
                                           0.9),
                                          (("kleinBottle", "1", "280", "280"), 0.9),
                                          (("patch", "teapot", "100"), 0.9)])
def test_a_big_model_needs_less_memory_than_its_file(tmp_path, words, limit):
    """Issue 16, part 5: what the generator holds beyond the interpreter (its peak less that of
    ``generator plane 1 1``) stays under the file it writes -- the mesh is built in place,
    never joined from copies, and the writer frees the vertex arrays before it makes the
    faces' text: 0.85-0.88 of these ~30 MiB files here, where holding the arrays to the end
    took 0.95-1.07 (this test read ru_maxrss before, inherited from pytest: it measured
    nothing).  The two-sided surfaces build their first layer in a function of its own, whose
    dual numbers are gone before the layers are doubled: 0.72-0.75 when written, 0.84-0.85
    on this machine later (the commit that made them measures the same now: the machine, not
    the code), where holding them took 1.17-1.29.  The teapot's patches are evaluated a block
    at a time into the mesh's arrays: 0.80 of the 60 MiB file of tessellation 100 (0.87 of
    the 38 MiB of 80), where the whole derivative grids and a tiled copy of the texcoords took
    1.05-1.07."""
    baseline, _ = _peak(tmp_path, "plane", "1", "1")
    peak, size = _peak(tmp_path, *words)
    assert size > 20 * 2**20
    assert peak - baseline <= limit * size
