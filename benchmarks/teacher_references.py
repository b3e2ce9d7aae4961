"""Our renders against the teacher's screenshots: a table of every scene, and the texture fit.

    python benchmarks/teacher_references.py [--backend soft|gl] [--fit]

The table: MAE per channel (0-255), the fraction of pixels more than 32 off, and the chamfer
distance (px) between foreground sets, for the default look (per-pixel Phong, trilinear
mipmaps) and, on phase 4, the teacher's fixed-function look (Gouraud, unmipmapped textures).
Models are regenerated with our generator and the teacher's plane and patch texture coordinates
(engine.render.reference).

--fit reproduces how those texture coordinates were found: for each textured object of
test_4_6, every swap and flip of its (s, t) is rendered and scored by the high-pass error over
that object's pixels (a blur removes the lighting differences, leaving the texture's own
detail); the best per object is the teacher's convention.  Needs ../shared.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from engine.ecs import load_scene  # noqa: E402
from engine.render import metrics  # noqa: E402
from engine.render.offscreen import render, render_frame  # noqa: E402
from engine.render.reference import TEACHER_LOOK, regenerate_scene, screenshot_of  # noqa: E402

SHARED = REPO.parent / "shared"


def scenes():
    folder = SHARED / "seed-tests" / "scenes"
    for xml in sorted(folder.glob("test_files_phase_*/test_*.xml")):
        yield (xml.stem, xml, *screenshot_of(xml))


def table(backend: str) -> None:
    scratch = Path(tempfile.mkdtemp())
    print(f"| scene | look | MAE | > 32 | chamfer px |   ({backend} backend, 512x512, t = 0)")
    print("|---|---|---|---|---|")
    for name, xml, png, ref in scenes():
        if name == "test_3_1":
            continue  # animated: tests/test_render_references.py fits its capture time
        reference, valid = metrics.load_reference(png, ref, return_valid=True)
        mask = metrics.corner_mask(*reference.shape[:2]) & valid
        scene = load_scene(regenerate_scene(xml, scratch, SHARED / "seed-tests" / "models"))
        looks = [("default", None)] + ([("teacher", TEACHER_LOOK)] if "_4_" in name else [])
        for look, options in looks:
            f = metrics.compare(render(scene, 0.0, backend=backend, options=options),
                                reference, mask)
            print(f"| {name} | {look} | {f['mae']:.2f} | {100 * f['frac_over_32']:.2f} % | "
                  f"{f['chamfer']:.2f} |")


def _blur(a: np.ndarray) -> np.ndarray:
    from PIL import Image, ImageFilter

    img = Image.fromarray(np.clip(a, 0, 255).astype(np.uint8))
    return np.asarray(img.filter(ImageFilter.GaussianBlur(4))).astype(float)


def _variants(uv: np.ndarray):
    for swap, flip_s, flip_t in itertools.product((False, True), repeat=3):
        s, t = (uv[:, 1], uv[:, 0]) if swap else (uv[:, 0], uv[:, 1])
        yield (f"{'(t, s)' if swap else '(s, t)'}{' flip s' if flip_s else ''}"
               f"{' flip t' if flip_t else ''}",
               np.stack([1 - s if flip_s else s, 1 - t if flip_t else t], axis=1))


def fit(backend: str) -> None:
    xml = SHARED / "seed-tests" / "scenes" / "test_files_phase_4" / "test_4_6.xml"
    reference = metrics.load_reference(xml.parent / "4_6.png", "4_6").astype(float)
    high = reference - _blur(reference)
    path = regenerate_scene(xml, Path(tempfile.mkdtemp()), SHARED / "seed-tests" / "models")
    base = load_scene(path)
    surfaces = dataclasses.replace(TEACHER_LOOK, axes=False, curves=False, lod=False)
    ids = render_frame(base, 0.0, options=surfaces, backend=backend).read_ids()
    labels = [label for label, _ in _variants(np.zeros((1, 2)))]
    print("High-pass MAE over each object's pixels for each variant of its texture coordinates "
          "(s, t) as regenerated (lower is better; * the best):\n")
    print("| model | pixels | " + " | ".join(labels) + " |")
    print("|---|---|" + "---|" * len(labels))
    for model, entity in enumerate(base.arrays.model_entity.tolist()):
        mesh_index = int(base.arrays.model_mesh[model])
        mesh = base.meshes.meshes[mesh_index]
        pixels = ids == entity
        if mesh.texcoords is None or pixels.sum() < 200:
            continue
        scores = []
        for _, uv in _variants(mesh.texcoords):
            scene = load_scene(path)
            scene.meshes.meshes[mesh_index].texcoords = uv
            image = render(scene, 0.0, options=surfaces, backend=backend).astype(float)
            scores.append(np.abs((image - _blur(image)) - high)[pixels].mean())
        best = int(np.argmin(scores))
        cells = [f"{v:.2f}{' *' if i == best else ''}" for i, v in enumerate(scores)]
        print(f"| {Path(base.meshes.names[mesh_index]).name} | {int(pixels.sum())} | "
              + " | ".join(cells) + " |")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--backend", default="soft")
    parser.add_argument("--fit", action="store_true", help="the texture-coordinate fit instead")
    args = parser.parse_args()
    if not SHARED.is_dir():
        print(f"needs the reference folder {SHARED}", file=sys.stderr)
        return 2
    (fit if args.fit else table)(args.backend)
    return 0


if __name__ == "__main__":
    sys.exit(main())
