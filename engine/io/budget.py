"""What a scene will cost in memory, estimated from file sizes and image headers (or the texture
cache's entries of them) before any of it is parsed or decoded, and refused in one line when it
is over the budget.

The factors are measured (``python benchmarks/bench_memory.py`` prints them again): parsing a
model peaks at about 20 times its file on the slow path (text to float64 arrays, vertex
de-duplication) and about 3 times with the compiled scanner (engine.io.obj_scan, files of
2 MiB and more when numba is installed; benchmarks/bench_model_loading.py); a
loaded model keeps about 2.7 times its file (meshes and their levels of detail); a texture is
kept as RGBA8, and each backend adds its own copy (soft: a float32 mip chain; gl: the upload and
its mipmaps).  The frame's buffers per pixel are in engine.render.offscreen.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field

from engine.core.errors import BudgetError
from engine.core.memory import MEMORY_BUDGET

#: peak bytes while one model file is parsed, per byte of the file: the slow path, and the
#: compiled scanner (engine.io.obj_scan)
MODEL_PARSE_PER_BYTE = 21
MODEL_SCAN_PER_BYTE = 3


def parse_bytes(size: int) -> int:
    """The peak while a model file of ``size`` bytes is parsed, by the reader that will read
    it."""
    from engine.io import obj_scan

    fast = size >= obj_scan.MIN_BYTES and obj_scan.available()  # as obj_scan.scan decides
    return size * (MODEL_SCAN_PER_BYTE if fast else MODEL_PARSE_PER_BYTE)
#: bytes a loaded model keeps, per byte of its file
MODEL_KEPT_PER_BYTE = 3
#: bytes per pixel of a decoded texture (RGBA8), and per pixel each backend adds to it
TEXTURE_DECODED_PER_PIXEL = 4
TEXTURE_BACKEND_PER_PIXEL = {"soft": 42, "gl": 12}


@dataclass(slots=True)
class AssetCost:
    """The models' and textures' sizes of one scene (distinct files only)."""

    model_bytes: dict[str, int] = field(default_factory=dict)     # key -> file size
    texture_pixels: dict[str, int] = field(default_factory=dict)  # key -> pixels kept
    decode_pixels: dict[str, int] = field(default_factory=dict)   # key -> pixels decoded

    def load_bytes(self) -> int:
        """The estimated peak while the scene loads: the largest model being parsed, every
        model and texture kept, and the largest texture being decoded."""
        models = self.model_bytes.values()
        parse = max((parse_bytes(size) for size in models), default=0)
        kept = sum(models) * MODEL_KEPT_PER_BYTE
        textures = sum(self.texture_pixels.values()) * TEXTURE_DECODED_PER_PIXEL
        decode = max(self.decode_pixels.values(), default=0) * TEXTURE_DECODED_PER_PIXEL
        return parse + kept + textures + decode

    def largest(self) -> str:
        """The biggest contributor, for the message."""
        items = [(parse_bytes(size), f"model {key}") for key, size in
                 self.model_bytes.items()]
        items += [(px * TEXTURE_DECODED_PER_PIXEL, f"texture {key}") for key, px in
                  self.texture_pixels.items()]
        return max(items)[1] if items else "nothing"


def texture_backend_bytes(backend: str, pixels: int) -> int:
    """What a backend adds for textures of ``pixels`` pixels in all (its copies, mipmaps)."""
    return pixels * TEXTURE_BACKEND_PER_PIXEL.get(backend, TEXTURE_BACKEND_PER_PIXEL["soft"])


def _gib(n: int) -> str:
    return f"{n / 2**30:,.1f} GiB"


def check_scene(cost: AssetCost, path, backend: str | None = None) -> None:
    """Refuse a scene whose loading (and, with ``backend``, that backend's copies of its
    textures) would pass MEMORY_BUDGET.  Raises BudgetError."""
    need = cost.load_bytes()
    if backend is not None:
        need += texture_backend_bytes(backend, sum(cost.texture_pixels.values()))
    if need > MEMORY_BUDGET:
        drawing = f" and drawing with the {backend} backend" if backend else ""
        raise BudgetError(f"{os.fspath(path)}: loading{drawing} would need about {_gib(need)} "
                          f"of memory "
                          f"(budget {_gib(MEMORY_BUDGET)}; "
                          f"{_count(len(cost.model_bytes), 'model')} of "
                          f"{sum(cost.model_bytes.values()) / 2**20:,.0f} MiB, "
                          f"{_count(len(cost.texture_pixels), 'texture')} of "
                          f"{sum(cost.texture_pixels.values()) / 1e6:,.0f} Mpixels; the largest: "
                          f"{cost.largest()})")


def _count(n: int, what: str) -> str:
    return f"{n} {what}{'' if n == 1 else 's'}"


def texture_pixels(path) -> tuple[int, int]:
    """(pixels kept, pixels decoded) of an image, from its header only (or from the texture
    cache's entry for it, which is read back instead of decoding); (0, 0) when it cannot be
    read (the load warns then and uses the fallback texture)."""
    from engine.io import texture_cache

    kept = texture_cache.kept_pixels(path)
    if kept is not None:
        return kept, kept
    from PIL import Image

    from engine.io.assets import MAX_TEXTURE_PIXELS, MAX_TEXTURE_SIDE
    from engine.io.inputs import open_input

    try:
        handle, _ = open_input(path)
        with handle, warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # sizes checked here
            with Image.open(handle) as img:
                width, height = img.size
    except Exception:  # noqa: BLE001 - unreadable, or a header Pillow cannot parse: the load says so
        return 0, 0
    decoded = width * height
    if decoded > MAX_TEXTURE_PIXELS:  # refused by the loader without decoding
        return 0, 0
    scale = min(1.0, MAX_TEXTURE_SIDE / max(width, height, 1))
    return int(width * scale) * int(height * scale), decoded
