"""Render the README's pictures with the project itself: ``python docs/pictures.py [OPTIONS]``.

Everything the pictures need is built in a temporary folder, with the project's own commands:

- ``docs/img/solar_system.png`` (the picture at the top of README.md): the Quickstart's
  ``generator solarSystem 1 6 5 1 DIR`` (rocky bodies 6 times and gas giants 5 times their
  default size, so the planets show at this distance) rendered as it opens -- its own camera,
  start time (630 s: Jupiter and Saturn about 12 degrees apart, on the far side of the Sun) and
  hidden axes, all in its ``scene.xml`` (``generator/solar/view.py``) -- so the Quickstart's
  demo.png is this picture at the scene's window size.
- ``docs/img/example_*.png`` (the "what it can do" row): scenes of ``examples/``, their models
  and textures built by ``python examples/build.py DIR``.

Each picture is rendered at twice its size with ``engine render`` (the examples with
``--no-axes``) and scaled down with Pillow's Lanczos filter (antialiasing).  ``--backend auto`` (the default) is ``engine render``'s:
gl where an OpenGL 3.3 context can be made, else soft (slower, same picture).

Options: ``--out DIR`` (default ``docs/img`` next to this script), ``--backend NAME``,
``--only hero|examples``.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from PIL import Image

ROOT = Path(__file__).resolve().parent.parent

#: The hero shot: the Quickstart's solar system as it opens (16:9, as its window).
SOLAR_ARGS = ("1", "6", "5", "1")
HERO_SIZE = (960, 540)

#: (scene in examples/, output name, scene time): the row under the hero picture.
EXAMPLES = (
    ("primitives.xml", "example_primitives.png", 0.0),
    ("hierarchy.xml", "example_hierarchy.png", 0.0),
    ("textures.xml", "example_textures.png", 0.0),
    ("thirdperson.xml", "example_thirdperson.png", 0.0),
)
EXAMPLE_SIZE = (320, 240)
#: Render at this many times the final size, then scale down.
SUPERSAMPLE = 2
#: The README keeps every committed picture under this size.
MAX_BYTES = 300_000


def tool(name: str) -> str:
    """The project's console script ``name``: next to this Python first (the venv's bin)."""
    here = Path(sys.executable).parent / name
    if here.exists():
        return str(here)
    found = shutil.which(name)
    if found is None:
        sys.exit(f"pictures: '{name}' not found; install the project (pip install -e .)")
    return found


def run(*words: str) -> None:
    print("$", " ".join(words), flush=True)
    subprocess.run(words, check=True)


def render(scene: Path, out: Path, size: tuple[int, int], t: float | None, backend: str,
           work: Path) -> None:
    """``engine render`` at SUPERSAMPLE times ``size``, scaled down into ``out`` (an optimised
    PNG); ``t`` None: the scene's own time and axes switch."""
    w, h = size
    big = work / f"big_{out.name}"
    view = [] if t is None else ["--time", repr(t), "--no-axes"]
    run(tool("engine"), "render", str(scene), "-o", str(big), "--size",
        f"{w * SUPERSAMPLE}x{h * SUPERSAMPLE}", *view, "--backend", backend)
    with Image.open(big) as image:
        small = image.convert("RGB").resize(size, Image.LANCZOS)
    out.parent.mkdir(parents=True, exist_ok=True)
    small.save(out, optimize=True)
    kb = out.stat().st_size / 1000
    print(f"wrote {out} ({w}x{h}, {kb:.0f} kB)")
    if out.stat().st_size > MAX_BYTES:
        print(f"warning: {out} is over {MAX_BYTES // 1000} kB", file=sys.stderr)


def hero(out_dir: Path, backend: str, work: Path) -> None:
    folder = work / "solar"
    run(tool("generator"), "solarSystem", *SOLAR_ARGS, str(folder))
    render(folder / "scene.xml", out_dir / "solar_system.png", HERO_SIZE, None, backend, work)


def examples(out_dir: Path, backend: str, work: Path) -> None:
    folder = work / "examples"
    folder.mkdir()
    for scene in (ROOT / "examples").glob("*.xml"):
        shutil.copy(scene, folder / scene.name)
    shutil.copytree(ROOT / "examples" / "parts", folder / "parts")
    run(sys.executable, str(ROOT / "examples" / "build.py"), str(folder))
    for scene, name, t in EXAMPLES:
        render(folder / scene, out_dir / name, EXAMPLE_SIZE, t, backend, work)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python docs/pictures.py",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img")
    parser.add_argument("--backend", default="auto", help="gl, soft or auto (default auto)")
    parser.add_argument("--only", choices=("hero", "examples"))
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="pictures-") as tmp:
        work = Path(tmp)
        if args.only in (None, "hero"):
            hero(args.out, args.backend, work)
        if args.only in (None, "examples"):
            examples(args.out, args.backend, work)
    return 0


if __name__ == "__main__":
    sys.exit(main())
