"""``engine render --frames N --workers K``: frames drawn in worker processes.

The output must be the bytes ``--workers 1`` writes (animations and frame files, soft and gl),
the progress must count finished frames, and Ctrl-C, SIGTERM or a dying worker must end every
process and leave no file behind.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from engine.cli import main
from engine.ecs.scene import load_scene
from engine.render.farm import (IN_FLIGHT_PER_WORKER, LocalFarm, chunks, default_workers,
                                 machine_cores)
from engine.render.offscreen import render_animation

ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))


@pytest.fixture
def animation(examples) -> Path:
    """A scene whose frames all differ: its models turn and move."""
    return examples / "animation.xml"


def _render(animation, tmp_path, name, *extra) -> bytes:
    out = tmp_path / name
    assert main(["render", str(animation), "-o", str(out), "--frames", "6", "--size", "64x48",
                 *extra]) == 0
    return out.read_bytes()


@pytest.mark.parametrize("backend", ["soft", "gl"])
def test_workers_write_the_bytes_of_one_worker(animation, tmp_path, backend):
    one = _render(animation, tmp_path, "one.webp", "--backend", backend, "--workers", "1")
    two = _render(animation, tmp_path, "two.webp", "--backend", backend, "--workers", "2")
    assert one == two and len(one) > 1000


def test_frame_files_from_workers_are_the_same_files(animation, tmp_path, capsys):
    for k in ("1", "3"):
        (tmp_path / k).mkdir()
        assert main(["render", str(animation), "-o", str(tmp_path / k / "f_%02d.png"),
                     "--frames", "7", "--size", "48x36", "--backend", "soft", "--workers",
                     k]) == 0
    assert "3 workers" in capsys.readouterr().out
    names = sorted(p.name for p in (tmp_path / "1").iterdir())
    assert names == [f"f_{i:02d}.png" for i in range(7)]  # nothing hidden left either
    assert names == sorted(p.name for p in (tmp_path / "3").iterdir())
    for name in names:
        assert (tmp_path / "1" / name).read_bytes() == (tmp_path / "3" / name).read_bytes()
    # and the frames differ from one another: the animation moves
    assert (tmp_path / "1" / names[0]).read_bytes() != (tmp_path / "1" / names[-1]).read_bytes()


def test_progress_counts_finished_frames(animation, tmp_path):
    scene = load_scene(animation)
    seen = []
    with LocalFarm(2) as farm:
        render_animation(scene, tmp_path / "a.gif", 9, 10.0, size=(32, 24), backend="soft",
                         progress=lambda i, n: seen.append((i, n)), farm=farm)
    done = [i for i, _ in seen]
    assert done == sorted(done) and done[-1] == 9 and {n for _, n in seen} == {9}
    assert len(done) == len(chunks(9, 2))  # one call per finished task of frames


def test_chunks_cover_every_frame_once_in_order():
    for count in (1, 2, 5, 17, 120, 601):
        for workers in (1, 2, 8):
            runs = chunks(count, workers)
            assert [i for r in runs for i in r] == list(range(count))
            assert max(len(r) for r in runs) <= 4
            if count >= 8 * workers:
                assert len(runs) >= 2 * workers
                # the end in single frames: no worker left with runs queued while others idle
                tail = runs[-IN_FLIGHT_PER_WORKER * workers:]
                assert all(len(r) == 1 for r in tail), (count, workers)
    assert default_workers(1) == 1 and default_workers(10**6) == machine_cores()


def test_workers_and_cluster_together_is_a_usage_error(animation, tmp_path, capsys):
    assert main(["render", str(animation), "-o", str(tmp_path / "a.gif"), "--frames", "3",
                 "--workers", "2", "--cluster", "tcp://127.0.0.1:1"]) == 2
    assert "--workers is for this machine" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_a_broken_scene_is_one_line_with_workers(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<world><group><models><model file='nowhere.3d'/></models></group>"
                   "</world>\n<extra/>")
    proc = subprocess.run([sys.executable, "-m", "engine.cli", "render", str(bad), "-o",
                           str(tmp_path / "a.gif"), "--frames", "4", "--workers", "2"],
                          env=ENV, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "bad.xml:" in lines[0], proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.xml"]


def _stat(pid) -> list[str] | None:
    """The fields of /proc/PID/stat after the command name (state first), None when gone."""
    try:
        return Path("/proc", str(pid), "stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None


def _group(pgid: int) -> list[int]:
    """The live processes of process group ``pgid`` (zombies are dead)."""
    alive = []
    for entry in os.listdir("/proc"):
        fields = _stat(entry) if entry.isdigit() else None
        if fields is not None and int(fields[2]) == pgid and fields[0] != "Z":
            alive.append(int(entry))
    return alive


def _start_long_render(animation, tmp_path) -> subprocess.Popen:
    """A render that takes minutes, its workers drawing: three, the parent and two spawned
    ones (tasks of four frames of about half a second each: a worker left to finish its task
    would keep the parent seconds)."""
    proc = subprocess.Popen([sys.executable, "-m", "engine.cli", "render", str(animation),
                             "-o", str(tmp_path / "f_%05d.png"), "--frames", "5000", "--size",
                             "2560x1920", "--backend", "soft", "--workers", "3"],
                            env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 90
    while len(_workers_of(proc.pid)) < 2 and time.monotonic() < deadline:
        time.sleep(0.1)
    assert len(_workers_of(proc.pid)) == 2, "the workers did not start"
    time.sleep(3)  # into the frames
    assert proc.poll() is None
    return proc


def _workers_of(pid: int) -> list[int]:
    out = []
    for child in _group(pid):
        try:
            cmdline = Path("/proc", str(child), "cmdline").read_bytes()
        except OSError:
            continue
        if b"spawn_main" in cmdline:
            out.append(child)
    return out


def _gone(pgid: int, timeout: float = 2) -> bool:
    deadline = time.monotonic() + timeout
    while _group(pgid) and time.monotonic() < deadline:
        time.sleep(0.1)
    return not _group(pgid)


@pytest.mark.parametrize("how", ["ctrl-c", "sigterm"])
def test_an_interrupt_ends_every_worker_and_leaves_nothing(animation, tmp_path, how):
    proc = _start_long_render(animation, tmp_path)
    start = time.monotonic()
    if how == "ctrl-c":
        os.killpg(proc.pid, signal.SIGINT)  # the terminal signals the whole group
    else:
        proc.send_signal(signal.SIGTERM)    # a kill names the parent alone
    _, err = proc.communicate(timeout=60)
    assert time.monotonic() - start < 1.2, "the workers were left to finish their frames"
    assert proc.returncode == (130 if how == "ctrl-c" else 143)
    assert err.strip().splitlines()[-1] == ("engine: interrupted" if how == "ctrl-c"
                                            else "engine: terminated"), err
    assert "Traceback" not in err
    assert _gone(proc.pid), "worker processes were left running"
    assert not list(tmp_path.iterdir())


def test_a_worker_killed_mid_run_is_one_line_and_nothing_left(animation, tmp_path):
    proc = _start_long_render(animation, tmp_path)
    os.kill(_workers_of(proc.pid)[0], signal.SIGKILL)  # what the kernel's OOM killer does
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and "a render worker died" in err and "Traceback" not in err
    assert _gone(proc.pid)
    assert not list(tmp_path.iterdir())


def test_workers_die_with_a_killed_parent(animation, tmp_path):
    """SIGKILL runs nothing of the parent: the workers must notice by themselves."""
    proc = _start_long_render(animation, tmp_path)
    workers = _workers_of(proc.pid)
    proc.kill()
    proc.wait(timeout=30)
    deadline = time.monotonic() + 5
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [w for w in workers if _alive(w)]


def _alive(pid: int) -> bool:
    fields = _stat(pid)
    return fields is not None and fields[0] != "Z"


_FROZEN_AT_EXIT = ("import atexit, sys\n"
                   "import engine.core.memory as memory\n"
                   "skip, called = memory.skip_final_collection, []\n"
                   "memory.skip_final_collection = lambda: (called.append(1), skip())\n"
                   "atexit.register(lambda: print('frozen', bool(called)))\n"
                   "from engine.cli import entry, main\n"
                   "from engine.render.farm import preload\n"
                   "{call}\n")


@pytest.mark.parametrize("call, frozen", [
    ("sys.argv = ['engine', 'render', sys.argv[1], '-o', sys.argv[2], '--size', '32x24']; "
     "entry()", True),  # the program: no final collection
    ("sys.argv = ['engine', 'render', sys.argv[1], '-o', sys.argv[2], '--size', '32x24']; "
     "main()", False),  # a caller of main(), even one that reads sys.argv
    ("preload(None)", True),  # a farm's worker
])
def test_a_finished_process_skips_the_final_collection(animation, tmp_path, call, frozen):
    """The interpreter's last garbage collection walks every object of the loaded scenes (0.2-0.4
    s for the solar system, and the farm's parent waited for each worker's): the program and
    the farm's workers freeze the heap before they exit, a caller of main() is left alone."""
    proc = subprocess.run([sys.executable, "-c", _FROZEN_AT_EXIT.format(call=call),
                           str(animation), str(tmp_path / "a.png")],
                          env=ENV, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split()[-1] == str(frozen), proc.stdout
