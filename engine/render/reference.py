"""Rebuilding the teacher's test scenes with this project's own models, for validation.

Each teacher scene names its models by relative path (``../../models/box_2_3.3d``) and gives the
generator command that makes each one in a comment (``<!-- generator box 2 3 box_2_3.3d -->``).
The screenshots were taken with models made that way, so the faithful comparison regenerates
every model with our generator into a scratch copy of the folder layout (the XML files copied,
the textures linked) and renders from there.  (The original program's own model files in
seed-tests/models triangulate box faces along the other diagonal, which shows in wireframe.)
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

from generator.cli import generate
from generator.registry import default_registry

_COMMAND = re.compile(r"<!--\s*generator\s+([^>]*?)\s*-->")


def generator_commands(xml_text: str) -> list[list[str]]:
    """The generator command lines in a scene's comments (words after 'generator')."""
    return [m.group(1).split() for m in _COMMAND.finditer(xml_text)]


def regenerate_scene(scene: Path, scratch: Path, patch_folder: Path) -> Path:
    """Copy ``scene`` into ``scratch/scenes/<phase>/``, generate its models into
    ``scratch/models`` with our generator, link ``scratch/textures`` to the scene's textures,
    and return the copy's path.  ``patch_folder`` holds the .patch files the commands name."""
    scene = Path(scene)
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
            generate(registry, args[0], [*args[1:], str(models / output)])
    return target
