"""Build what the example scenes use: ``python examples/build.py [FOLDER]``.

The models are written by the project's own ``generator`` (the command lines below, run through
``generator.cli.main``) into ``FOLDER/models/``, and the textures are drawn here with numpy and
written with Pillow into ``FOLDER/textures/``.  FOLDER defaults to this script's folder, where the
scenes are; neither models nor textures are committed (examples/.gitignore).

A file already up to date is left alone: a model or a texture whose bytes are those the generator
or the painter here would write (so models written by an older generator, e.g. with another
texture layout, are replaced).  Running the script again is therefore quick and changes nothing.

Texture coordinates follow OpenGL: t = 0 is the bottom row of the image.  Every texture is a
function of the texel centres (u, t) so that each layout reads as the generator's docstrings
describe it (``generator/primitives/box.py``, ``cylinder.py``, ``plugins/ring.py``).
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

#: Generator command lines (without the output file).  The model of ``"sphere 1 32 16"`` is
#: ``models/sphere_1_32_16.3d``: the words joined by underscores, as the teacher's scenes name them.
MODELS = (
    # primitives.xml: the phase-1 primitives
    "plane 2 4",
    "box 1.4 3",
    "sphere 0.8 16 8",
    "cone 0.8 1.6 16 4",
    "cylinder 0.7 1.6 16 3",
    "torus 0.6 0.25 24 10",
    # shared by the lit scenes: unit shapes sized by <scale>
    "plane 1 1",
    "box 1 1",
    "sphere 1 32 16",
    "cone 1 1 32 1",
    "cylinder 1 1 32 1",
    "torus 1 0.3 48 16",
    # textures.xml: the single and the multi-textured layouts
    "box 1.4 1",
    "box 1.4 1 multi-textured",
    "cylinder 0.7 1.6 32 1",
    "cylinder 0.7 1.6 32 1 multi-textured",
    # ring.xml: the plugin primitive (plugins/ring.py, entry point cgengine.primitives)
    "ring 1.35 2.4 96",
)


def model_name(command: str) -> str:
    """The file name of a generator command's model: ``box 1 1`` -> ``box_1_1.3d``."""
    return "_".join(command.split()) + ".3d"


# ---------------------------------------------------------------------- textures


def _uv(width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """Texel-centre coordinates (u, t), each (height, width) float64, top image row first
    (t = 1 at the top, as OpenGL samples a PNG)."""
    u = (np.arange(width) + 0.5) / width
    t = 1.0 - (np.arange(height) + 0.5) / height
    return np.meshgrid(u, t)


def _paint(shape: tuple[int, int], background) -> np.ndarray:
    return np.broadcast_to(np.asarray(background, np.float64), (*shape, 3)).copy()


def checker(size: int = 64, cells: int = 8, light=(235, 230, 215), dark=(45, 95, 170)):
    """Squares of two colours (cream and blue), ``cells`` along each side."""
    u, t = _uv(size, size)
    odd = (np.floor(u * cells) + np.floor(t * cells)) % 2 == 1
    image = _paint(u.shape, light)
    image[odd] = dark
    return image


def ground(size: int = 512, cells: int = 30) -> np.ndarray:
    """A pale grey checkerboard for a 30 x 30 floor: one square per unit, sharp up close."""
    return checker(size, cells, (200, 200, 192), (150, 156, 166))


def bricks(size: int = 64, rows: int = 8, per_row: int = 4) -> np.ndarray:
    """Running-bond bricks (every other row shifted half a brick) in mortar, each brick's red a
    little different."""
    u, t = _uv(size, size)
    row = np.floor(t * rows)
    x = u * per_row + 0.5 * (row % 2)
    column = np.floor(x)
    mortar = (np.minimum(x % 1, 1 - x % 1) < 0.05) | (np.minimum(t * rows % 1, 1 - t * rows % 1)
                                                       < 0.09)
    shade = ((row * 7 + column * 13) % 5 - 2) * 9          # -18 .. +18, fixed per brick
    image = np.stack([165 + shade, 62 + shade / 3, 42 + shade / 4], axis=-1)
    image[mortar] = (205, 198, 182)
    return image


def gradient(width: int = 128, height: int = 8) -> np.ndarray:
    """Planetary-ring bands along u (the ring's radius): dusty brown inside to pale cream
    outside, rippled, with a dark gap (Cassini's division) at u = 0.62."""
    u, _ = _uv(width, height)
    base = (1 - u)[..., None] * np.array([125, 95, 70]) + u[..., None] * np.array([235, 215, 175])
    ripple = 0.85 + 0.15 * np.cos(2 * np.pi * 7 * u)
    image = base * ripple[..., None]
    image[np.abs(u - 0.62) < 0.035] = (35, 30, 28)
    return image


# 4x3 cross of the multi-textured box: face -> (column, row from the bottom) of its cell, and the
# die's pips on it (opposite faces add up to seven) and its colour.
_DIE = {
    "left": ((0, 1), 5, (225, 190, 40)),
    "front": ((1, 1), 1, (205, 45, 45)),
    "right": ((2, 1), 2, (50, 165, 70)),
    "back": ((3, 1), 6, (55, 85, 205)),
    "top": ((1, 2), 3, (40, 185, 200)),
    "bottom": ((1, 0), 4, (185, 60, 185)),
}
_PIPS = {1: [(0.5, 0.5)], 2: [(0.25, 0.25), (0.75, 0.75)],
         3: [(0.25, 0.25), (0.5, 0.5), (0.75, 0.75)],
         4: [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)],
         5: [(0.25, 0.25), (0.75, 0.25), (0.5, 0.5), (0.25, 0.75), (0.75, 0.75)],
         6: [(0.25, 0.22), (0.25, 0.5), (0.25, 0.78), (0.75, 0.22), (0.75, 0.5), (0.75, 0.78)]}


def die_cross(cell: int = 32) -> np.ndarray:
    """The box's multi-texture layout as a die: each face its own colour with white pips, the
    unused cells of the 4x3 cross dark grey."""
    u, t = _uv(4 * cell, 3 * cell)
    image = _paint(u.shape, (30, 30, 34))
    for (column, row), pips, colour in _DIE.values():
        a, b = u * 4 - column, t * 3 - row                 # 0..1 across this face's cell
        inside = (a >= 0) & (a < 1) & (b >= 0) & (b < 1)
        image[inside] = colour
        border = inside & (np.minimum(np.minimum(a, 1 - a), np.minimum(b, 1 - b)) < 0.05)
        image[border] = np.asarray(colour) * 0.55
        for pa, pb in _PIPS[pips]:
            image[inside & ((a - pa) ** 2 + (b - pb) ** 2 < 0.1 ** 2)] = (245, 245, 245)
    return image


def can(size: int = 128) -> np.ndarray:
    """The cylinder's barrel layout as a tin can: the side band (t >= 0.375) a red label with a
    cream stripe, the lids (discs of radius 0.175 at (0.4375, 0.1875), top, and (0.8125, 0.1875),
    bottom) grey metal with grooves."""
    u, t = _uv(size, size)
    image = _paint(u.shape, (20, 20, 20))
    side = t >= 0.375
    height = (t - 0.375) / 0.625                        # 0 at the can's bottom, 1 at its top
    image[side] = (190, 30, 35)
    image[side & (np.abs(height - 0.5) < 0.12)] = (240, 225, 190)
    image[side & ((height < 0.06) | (height > 0.94))] = (150, 150, 155)
    for centre, metal in (((0.4375, 0.1875), 175), ((0.8125, 0.1875), 120)):
        r = np.hypot(u - centre[0], t - centre[1]) / 0.175
        lid = r < 1.0
        groove = lid & (np.abs(r - 0.82) < 0.05)
        image[lid] = (metal, metal, metal + 6)
        image[groove] = (metal - 50, metal - 50, metal - 45)
    return image


TEXTURES = {
    "checker.png": checker,
    "ground.png": ground,
    "bricks.png": bricks,
    "gradient.png": gradient,
    "die.png": die_cross,
    "can.png": can,
}


def png_bytes(image: np.ndarray) -> bytes:
    """A float RGB image (h, w, 3), top row first, as PNG bytes (rounded and clamped to 0..255)."""
    from PIL import Image

    pixels = np.clip(np.rint(image), 0, 255).astype(np.uint8)
    out = io.BytesIO()
    Image.fromarray(pixels, "RGB").save(out, format="PNG")
    return out.getvalue()


# ---------------------------------------------------------------------- building


def _write_atomically(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)       # parallel builders each rename a whole file: never half a file


def build(folder: str | os.PathLike = HERE) -> list[Path]:
    """Write the models and textures under ``folder`` (``models/``, ``textures/``); returns the
    files (re)written, empty when everything was up to date.

    Raises:
        RuntimeError: the generator refused a command (its message is on stderr).
    """
    from generator.cli import main as generator

    folder = Path(folder)
    (folder / "models").mkdir(parents=True, exist_ok=True)
    (folder / "textures").mkdir(parents=True, exist_ok=True)
    written = []
    for command in MODELS:
        path = folder / "models" / model_name(command)
        fresh = path.with_name(f".{path.name}.{os.getpid()}.new")
        argv = [*command.split(), str(fresh)]
        with contextlib.redirect_stdout(io.StringIO()):  # "wrote .box_1_1.3d.123.new: ..."
            failed = generator(argv) != 0
        if failed:                               # the generator printed the error
            fresh.unlink(missing_ok=True)
            raise RuntimeError(f"generator {' '.join(argv[:-1])} failed")
        try:
            current = path.read_bytes() == fresh.read_bytes()
        except OSError:
            current = False
        if current:
            fresh.unlink()
            continue
        os.replace(fresh, path)
        print(f"wrote {path}")
        written.append(path)
    for name, draw in TEXTURES.items():
        path = folder / "textures" / name
        data = png_bytes(draw())
        try:
            if path.read_bytes() == data:
                continue
        except OSError:
            pass
        print(f"wrote {path}")
        _write_atomically(path, data)
        written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv in (["-h"], ["--help"]):
        print(__doc__.split("\n\n")[0])
        return 0
    if len(argv) > 1 or any(a.startswith("-") for a in argv):
        print("usage: python examples/build.py [FOLDER]", file=sys.stderr)
        return 2
    written = build(argv[0] if argv else HERE)
    print(f"{len(written)} file(s) written" if written else "everything up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
