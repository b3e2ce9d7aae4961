"""The memory budget's factors, measured again: each figure is the peak resident memory (VmHWM)
of a fresh ``engine`` process, less the same process on a scene without the thing measured.

    python benchmarks/bench_memory.py

Prints, beside the constants in engine/io/budget.py and engine/render/offscreen.py: bytes per
byte of model file while loading, bytes per texture pixel per backend, bytes per frame pixel per
backend.  Estimates should stay at or above what is measured.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

from engine.io.budget import MODEL_KEPT_PER_BYTE, TEXTURE_BACKEND_PER_PIXEL, parse_bytes
from engine.io.budget import TEXTURE_DECODED_PER_PIXEL
from engine.render.offscreen import BYTES_PER_PIXEL

_PEAK = ("import sys; from engine.cli import main; code = main(sys.argv[1:]); "
         "hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')][0]; "
         "print(int(hwm.split()[1]) * 1024, file=sys.stderr); sys.exit(code)")


def peak(folder: Path, scene: str, backend: str, size: str = "64x64") -> int:
    done = subprocess.run([sys.executable, "-c", _PEAK, "render", scene, "-o", "out.png",
                           "--backend", backend, "--size", size], cwd=folder,
                          capture_output=True, text=True, timeout=600)
    if done.returncode != 0:
        raise RuntimeError(done.stderr)
    return int(done.stderr.strip().splitlines()[-1])


def scene(folder: Path, name: str, models: str) -> str:
    (folder / name).write_text(f"<world><window width='64' height='64'/><lights><light "
                               f"type='point' posX='1' posY='2' posZ='3'/></lights><group>"
                               f"<models>{models}</models></group></world>")
    return name


def main() -> int:
    from generator.cli import main as generator_main

    folder = Path(tempfile.mkdtemp())
    generator_main(["box", "1", "1", str(folder / "box.3d")])
    generator_main(["sphere", "1", "300", "300", str(folder / "sphere.3d")])
    side = 4096
    Image.fromarray(np.random.default_rng(1).integers(0, 255, (side, side, 3), np.uint8)).save(
        folder / "tex.png")
    base = scene(folder, "base.xml", "<model file='box.3d'/>")
    model = scene(folder, "model.xml", "<model file='sphere.3d'/>")
    textured = scene(folder, "tex.xml", "<model file='box.3d'><texture file='tex.png'/></model>")
    file_bytes = os.path.getsize(folder / "sphere.3d")
    print("| measure | backend | measured | estimate |")
    print("|---|---|---|---|")
    for backend in ("soft", "gl"):
        zero = peak(folder, base, backend)
        loading = (peak(folder, model, backend) - zero) / file_bytes
        parse = parse_bytes(file_bytes) / file_bytes  # the reader that reads this file
        print(f"| loading a model, bytes per file byte | {backend} | {loading:.1f} | "
              f"{parse + MODEL_KEPT_PER_BYTE:g} (parse {parse:g}, kept {MODEL_KEPT_PER_BYTE}) |")
        texture = (peak(folder, textured, backend) - zero) / side**2
        print(f"| a texture, bytes per pixel | {backend} | {texture:.1f} | "
              f"{TEXTURE_DECODED_PER_PIXEL + TEXTURE_BACKEND_PER_PIXEL[backend]} |")
        small, big = peak(folder, base, backend, "1024x1024"), peak(folder, base, backend,
                                                                  "3072x3072")
        frame = (big - small) / (3072**2 - 1024**2)
        print(f"| a frame, bytes per pixel (a small scene) | {backend} | {frame:.1f} | "
              f"{BYTES_PER_PIXEL[backend]} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
