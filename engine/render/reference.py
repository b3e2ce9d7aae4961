"""Rebuilding the teacher's test scenes with this project's own models, for validation.

Each teacher scene names its models by relative path (``../../models/box_2_3.3d``) and gives the
generator command that makes each one in a comment (``<!-- generator box 2 3 box_2_3.3d -->``).
The screenshots were taken with models made that way, so the faithful comparison regenerates
every model with our generator into a scratch copy of the folder layout (the XML files copied,
the textures linked) and renders from there.  (The original program's own model files in
seed-tests/models triangulate box faces along the other diagonal, which shows in wireframe.)

The teacher's own generator was not shipped, and it differs from the original's in two texture
conventions, which only the textured scene (4_6) shows.  Fitted on 4_6.png (the high-pass error
over each object's pixels, every swap and flip of the two coordinates tried; a sharp optimum
each time, see docs/REFERENCES.md):

* plane: ``(s, t) = (x/L + 1/2, 1/2 - z/L)`` (the original's is ``(z/L + 1/2, x/L + 1/2)``);
* Bezier patch: ``(s, t) = (1 - v, 1 - u)`` per patch (the original's is ``(u, v)``).

The box, sphere and cone are the original's.  ``regenerate_scene(..., teacher_uv=True)`` (the
default) writes the plane and patch models with the teacher's; geometry is untouched.  The
screenshots' other two traits, Gouraud shading and unmipmapped textures, are render options:
``TEACHER_LOOK``.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import numpy as np

from engine.core.frame import RenderOptions
from generator.cli import generate
from generator.registry import default_registry

#: How the teacher's phase-4 screenshots were drawn: Gouraud, unmipmapped (GL_LINEAR) textures.
TEACHER_LOOK = RenderOptions(shading="gouraud", texture_filter="bilinear")

_COMMAND = re.compile(r"<!--\s*generator\s+([^>]*?)\s*-->")


def generator_commands(xml_text: str) -> list[list[str]]:
    """The generator command lines in a scene's comments (words after 'generator')."""
    return [m.group(1).split() for m in _COMMAND.finditer(xml_text)]


def screenshot_of(scene: Path) -> tuple[Path, str]:
    """The teacher's screenshot of ``scene`` (test_4_N.xml's is 4_N.png, the others share the
    scene's name) and its name for ``metrics.load_reference``."""
    scene = Path(scene)
    name = scene.stem.replace("test_4_", "4_")
    return scene.with_name(f"{name}.png"), name


def teacher_texcoords(name: str, mesh):
    """``mesh`` with the teacher's texture coordinates for primitive ``name`` (see the module
    docstring), in place; other primitives are returned as they are."""
    if mesh.texcoords is None:
        return mesh
    if name == "plane":
        p = mesh.positions
        lo, span = p.min(axis=0), np.ptp(p, axis=0)
        span[span == 0] = 1.0
        mesh.texcoords = np.stack([(p[:, 0] - lo[0]) / span[0],
                                   1.0 - (p[:, 2] - lo[2]) / span[2]], axis=1)
    elif name == "patch":
        uv = mesh.texcoords
        mesh.texcoords = np.stack([1.0 - uv[:, 1], 1.0 - uv[:, 0]], axis=1)
    return mesh


def regenerate_scene(scene: Path, scratch: Path, patch_folder: Path,
                     teacher_uv: bool = True) -> Path:
    """Copy ``scene`` into ``ROOT/scenes/<phase>/``, generate its models into ``ROOT/models``
    with our generator (with the teacher's plane and patch texture coordinates unless
    ``teacher_uv`` is False), link ``ROOT/textures`` to the scene's textures, and return the
    copy's path.  ROOT is ``scratch/teacher-uv`` or ``scratch/generator-uv``, so one scratch
    folder serves both kinds; models already there are reused.  ``patch_folder`` holds the
    .patch files the commands name."""
    scene = Path(scene)
    scratch = Path(scratch) / ("teacher-uv" if teacher_uv else "generator-uv")
    phase_dir = scratch / "scenes" / scene.parent.name
    phase_dir.mkdir(parents=True, exist_ok=True)
    target = phase_dir / scene.name
    shutil.copyfile(scene, target)
    models = scratch / "models"
    models.mkdir(exist_ok=True)
    textures = scratch / "textures"
    source_textures = scene.parent.parent.parent / "textures"
    if not textures.exists() and source_textures.is_dir():
        os.symlink(source_textures.resolve(), textures)
    registry = default_registry()
    for words in generator_commands(scene.read_text()):
        *args, output = words
        if not args:
            continue
        if args[0] not in registry.entries:  # e.g. "generator 2 3 box_2_3.3d": name from file
            args.insert(0, output.split("_", 1)[0])
        if args[0] == "patch":
            args[1] = str(patch_folder / Path(args[1]).name)
        if not (models / output).exists():
            name = args[0]
            generate(registry, name, [*args[1:], str(models / output)],
                     transform=(lambda mesh, name=name: teacher_texcoords(name, mesh))
                     if teacher_uv else None)
    return target
