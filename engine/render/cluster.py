"""Rendering on a Dask cluster (``--cluster tcp://HOST:PORT``; the ``[cluster]`` extra).

No shared file system is assumed: the client reads a scene's XML (includes too) and finds every
model and texture it names, exactly as loading would, and ships those files to the workers as
one *bundle* (scattered to every worker, so a lost worker loses no copy).  A worker unpacks a
bundle once, into a private folder that recreates each file at its absolute path, and loads the
scene from there; absolute paths the scene names are looked up under that folder too
(``engine.io.inputs.rooted_at``).  Every relative lookup -- beside the including file, then in
each ``--assets`` folder -- therefore finds the file it found on the client.

Frames come back to the client, which writes them (atomically).  Dask reruns the tasks of a
worker that is lost, so the output is complete and the same as ``--workers 1``; ``run`` keeps a
few tasks per worker in flight and yields results as they finish, like ``LocalFarm.run``.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import tempfile
import threading
from dataclasses import replace
from pathlib import Path

from engine.core.errors import BackendError, EngineError, UsageError
from engine.render.farm import IN_FLIGHT_PER_WORKER, SceneJob

#: Seconds to wait for the scheduler before giving up with a one-line error.
CONNECT_TIMEOUT = 10


def scene_files(scene: str, assets: tuple[str, ...] = (), desc=None) -> list[str]:
    """Every file loading ``scene`` reads: its XML files, then each model and texture found as
    loading finds them (what cannot be found is left out: the worker reports it as here).
    ``desc``: the scene's description when read already.  Raises FormatError for XML that
    does not parse."""
    from engine.io.assets import AssetCache
    from engine.io.scene_xml import read_scene

    if desc is None:
        desc = read_scene(scene, assets=[Path(a) for a in assets] or None)
    cache = AssetCache([Path(a) for a in assets])
    files = [os.path.abspath(f) for f in desc.files]
    stack = list(desc.groups)
    while stack:
        group = stack.pop()
        stack.extend(group.children)
        for model in group.models:
            for ref in (model.file, model.texture):
                if ref is None:
                    continue
                try:
                    files.append(os.path.abspath(cache._resolve(ref)[0]))
                except EngineError:
                    continue
    return list(dict.fromkeys(files))


def bundle(scene: str, assets: tuple[str, ...] = (), desc=None) -> dict:
    """``{"digest": ..., "files": {absolute path: bytes}}`` of what ``scene`` reads."""
    files = {}
    for path in scene_files(scene, assets, desc):
        try:
            files[path] = Path(path).read_bytes()
        except OSError as exc:
            raise UsageError(f"cannot ship {path} to the cluster: {exc.strerror}") from None
    digest = hashlib.sha256()
    for path, data in sorted(files.items()):
        digest.update(os.fsencode(path) + b"\0" + hashlib.sha256(data).digest())
    return {"digest": digest.hexdigest(), "files": files}


# --- the worker side ---------------------------------------------------------------------------

_unpacked: dict[str, str] = {}   # digest -> the folder this worker process unpacked it into
_unpacking = threading.Lock()


def _remove_all() -> None:
    for folder in _unpacked.values():
        shutil.rmtree(folder, ignore_errors=True)


atexit.register(_remove_all)


def unpack(shipped: dict) -> str:
    """The folder holding ``shipped``'s files (each at root + its absolute path), made once."""
    with _unpacking:
        root = _unpacked.get(shipped["digest"])
        if root is None:
            root = tempfile.mkdtemp(prefix="engine-scene-")
            for path, data in shipped["files"].items():
                target = Path(root, path.lstrip(os.sep))
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(data)
            _unpacked[shipped["digest"]] = root
        return root


def on_worker(shipped: dict, fn, job: SceneJob, *args):
    """``fn(job, *args)`` with the job's files found in ``shipped``, unpacked here."""
    import logging

    from engine.io.inputs import rooted, rooted_at

    logger = logging.getLogger("engine")  # the client printed the scene's warnings already
    quiet, propagate, logger.propagate = logging.NullHandler(), logger.propagate, False
    logger.addHandler(quiet)
    try:
        root = unpack(shipped)
        with rooted_at(root):
            local = replace(job, scene=rooted(job.scene),
                            assets=tuple(rooted(a) for a in job.assets))
            return fn(local, *args)
    finally:
        logger.removeHandler(quiet)
        logger.propagate = propagate


# --- the client side ---------------------------------------------------------------------------


class ClusterFarm:
    """The workers of the Dask scheduler at ``address``, with the interface of LocalFarm."""

    def __init__(self, address: str, client=None):
        try:
            from distributed import Client
        except ImportError:
            raise UsageError("--cluster needs Dask distributed: pip install "
                             "'cg-scene-engine[cluster]'") from None
        try:
            self.client = client or Client(address, timeout=CONNECT_TIMEOUT,
                                           set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise UsageError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        self._own = client is None
        self.workers = max(1, sum(self.client.nthreads().values()))
        self._bundles: dict[tuple, object] = {}
        self._futures: set = set()
        self._loading: list = []  # prepare()'s tasks, held so that they are not forgotten

    def prepare(self, job: SceneJob) -> None:
        """Ship ``job``'s scene now and have every worker load it, while the client loads its
        own copy (the client reads the XML once more to find the files)."""
        from engine.render.farm import load_only

        shipped = self._shipped(job)
        for address in self.client.scheduler_info()["workers"]:
            self._loading.append(self.client.submit(on_worker, shipped, load_only, job,
                                                    workers=[address], pure=False))

    def __enter__(self):
        return self

    def __exit__(self, kind, value, trace):
        if self._futures or self._loading:  # Ctrl-C or an error: the cluster forgets the rest
            self.client.cancel(list(self._futures) + self._loading)
        if self._own:
            self.client.close()
        return False

    def _shipped(self, job: SceneJob, desc=None):
        """The scattered bundle of ``job``'s scene, shipped once per scene."""
        if job.source not in self._bundles:
            files = bundle(job.scene, job.assets, desc)
            [future] = self.client.scatter([files], broadcast=True, hash=False)
            self._bundles[job.source] = future
        return self._bundles[job.source]

    def task(self, fn, job: SceneJob, *args, desc=None) -> tuple:
        """The task that runs ``fn(job, *args)`` on a worker, with the scene's files shipped
        (found from ``desc``, the scene's description, when the caller has read it)."""
        return (on_worker, self._shipped(job, desc), fn, job, *args)

    def run(self, tasks):
        """Yield ``(index, result)`` of each ``(function, *args)`` task as it finishes."""
        from distributed import as_completed

        waiting = iter(enumerate(tasks))
        index_of = {}
        limit = self.workers * IN_FLIGHT_PER_WORKER

        def submit_more() -> list:
            more = []
            while len(self._futures) < limit:
                item = next(waiting, None)
                if item is None:
                    break
                index, (fn, *args) = item
                future = self.client.submit(fn, *args, pure=False)
                index_of[future.key] = index
                self._futures.add(future)
                more.append(future)
            return more

        first = submit_more()
        if not first:
            return
        stream = as_completed(first, loop=self.client.loop)
        for future in stream:
            self._futures.discard(future)
            try:
                result = future.result()
            except EngineError:
                raise
            except Exception as exc:  # noqa: BLE001 - a worker's failure, in one line
                raise BackendError(f"a cluster task failed: {type(exc).__name__}: {exc}") \
                    from None
            yield index_of.pop(future.key), result
            stream.update(submit_more())
