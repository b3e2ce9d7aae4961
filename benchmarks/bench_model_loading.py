"""Big models: how long reading them takes and how much memory, cold and warm, per reader.

    python benchmarks/bench_model_loading.py [--quick] [--keep DIR]

Writes the issue's two models with the project's own generator (``cone 1 2 5000 100``: 95 MiB,
1 M triangles; ``sphere 1 1000 1000``: 195 MiB, 2 M triangles; ``--quick``: a 10 MiB cone),
then, each in a fresh process (its own peak memory: VmHWM):

* ``read_obj`` with the compiled scanner (engine.io.obj_scan, the ``[fast]`` extra), the way a
  user's first load runs: the process imports the engine, loads numba's cached code, reads;
* the same read a second time in that process (warm: what a second big model costs);
* the slow path (``parse_obj``, Python tokens) for comparison, on the cone only;
* ``engine validate SCENE.xml`` on a scene that uses the model: the whole load, levels of
  detail included.

Prints a Markdown table: seconds and peak MiB per row, and the peak as a multiple of the file.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

_READ = r"""
import json, sys, time
start = time.perf_counter()
from engine.io.obj_read import read_obj, parse_obj
path, mode = sys.argv[1], sys.argv[2]
if mode == "slow":
    t = time.perf_counter()
    mesh = parse_obj(open(path, "rb").read().decode("utf-8", "replace"), path)
    times = [time.perf_counter() - t]
else:
    times = []
    for _ in range(2):
        t = time.perf_counter()
        mesh = read_obj(path)
        times.append(time.perf_counter() - t)
        del mesh
        mesh = None
hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')][0]  # own peak
peak = int(hwm.split()[1]) * 1024
print(json.dumps({"times": times, "import": t - start if mode == "slow" else None,
                  "total": time.perf_counter() - start, "peak": peak}))
"""


def _run(*words: str) -> dict:
    done = subprocess.run([sys.executable, "-c", _READ, *words], capture_output=True, text=True,
                          cwd=REPO, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def _validate(scene: Path) -> dict:
    code = ("import subprocess, sys, time\n"
            "t = time.perf_counter()\n"
            "from engine.cli import main\n"
            f"code = main(['validate', {str(scene)!r}])\n"
            "hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')][0]\n"
            "print(time.perf_counter() - t, int(hwm.split()[1]) * 1024)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=REPO, check=True)
    seconds, peak = done.stdout.strip().splitlines()[-1].split()
    return {"total": float(seconds), "peak": int(peak)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a 10 MiB cone only")
    parser.add_argument("--keep", type=Path, help="write (or reuse) the models in DIR")
    args = parser.parse_args()
    from engine.io.obj_scan import available
    from generator.cli import main as generator

    folder = args.keep or Path(tempfile.mkdtemp(prefix="bigmodels-"))
    folder.mkdir(parents=True, exist_ok=True)
    models = [("cone", ["cone", "1", "2", "1600", "100"] if args.quick
               else ["cone", "1", "2", "5000", "100"])]
    if not args.quick:
        models.append(("sphere", ["sphere", "1", "1000", "1000"]))
    print(f"compiled scanner: {'numba' if available() else 'not installed (the [fast] extra)'}")
    print("| model | file MiB | reader | first read s | second read s | peak MiB | peak / file |")
    print("|---|---|---|---|---|---|---|")
    for name, command in models:
        path = folder / f"{name}.3d"
        if not path.exists():
            generator([*command, str(path)])
        size = path.stat().st_size
        scene = folder / f"{name}.xml"
        scene.write_text("<world><window width='64' height='64'/><camera><position x='3' y='3' "
                         "z='3'/><lookAt x='0' y='0' z='0'/></camera><group><models><model "
                         f"file='{path.name}'/></models></group></world>")
        rows = [("read_obj", _run(str(path), "fast"))]
        if name == "cone":
            rows.append(("parse_obj (slow path)", _run(str(path), "slow")))
        rows.append(("engine validate (whole load)", _validate(scene)))
        for label, r in rows:
            times = r.get("times") or [r["total"]]
            second = f"{times[1]:.2f}" if len(times) > 1 else "–"
            print(f"| `{' '.join(command)}` | {size / 2**20:.0f} | {label} | {times[0]:.2f} | "
                  f"{second} | {r['peak'] / 2**20:.0f} | {r['peak'] / size:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
