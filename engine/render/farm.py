"""Rendering many frames at once: worker processes on this machine, or a Dask cluster.

Frames are pure functions of t (``RenderOptions.progressive`` is off outside the window), so a
frame drawn in any worker is the frame ``--workers 1`` draws, byte for byte.  The pieces:

- :class:`SceneJob`: what a worker needs to draw frames of one scene (the scene file, its
  ``--assets`` folders, size, options, backend, and the format frames come back in);
- :func:`render_times`: a worker's task, a few frames of a job; each worker loads a scene once
  and keeps it, with its backend, for every later task of the same scene;
- :class:`LocalFarm`: ``K`` worker processes (``spawn``: a clean interpreter, no GL context
  or thread inherited), which load the scene while the parent loads its own copy;
- ``engine.render.cluster.ClusterFarm``: the same interface over a Dask cluster.

A farm's :meth:`~LocalFarm.run` takes (function, args) tasks and yields ``(index, result)`` as
tasks finish, keeping at most a few tasks per worker in flight (results are held only until the
caller has placed them).  Ctrl-C or SIGTERM in the parent ends every worker at once: the workers
ignore SIGINT (the terminal sends it to the whole process group) and are terminated by the
parent, whose atomic outputs then leave nothing behind.
"""

from __future__ import annotations

import atexit
import contextlib
import logging
import os
import signal
import threading
import time
from dataclasses import dataclass

from engine.core import interrupts
from engine.core.cores import machine_cores
from engine.core.errors import BackendError, EngineError
from engine.core.frame import RenderOptions
from engine.core.memory import skip_final_collection

#: Tasks in flight per worker: enough that none idles between tasks, few enough that finished
#: frames waiting for an earlier one stay few.
IN_FLIGHT_PER_WORKER = 2


@dataclass(frozen=True)
class SceneJob:
    """Frames of one scene as a worker draws them.  ``encode``: the Pillow format each frame
    comes back in as bytes (``"PNG"`` for frame files), or None for the (h, w, 3) uint8 array
    (an animation, an image to compare)."""

    scene: str
    assets: tuple[str, ...] = ()
    size: tuple[int, int] | None = None
    options: RenderOptions | None = None
    backend: str = "soft"
    encode: str | None = None

    @property
    def source(self) -> tuple:
        """What identifies the loaded scene a worker keeps."""
        return (self.scene, self.assets)


#: The soft backend's threads per process (engine/backends/soft/backend.py reads it).
SOFT_THREADS = "CGENGINE_SOFT_THREADS"


def default_workers(frames: int) -> int:
    """``--workers``' default: every core, but no more workers than frames."""
    return max(1, min(machine_cores(), frames))


def chunks(count: int, workers: int, most: int = 4) -> list[range]:
    """Frame indices 0..count-1 in consecutive runs: at most ``most`` frames each (a task's
    round trip is small next to a frame), at least ``workers * IN_FLIGHT_PER_WORKER`` runs
    where there are that many frames, and the last ``workers * IN_FLIGHT_PER_WORKER`` runs'
    worth of frames one a run: a worker holds its tasks in flight, so at the end one that has
    two runs of four frames queued kept the others idle for the length of seven frames (0.7 s
    of a 120-frame farm's 7 s here); single frames end the workers within about one."""
    size = max(1, min(most, count // max(1, workers * IN_FLIGHT_PER_WORKER)))
    tail = min(count, workers * IN_FLIGHT_PER_WORKER * size) if size > 1 else 0
    head = count - tail
    return ([range(start, min(start + size, head)) for start in range(0, head, size)]
            + [range(i, i + 1) for i in range(head, count)])


# --- the worker side ---------------------------------------------------------------------------

#: (scene source) -> loaded Scene, per thread (a Dask worker may run several tasks at once)
_kept = threading.local()


def _scene(job: SceneJob):
    """The worker's Scene for ``job``, loaded on first use; another scene replaces it (and its
    backends), so a worker of ``engine check`` holds one scene at a time."""
    from engine.ecs.scene import load_scene

    held = getattr(_kept, "held", None)
    if held is not None and held[0] == job.source:
        return held[1]
    if held is not None:
        held[1].close()
        _kept.held = None
    scene = load_scene(job.scene, assets=list(job.assets) or None)
    _kept.held = (job.source, scene)
    return scene


def forget() -> None:
    """Close and drop this thread's kept scene (a caller drawing in its own process, whose
    files may change before its next call)."""
    held = getattr(_kept, "held", None)
    _kept.held = None
    if held is not None:
        held[1].close()


def render_times(job: SceneJob, times: list[float]) -> list:
    """The frames of ``job`` at ``times``: arrays, or encoded bytes with ``job.encode``."""
    from engine.render.offscreen import encoded, render

    scene = _scene(job)
    out = []
    for t in times:
        rgb = render(scene, t, job.size, job.options, job.backend)
        out.append(rgb if job.encode is None else encoded(rgb, job.encode))
    return out


#: Linux's prctl option that signals a process when the one that started it dies.
_PR_SET_PDEATHSIG = 1


def _die_with(parent: int) -> None:
    """End this worker when ``parent`` dies, even by SIGKILL (nothing of it runs then): each
    worker holds the task queue's write end too, so none would ever see it close.  Linux's
    parent-death signal where there is one, else a thread that watches the parent."""
    from engine.core.memory import _libc

    libc = _libc()
    prctl = getattr(libc, "prctl", None) if libc is not None else None
    if prctl is None or prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
        def watch():
            while os.getppid() == parent:
                time.sleep(0.5)
            os._exit(1)

        threading.Thread(target=watch, daemon=True, name="parent-watch").start()
    if os.getppid() != parent:  # it died before the signal was armed
        os._exit(1)


def preload(job: SceneJob | None, parent: int | None = None) -> None:
    """A local worker's start: die with the parent, ignore Ctrl-C (the parent decides), print
    no warning (the parent printed the scene's; ``engine check`` collects its own), and load
    the scene while the parent loads its own."""
    if parent is not None:
        _die_with(parent)
    atexit.register(skip_final_collection)  # the parent waits for its workers' exit
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    logging.getLogger().addHandler(logging.NullHandler())  # instead of Python's last resort
    if job is not None:
        with contextlib.suppress(EngineError):  # the parent's own load reports it, once
            _scene(job)


def load_only(job: SceneJob) -> None:
    """A task that only loads (and keeps) ``job``'s scene: a cluster worker's head start."""
    with contextlib.suppress(EngineError):  # the client's own load reports it, once
        _scene(job)


def _ready() -> bool:
    return True


# --- the parent side ---------------------------------------------------------------------------


class LocalFarm:
    """``workers`` drawing at once on this machine: this process and ``workers - 1`` spawned
    ones (so ``--workers 2`` on two cores loads the scene twice, not three times, and no core
    waits).  ``preload_job``: a job whose scene each spawned worker loads as it starts.  Use as
    a context manager; leaving it by an exception (Ctrl-C included) terminates the workers at
    once."""

    def __init__(self, workers: int, preload_job: SceneJob | None = None):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        if workers < 2:
            raise ValueError(f"a farm has at least 2 workers, got {workers}")
        self.workers = workers
        spawned = workers - 1
        # the cores are shared out: the soft rasterizer's threads per worker (the workers
        # inherit it), unless the user chose
        self._threads = os.environ.get(SOFT_THREADS)
        if self._threads is None:
            os.environ[SOFT_THREADS] = str(max(1, machine_cores() // workers))
        self._pool = ProcessPoolExecutor(spawned, mp_context=multiprocessing.get_context("spawn"),
                                         initializer=preload,
                                         initargs=(preload_job, os.getpid()))
        for _ in range(spawned):  # start them all now: each loads the scene meanwhile
            self._pool.submit(_ready)

    def __enter__(self):
        return self

    def __exit__(self, kind, value, trace):
        try:
            if kind is None:
                self._pool.shutdown(wait=True)
            else:
                self.terminate()
        finally:
            if self._threads is None:
                os.environ.pop(SOFT_THREADS, None)
        return False

    def terminate(self) -> None:
        """End every worker now (a frame being drawn is abandoned) and wait for them."""
        processes = list(getattr(self._pool, "_processes", {}).values())  # no public handle
        for process in processes:
            with contextlib.suppress(Exception):
                process.terminate()
        self._pool.shutdown(wait=True, cancel_futures=True)
        for process in processes:
            process.join(timeout=5)

    def task(self, fn, job: SceneJob, *args, desc=None) -> tuple:
        """The task that runs ``fn(job, *args)`` in a worker (the files are all here; ``desc``,
        the scene's description when the caller has it, is for a cluster's shipping)."""
        return (fn, job, *args)

    def run(self, tasks):
        """Yield ``(index, result)`` of each ``(function, *args)`` task as it finishes.  The
        spawned workers keep IN_FLIGHT_PER_WORKER tasks each; this process takes the next task
        itself whenever none of theirs is done."""
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        pending, waiting = {}, iter(enumerate(tasks))
        limit = (self.workers - 1) * IN_FLIGHT_PER_WORKER
        try:
            while True:
                interrupts.check()  # a Ctrl-C or SIGTERM Python dropped (engine.core.interrupts)
                while len(pending) < limit:
                    item = next(waiting, None)
                    if item is None:
                        break
                    index, (fn, *args) = item
                    pending[self._pool.submit(fn, *args)] = index
                done = [future for future in pending if future.done()]
                if not done:
                    mine = next(waiting, None)
                    if mine is not None:
                        index, (fn, *args) = mine
                        yield index, fn(*args)
                        continue
                    if not pending:
                        return
                    done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    yield pending.pop(future), future.result()
        except BrokenProcessPool:
            raise BackendError("a render worker died (out of memory, or killed); rerun with "
                               "fewer --workers") from None


def ordered(results, count: int, progress=None, per_task=None):
    """The results of a farm's ``run`` in task order (tasks done early wait for the ones before);
    ``progress(done, total)`` after each task with the frames finished so far (``per_task``:
    how many frames each task is; 1 by default)."""
    held, upto, finished = {}, 0, 0
    total = sum(per_task) if per_task is not None else count
    for index, result in results:
        held[index] = result
        finished += per_task[index] if per_task is not None else 1
        if progress is not None:
            progress(finished, total)
        while upto in held:
            yield held.pop(upto)
            upto += 1


def frame_images(job: SceneJob, times: list[float], farm, progress=None, scene=None):
    """Each frame of ``job`` at ``times``, in order, drawn by ``farm``'s workers.  ``scene``:
    the job's scene, loaded here already: the tasks this process takes draw with it (and a
    cluster ships the files its description names)."""
    runs = chunks(len(times), farm.workers)
    desc = scene.desc if scene is not None else None
    tasks = [farm.task(render_times, job, [times[i] for i in run], desc=desc) for run in runs]
    if scene is not None:
        _kept.held = (job.source, scene)
    try:
        for frames in ordered(farm.run(tasks), len(runs), progress, [len(r) for r in runs]):
            yield from frames
    finally:
        if scene is not None and getattr(_kept, "held", (None, None))[1] is scene:
            _kept.held = None  # the caller's scene, not ours to keep
