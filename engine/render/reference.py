"""Rebuilding the teacher's test scenes with this project's own models, for validation.

Each teacher scene names its models by relative path (``../../models/box_2_3.3d``) and gives the
generator command that makes each one in a comment (``<!-- generator box 2 3 box_2_3.3d -->``).
The screenshots were taken with models made that way, so the faithful comparison regenerates
every model with our generator into a scratch copy of the folder layout (the XML files copied,
the textures linked) and renders from there.  (The original program's own model files in
seed-tests/models triangulate box faces along the other diagonal, which shows in wireframe.)

The teacher's own generator was not shipped.  Its texture conventions were fitted on 4_6.png (the
high-pass error over each object's pixels, every swap and flip of the two coordinates tried; a
sharp optimum each time, see docs/REFERENCES.md): plane ``(x/L + 1/2, 1/2 - z/L)``, Bezier patch
``(1 - v, 1 - u)``, box, sphere and cone as read from outside.  Those are this generator's
default ("readable") layouts, so the scenes are rebuilt with the models any user would make; the
original generator's layouts (``--uv original``) differ on the plane, the patch and the box.
The screenshots' other two traits, Gouraud shading and unmipmapped textures, are render options:
``TEACHER_LOOK``.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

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


def regenerate_scene(scene: Path, scratch: Path, patch_folder: Path, uv: str = "readable") -> Path:
    """Copy ``scene`` into ``ROOT/scenes/<phase>/``, generate its models into ``ROOT/models``
    with our generator in texture layout ``uv`` (``--uv``), link ``ROOT/textures`` to the
    scene's textures, and return the copy's path.  ROOT is ``scratch/<uv>-uv``, so one scratch
    folder serves both layouts; models already there are reused.  ``patch_folder`` holds the
    .patch files the commands name."""
    scene = Path(scene)
    scratch = Path(scratch) / f"{uv}-uv"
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
        if args[0] not in registry:  # e.g. "generator 2 3 box_2_3.3d": name from file
            args.insert(0, output.split("_", 1)[0])
        if args[0] == "patch":
            args[1] = str(patch_folder / Path(args[1]).name)
        if not (models / output).exists():
            generate(registry, args[0], [*args[1:], str(models / output), "--uv", uv])
    return target
