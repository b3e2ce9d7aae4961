"""Render-farm speed-up: ``engine render --frames N`` with 1 and K workers, and on a Dask cluster.

    python benchmarks/bench_farm.py [--frames 120] [--size 640x480] [--backends soft,gl]
                                    [--workers 2] [--no-cluster]

Each run is a fresh ``engine render`` process writing ``anim.webp``, timed from its start to its
exit as a user waits for it (scene load, worker start-up and the WebP encoding included), of the
solar-system demo (``generator solarSystem 1 6 5 1``).  The outputs of every run of a backend
are compared byte for byte with the one-worker run.  The cluster run starts a ``LocalCluster``
of K single-threaded worker processes first (its start-up is not counted: a cluster is up
before a user sends work to it) and passes its address to ``--cluster``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, PYTHONPATH=str(ROOT))


def _timed_render(scene: Path, out: Path, frames: int, size: str, backend: str, extra) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "engine.cli", "render", str(scene), "-o", str(out),
                    "--frames", str(frames), "--size", size, "--backend", backend, *extra],
                   check=True, env=ENV, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=120)
    parser.add_argument("--size", default="640x480")
    parser.add_argument("--backends", default="soft,gl")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--no-cluster", action="store_true")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        subprocess.run([sys.executable, "-m", "generator.cli", "solarSystem", "1", "6", "5", "1",
                        str(tmp / "demo")], check=True, env=ENV, stdout=subprocess.DEVNULL)
        scene = tmp / "demo" / "scene.xml"
        cluster = None
        if not args.no_cluster:
            from distributed import LocalCluster

            cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                   processes=True, dashboard_address=":0")
        rows = []
        try:
            for backend in args.backends.split(","):
                runs = [("1 worker", ["--workers", "1"]),
                        (f"{args.workers} workers", ["--workers", str(args.workers)])]
                if cluster is not None:
                    runs.append((f"LocalCluster x{args.workers}",
                                 ["--cluster", cluster.scheduler_address]))
                base = None
                for label, extra in runs:
                    out = tmp / f"{backend}-{len(rows)}.webp"
                    seconds = _timed_render(scene, out, args.frames, args.size, backend, extra)
                    data = out.read_bytes()
                    if base is None:
                        base = (seconds, data)
                    rows.append((backend, label, seconds, base[0] / seconds, data == base[1]))
                    print(f"  {backend:4s} {label:18s} {seconds:7.1f} s", file=sys.stderr)
        finally:
            if cluster is not None:
                cluster.close()
    print(f"\n{args.frames} frames of the solar-system demo at {args.size} -> anim.webp, "
          f"{os.cpu_count()} cores\n")
    print("| backend | run | wall time | speed-up | same bytes as 1 worker |")
    print("|---|---|---|---|---|")
    for backend, label, seconds, speedup, same in rows:
        print(f"| {backend} | {label} | {seconds:.1f} s | {speedup:.2f}x | "
              f"{'yes' if same else 'NO'} |")


if __name__ == "__main__":
    main()
