"""``generator bench``: time and accuracy of every primitive per tessellation level.

    generator bench [--quick] [--json PATH] [--teapot PATH] [--no-cli]

Prints plain-text tables: per primitive and level, the generation time, the mesh size and the
errors of :mod:`generator.accuracy` (chord error, interpolated and vertex normal angles, area);
then the teapot's midpoint error per tessellation with the ratio per doubling (about 4 means
O(1/T^2)); then the wall time of whole ``generator`` commands run as subprocesses (start-up,
generation, text encoding and the atomic write: what a user waits for).

The point is to see what each tessellation level buys and costs, and to catch a regression in
either direction; the tests in tests/test_accuracy.py pin the same numbers with bounds.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from generator.accuracy import measure
from generator.data import TEAPOT  # Newell's teapot as shipped with the generator
from generator.registry import default_registry

REPO = Path(__file__).resolve().parents[1]

LEVELS = (8, 16, 32, 64, 128, 256, 500)
QUICK = (8, 16, 32)
TEAPOT_LEVELS = (1, 2, 4, 8, 16, 32, 64)
TEAPOT_QUICK = (1, 2, 4, 8, 16)


@dataclass(frozen=True)
class Ladder:
    """One primitive's tessellation ladder: ``params(n)`` are its keyword arguments at level n,
    ``label`` says what n means."""

    name: str
    label: str
    params: Callable[[int], dict]
    levels: tuple[int, ...] = LEVELS
    quick: tuple[int, ...] = QUICK


LADDERS = (
    Ladder("plane", "length 2, divisions n", lambda n: dict(length=2.0, divisions=n),
           (1, 4, 16, 64, 256, 500), (1, 4, 16)),
    Ladder("box", "length 2, divisions n", lambda n: dict(length=2.0, divisions=n,
                                                          multi_textured=False),
           (1, 4, 16, 64, 256), (1, 4, 16)),
    Ladder("sphere", "radius 1, slices = stacks = n",
           lambda n: dict(radius=1.0, slices=n, stacks=n)),
    Ladder("cone", "radius 1, height 2, slices = stacks = n",
           lambda n: dict(radius=1.0, height=2.0, slices=n, stacks=n)),
    Ladder("cylinder", "radius 1, height 2, slices = stacks = n",
           lambda n: dict(radius=1.0, height=2.0, slices=n, stacks=n, multi_textured=False)),
    Ladder("torus", "major 1, minor 0.25, slices = sides = n",
           lambda n: dict(major_radius=1.0, minor_radius=0.25, slices=n, sides=n)),
    Ladder("mobiusStrip", "radius 1, width 0.5, 1 half-twist, slices n, stacks n/4",
           lambda n: dict(radius=1.0, width=0.5, twists=1, slices=n, stacks=max(1, n // 4))),
    Ladder("kleinBottle", "radius 1, slices = stacks = n",
           lambda n: dict(radius=1.0, slices=n, stacks=n)),
    Ladder("gear", "major 1, minor 0.4, tooth 0.2, height 0.5, n teeth, 4 stacks",
           lambda n: dict(major=1.0, minor=0.4, tooth_height=0.2, height=0.5, teeth=n,
                          stacks=4), (8, 16, 32, 64, 128), (8, 16)),
    Ladder("ring", "inner 0.5, outer 1, slices n",
           lambda n: dict(inner_radius=0.5, outer_radius=1.0, slices=n)),
)

PRIMITIVE_COLUMNS = ("n", "time ms", "vertices", "triangles", "pos err", "order",
                     "normal err deg", "vtx normal deg", "area rel err")
TEAPOT_COLUMNS = ("T", "time ms", "vertices", "triangles", "midpoint err", "err(T/2)/err(T)",
                  "vtx normal deg")


def _num(value, spec: str = ".3e") -> str:
    return "-" if value is None else format(value, spec)


def table(title: str, columns: tuple[str, ...], rows: list[tuple]) -> str:
    """Plain-text table with a title line: the first column left-aligned, numbers right."""
    cells = [tuple(str(c) for c in row) for row in rows]
    widths = [max([len(h)] + [len(r[k]) for r in cells]) for k, h in enumerate(columns)]

    def line(r):
        return "  ".join(c.ljust(w) if k == 0 else c.rjust(w)
                         for k, (c, w) in enumerate(zip(r, widths)))

    return "\n".join([title, line(columns), line(["-" * w for w in widths]),
                      *map(line, cells)])


def _order(prev, cur, n_prev, n) -> str:
    """Observed convergence order log(e_prev / e) / log(n / n_prev); '-' where either error is
    at rounding level (exact tessellations) or missing."""
    if prev is None or cur is None or prev <= 1e-13 or cur <= 1e-13:
        return "-"
    return f"{math.log(prev / cur) / math.log(n / n_prev):.2f}"


def primitive_rows(ladder: Ladder, quick: bool) -> list[dict]:
    rows = []
    for n in ladder.quick if quick else ladder.levels:
        row = measure(ladder.name, **ladder.params(n))
        rows.append({"level": n, **row})
    return rows


def format_primitive(ladder: Ladder, rows: list[dict]) -> str:
    out, prev = [], None
    for row in rows:
        order = "-" if prev is None else _order(prev["pos_err"], row["pos_err"],
                                                prev["level"], row["level"])
        out.append((row["level"], f"{1e3 * row['time_s']:.3f}", row["vertices"],
                    row["triangles"], _num(row["pos_err"]), order,
                    _num(row["normal_err_deg"]), _num(row["vertex_normal_err_deg"]),
                    _num(row["area_rel_err"], "+.3e")))
        prev = row
    return table(f"{ladder.name} ({ladder.label})", PRIMITIVE_COLUMNS, out)


def teapot_rows(path: Path, quick: bool) -> list[dict]:
    rows = []
    for n in TEAPOT_QUICK if quick else TEAPOT_LEVELS:
        rows.append({"level": n, **measure("patch", patch_file=str(path), tessellation=n)})
    for prev, row in zip(rows, rows[1:]):
        row["ratio"] = prev["pos_err"] / row["pos_err"] if row["pos_err"] else None
    return rows


def format_teapot(path: Path, rows: list[dict]) -> str:
    out = [(r["level"], f"{1e3 * r['time_s']:.3f}", r["vertices"], r["triangles"],
            _num(r["pos_err"]), _num(r.get("ratio"), ".3f"), _num(r["vertex_normal_err_deg"]))
           for r in rows]
    return table(f"teapot ({path.name}): |P(cell midpoint) - mid-diagonal|, max over cells",
                 TEAPOT_COLUMNS, out)


#: runs the generator and prints its own peak resident memory last, on stderr
_PEAK = ("import sys; from generator.cli import main; code = main(sys.argv[1:]); "
         "hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')][0]; "
         "print(int(hwm.split()[1]) * 1024, file=sys.stderr); sys.exit(code)")


def cli_rows(teapot: Path | None) -> list[dict]:
    """Wall time and peak memory of whole ``generator`` commands, each a fresh interpreter
    writing to a temp dir: the start-up (``plane 1 1``) and big models (issue 16, part 5: peak
    memory at most 1.5 times the file written)."""
    commands = [["plane", "1", "1"], ["sphere", "1", "500", "500"],
                ["torus", "1", "0.3", "500", "500"], ["box", "2", "300"],
                ["mobiusStrip", "1", "0.5", "1", "800", "200"], ["kleinBottle", "1", "400", "400"]]
    if teapot is not None:
        commands.append(["patch", str(teapot), "64"])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    rows = []
    with tempfile.TemporaryDirectory(prefix="generator-bench-") as tmp:
        for words in commands:
            output = Path(tmp) / "out.3d"
            start = time.perf_counter()
            done = subprocess.run([sys.executable, "-c", _PEAK, *words, str(output)],
                                  cwd=tmp, env=env, capture_output=True, text=True, timeout=600)
            wall = time.perf_counter() - start
            size = output.stat().st_size if output.exists() else 0
            lines = done.stderr.strip().splitlines()
            peak = int(lines[-1]) if lines and lines[-1].isdigit() else 0
            shown = [Path(w).name if w == str(teapot) else w for w in words]
            rows.append({"command": " ".join(["generator", *shown, "out.3d"]), "wall_s": wall,
                         "bytes": size, "peak_bytes": peak, "rc": done.returncode,
                         "stderr": "\n".join(lines[:-1] if peak else lines)[-300:]})
            output.unlink(missing_ok=True)
    return rows


def startup_rows(rounds: int = 20) -> list[dict]:
    """The start-up (issue 16, part 5: ``generator plane 1 1`` in at most 0.15 s) against its
    floors, the interpreter alone and the interpreter importing numpy, interleaved round by
    round (this VM's speed drifts): min and median wall seconds of each.  The command is the
    installed ``generator`` script beside this interpreter, as a user runs it."""
    script = Path(sys.executable).with_name("generator")
    runs = {"python -c pass": [sys.executable, "-c", "pass"],
            "python -c 'import numpy'": [sys.executable, "-c", "import numpy"]}
    if script.is_file():
        runs["generator plane 1 1 out.3d"] = [str(script), "plane", "1", "1", "out.3d"]
    times: dict[str, list[float]] = {name: [] for name in runs}
    with tempfile.TemporaryDirectory(prefix="generator-bench-") as tmp:
        for _ in range(rounds):
            for name, command in runs.items():
                start = time.perf_counter()
                subprocess.run(command, cwd=tmp, stdout=subprocess.DEVNULL, check=True)
                times[name].append(time.perf_counter() - start)
    return [{"command": name, "min_s": min(t), "median_s": sorted(t)[len(t) // 2]}
            for name, t in times.items()]


def format_startup(rows: list[dict]) -> str:
    return table("start-up (subprocess wall time, rounds interleaved)", ("command", "min s",
                 "median s"), [(r["command"], f"{r['min_s']:.3f}", f"{r['median_s']:.3f}")
                               for r in rows])


def format_cli(rows: list[dict]) -> str:
    out = [(r["command"], f"{r['wall_s']:.3f}", f"{r['bytes'] / 2**20:.1f}",
            f"{r['peak_bytes'] / 2**20:.1f}",
            f"{r['peak_bytes'] / r['bytes']:.2f}" if r["bytes"] > 2**20 else "-", r["rc"])
           for r in rows]
    text = table("whole commands (subprocess: wall time, peak resident memory)",
                 ("command", "wall s", "file MiB", "peak MiB", "peak/file", "rc"), out)
    errors = [f"  {r['command']}: {r['stderr']}" for r in rows if r["rc"] != 0]
    return "\n".join([text, *errors])


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="generator bench", description="Time and accuracy of every primitive per "
        "tessellation level, the teapot's convergence, and whole-command wall times.")
    parser.add_argument("--quick", action="store_true", help="small levels only (a few seconds)")
    parser.add_argument("--json", metavar="PATH", help="also write every row as JSON ('-': stdout)")
    parser.add_argument("--teapot", metavar="PATH", type=Path,
                        help=f"the teapot .patch file (default {TEAPOT})")
    parser.add_argument("--no-cli", action="store_true", help="skip the subprocess timings")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; returns the exit code (0, or 2 for bad arguments or a missing file)."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return int(exc.code or 0)
    teapot = args.teapot or TEAPOT
    if args.teapot is not None and not teapot.is_file():
        print(f"generator bench: no teapot file at {teapot}", file=sys.stderr)
        return 2
    have_teapot = teapot.is_file()
    names = {p.name for p in default_registry()}
    report: dict = {"primitives": {}, "teapot": None, "cli": None}
    sections = []
    for ladder in LADDERS:
        if ladder.name not in names:
            sections.append(f"{ladder.name}: not registered, skipped")
            continue
        rows = primitive_rows(ladder, args.quick)
        report["primitives"][ladder.name] = rows
        sections.append(format_primitive(ladder, rows))
    if have_teapot:
        report["teapot"] = teapot_rows(teapot, args.quick)
        sections.append(format_teapot(teapot, report["teapot"]))
    else:
        sections.append(f"teapot: skipped, no file at {teapot} (pass --teapot PATH)")
    if not args.no_cli:
        report["cli"] = cli_rows(teapot if have_teapot else None)
        sections.append(format_cli(report["cli"]))
        report["startup"] = startup_rows(5 if args.quick else 20)
        sections.append(format_startup(report["startup"]))
    text = "\n\n".join(sections)
    if args.json == "-":
        json.dump(report, sys.stdout, indent=1)
        print()
    else:
        print(text)
        if args.json:
            Path(args.json).write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
    return 0
