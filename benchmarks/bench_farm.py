"""Render-farm speed-up: ``engine render --frames N`` with 1 and K workers, and on a Dask cluster.

    python benchmarks/bench_farm.py [--frames 120] [--size 640x480] [--backends soft,gl]
                                    [--workers 2] [--no-cluster] [--rounds 2]

Each run is a fresh ``engine render`` process writing ``anim.webp`` (the runs interleaved,
``--rounds`` of each: this VM's speed drifts), timed from its start to its exit as a user
waits for it (scene load, worker start-up and the WebP encoding included), of the
solar-system demo (``generator solarSystem 1 6 5 1``).  The outputs of every run of a backend
are compared byte for byte with the one-worker run.  The cluster run starts a ``LocalCluster``
of K single-threaded worker processes first (its start-up is not counted: a cluster is up
before a user sends work to it) and passes its address to ``--cluster``; it runs only for the
length of that run, since an idle cluster's heartbeats take CPU from the others.

The last run is the machine's ceiling for any farm: K independent one-worker renders of N/K
frames each, started together (each its own start-up, nothing sent between them, the cores'
threads shared out as a farm shares them).  On a virtual machine whose cores slow each other
down (shared caches, a busy host), this is what "K times faster" can mean here.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, PYTHONPATH=str(ROOT))
FPS = 25  # engine render's default --fps: where each lone process's share starts


def _command(scene: Path, out: Path, frames: int, size: str, backend: str, extra) -> list:
    return [sys.executable, "-m", "engine.cli", "render", str(scene), "-o", str(out),
            "--frames", str(frames), "--size", size, "--backend", backend, *extra]


def _timed_render(scene: Path, out: Path, frames: int, size: str, backend: str, extra) -> float:
    start = time.perf_counter()
    subprocess.run(_command(scene, out, frames, size, backend, extra), check=True, env=ENV,
                   stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def _timed_lone_processes(scene: Path, tmp: Path, frames: int, size: str, backend: str,
                          count: int) -> float:
    """The ceiling of any farm on this machine: ``count`` independent one-worker renders of
    ``frames / count`` frames each (consecutive times), started together, timed to the last
    one's exit: the same start-up in each, nothing shared, nothing sent between them."""
    share = frames // count
    start = time.perf_counter()
    procs = [subprocess.Popen(_command(scene, tmp / f"lone{i}.webp", share, size, backend,
                                       ["--workers", "1", "--time", str(i * share / FPS)]),
                              env=dict(ENV, CGENGINE_SOFT_THREADS=str(max(1, (os.cpu_count() or 1)
                                                                          // count))),
                              stdout=subprocess.DEVNULL) for i in range(count)]
    if any(proc.wait() != 0 for proc in procs):
        raise SystemExit("a lone render failed")
    return time.perf_counter() - start


@contextlib.contextmanager
def _cluster(workers: int, wanted: bool):
    """A LocalCluster's address for the length of one run (an idle one takes about a sixth of
    a core here: it would slow the other runs), or None."""
    if not wanted:
        yield None
        return
    from distributed import LocalCluster

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster:
        time.sleep(2)  # up and idle, as a cluster is when a user sends it work
        yield cluster.scheduler_address


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=120)
    parser.add_argument("--size", default="640x480")
    parser.add_argument("--backends", default="soft,gl")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--no-cluster", action="store_true")
    parser.add_argument("--rounds", type=int, default=2,
                        help="runs of each, interleaved (this VM's speed drifts); the median")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        subprocess.run([sys.executable, "-m", "generator.cli", "solarSystem", "1", "6", "5", "1",
                        str(tmp / "demo")], check=True, env=ENV, stdout=subprocess.DEVNULL)
        scene = tmp / "demo" / "scene.xml"
        rows = []
        for backend in args.backends.split(","):
            runs = [("1 worker", ["--workers", "1"]),
                    (f"{args.workers} workers", ["--workers", str(args.workers)])]
            if not args.no_cluster:
                runs.append((f"LocalCluster x{args.workers}", None))
            lone = f"{args.workers} lone processes (ceiling)"
            runs.append((lone, "lone"))
            times = {label: [] for label, _ in runs}
            same = {label: True for label, _ in runs}
            reference = None
            for _ in range(args.rounds):
                for label, extra in runs:
                    if extra == "lone":
                        seconds = _timed_lone_processes(scene, tmp, args.frames, args.size,
                                                        backend, args.workers)
                        times[label].append(seconds)
                        same[label] = None
                        print(f"  {backend:4s} {label:18s} {seconds:7.1f} s", file=sys.stderr)
                        continue
                    out = tmp / f"{backend}.webp"
                    with _cluster(args.workers, extra is None) as address:
                        seconds = _timed_render(scene, out, args.frames, args.size, backend,
                                                extra or ["--cluster", address])
                    data = out.read_bytes()
                    reference = reference or data
                    times[label].append(seconds)
                    same[label] &= data == reference
                    print(f"  {backend:4s} {label:18s} {seconds:7.1f} s", file=sys.stderr)
            one = statistics.median(times[runs[0][0]])
            for label, _ in runs:
                median = statistics.median(times[label])
                rows.append((backend, label, times[label], median, one / median, same[label]))
    print(f"\n{args.frames} frames of the solar-system demo at {args.size} -> anim.webp, "
          f"{os.cpu_count()} cores\n")
    print("| backend | run | wall times | median | speed-up | same bytes as 1 worker |")
    print("|---|---|---|---|---|---|")
    for backend, label, seconds, median, speedup, same in rows:
        shown = " / ".join(f"{t:.1f}" for t in seconds)
        print(f"| {backend} | {label} | {shown} s | {median:.1f} s | {speedup:.2f}x | "
              f"{'-' if same is None else 'yes' if same else 'NO'} |")


if __name__ == "__main__":
    main()
