"""``generator``: write primitive models as ``.3d`` files.

    generator PRIMITIVE ARGS... OUTPUT [--force] [--digits N] [--uv original]
    generator PRIMITIVE --help
    generator solarSystem [SUN ROCKY GAS TIME] DIR [--seed N] [--asteroids N]
    generator list
    generator bench [--quick]

The argument order is the original generator's (output path last).  Everything about a primitive
-- its usage line, its checks, its help -- comes from its declaration in the registry.  Errors are
one line on stderr and exit code 2; nothing is written unless the whole model is.
"""

from __future__ import annotations

import sys

from engine import __version__
from engine.core.console import configure_logging, printable
from engine.core.errors import BudgetError, EngineError, UsageError
from engine.core.memory import MEMORY_BUDGET
from engine.io.atomic import atomic_output
from engine.io.obj_write import DEFAULT_DIGITS, mesh_sections, stream_3d
from generator.params import keyword, parse_arguments
from generator.registry import UV_LAYOUTS, Primitive, Registry, default_registry

#: Sizes (radii, lengths...) are 0 or 1/MAX_SIZE..MAX_SIZE in magnitude: beyond ~1e154 a size
#: squared overflows to inf, below ~1e-154 it underflows to 0 (NaN normals).
MAX_SIZE = 1e100
#: Refuse tessellations whose estimated peak memory exceeds this, unless --force.
#: Peak bytes per vertex / triangle while generating and writing (measured for sphere 500 500:
#: the float64 attribute arrays, their %g text, the face byte matrix; see benchmarks/).
BYTES_PER_VERTEX = 420
BYTES_PER_TRIANGLE = 330
#: Bytes of .3d text per vertex (v, vt, vn lines) and per triangle (one f line), for messages.
FILE_BYTES_PER_VERTEX = 85
FILE_BYTES_PER_TRIANGLE = 60

TOP_HELP = """\
usage: generator PRIMITIVE ARGS... OUTPUT [--force] [--digits N] [--uv original]
       generator PRIMITIVE --help
       generator {solar}
       generator list
       generator bench [--quick]

Writes models (.3d, a Wavefront OBJ subset with normals and texture coordinates).

primitives:
{usages}

commands:
  solarSystem   a whole solar-system scene folder (scene.xml, models, textures);
                generator solarSystem --help for its arguments
  list          every primitive (plugins included) with its parameters
  bench         time and accuracy of every primitive per tessellation level

options:
  --force       generate even when the estimated memory exceeds the budget
  --digits N    significant digits of the numbers written (default {digits})
  --uv LAYOUT   texture layout: readable (default; seen from outside every texture reads
                unmirrored, t up) or original (the original generator's layouts of plane,
                box, cone, cylinder, torus and patch, for textures painted for them)
  --version     print the version
"""


def _format_bytes(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if n < 1024 or unit == "TiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024
    raise AssertionError


def primitive_help(prim: Primitive) -> str:
    lines = [f"usage: generator {prim.usage}", "", prim.summary, "", "arguments:"]
    width = max([len(p.metavar) for p in prim.params] + [6])
    for p in prim.params:
        lines.append(f"  {p.metavar:<{width}}  {p.help} ({p.constraint})")
    lines.append(f"  {'OUTPUT':<{width}}  the .3d file to write")
    lines.append("")
    lines.append(f"source: {prim.source}")
    return "\n".join(lines)


def list_text(registry: Registry) -> str:
    from generator.solar.command import NAME, SUMMARY, USAGE

    rows = []
    for prim in registry:
        origin = "" if prim.source == "built-in" else f"  [{prim.source}]"
        rows.append(f"{prim.name}\n    generator {prim.usage}\n    {prim.summary}{origin}")
        for p in prim.params:
            rows.append(f"      {p.name}: {p.help} ({p.constraint})")
    rows.append(f"\nscenes:\n{NAME}\n    generator {USAGE}\n    {SUMMARY}")
    return "\n".join(rows)


def check_budget(prim: Primitive, values: dict, force: bool) -> None:
    """Refuse up front a model that would need more than MEMORY_BUDGET.  Raises BudgetError."""
    vertices, triangles = prim.estimate(**values)
    memory = vertices * BYTES_PER_VERTEX + triangles * BYTES_PER_TRIANGLE
    if memory > MEMORY_BUDGET and not force:
        size = vertices * FILE_BYTES_PER_VERTEX + triangles * FILE_BYTES_PER_TRIANGLE
        raise BudgetError(
            f"{prim.name}: {vertices:,} vertices and {triangles:,} triangles would need about "
            f"{_format_bytes(memory)} of memory (budget {_format_bytes(MEMORY_BUDGET)}) and write "
            f"about {_format_bytes(size)}; use --force to generate it anyway")


def _take_options(words: list[str]) -> tuple[list[str], bool, int, str]:
    force, digits, uv, rest = False, DEFAULT_DIGITS, "readable", []
    it = iter(words)
    for word in it:
        if word == "--force":
            force = True
        elif word == "--digits" or word.startswith("--digits="):
            value = word.partition("=")[2] or next(it, "")
            if not value.isdigit() or not 1 <= int(value) <= 17:
                raise UsageError(f"--digits takes an integer from 1 to 17, got '{value}'")
            digits = int(value)
        elif word == "--uv" or word.startswith("--uv="):
            uv = word.partition("=")[2] or next(it, "")
            if uv not in UV_LAYOUTS:
                raise UsageError(f"--uv takes {' or '.join(UV_LAYOUTS)}, got '{uv}'")
        else:
            rest.append(word)
    return rest, force, digits, uv


def generate(registry: Registry, name: str, words: list[str]) -> str:
    """Run one primitive command (``words`` = its arguments, output last).  Returns a summary."""
    prim = registry.get(name)
    words, force, digits, uv = _take_options(words)
    if not words:
        raise UsageError(f"{name}: missing arguments; usage: generator {prim.usage}")
    *args, output = words
    values = parse_arguments(name, prim.params, args)
    for p in prim.params:  # products of two or three sizes must stay finite and non-zero
        value = values[keyword(p)]
        if p.kind == "float" and value and not 1 / MAX_SIZE <= abs(value) <= MAX_SIZE:
            raise UsageError(f"{name}: {p.name} is out of the supported range {1 / MAX_SIZE:g} "
                             f"to {MAX_SIZE:g} in magnitude, got {value:g}")
    if prim.check is not None:
        prim.check(**values)
    check_budget(prim, values, force)
    written = 0
    with atomic_output(output) as out:  # fails fast on an unwritable path, before the work
        mesh = prim.build(values, uv)
        counts = mesh.vertex_count, mesh.triangle_count
        sections = mesh_sections(mesh)
        del mesh  # the writer frees each array once written (the faces' text is the peak)
        command = [name, *args] + (["--uv", uv] if uv != "readable" and prim.original_uv else [])
        for block in stream_3d(sections, " ".join(command), digits):
            written += out.write(block)
    return (f"wrote {output}: {counts[0]} vertices, {counts[1]} triangles "
            f"({_format_bytes(written)})")


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code (0 success, 2 user error)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    configure_logging()
    try:
        if not argv or argv[0] in ("-h", "--help", "help"):
            registry = default_registry()
            usages = "\n".join(f"  generator {p.usage}" for p in registry)
            out = sys.stdout if argv else sys.stderr  # bare `generator` is a usage error
            from generator.solar.command import USAGE as solar

            print(TOP_HELP.format(usages=usages, digits=DEFAULT_DIGITS, solar=solar), end="",
                  file=out)
            return 0 if argv else 2
        if argv[0] == "--version":
            print(f"generator {__version__}")
            return 0
        if argv[0] == "list":
            print(list_text(default_registry()))
            return 0
        if argv[0] == "bench":
            from generator.bench import main as bench_main

            return bench_main(argv[1:])
        if argv[0] == "solarSystem":
            from generator.solar.command import help_text, solar_command

            if any(w in ("-h", "--help") for w in argv[1:]):
                print(help_text())
                return 0
            print(solar_command(argv[1:]))
            return 0
        registry = default_registry()
        name, words = argv[0], argv[1:]
        if any(w in ("-h", "--help") for w in words):
            print(primitive_help(registry.get(name)))
            return 0
        print(generate(registry, name, words))
        return 0
    except EngineError as exc:
        print(f"generator: {printable(str(exc))}", file=sys.stderr)
        return 2
    except MemoryError:
        print("generator: out of memory; nothing written (try a smaller tessellation)",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("generator: interrupted; nothing written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
