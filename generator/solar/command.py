"""``generator solarSystem [SUN ROCKY GAS TIME] DIR [--seed N] [--asteroids N]``.

The argument order is the original's (SEED_FEATURES section 1): the folder alone, or the four
scales then the folder; every scale defaults to 1.  Sizes scale the Sun, the rocky bodies
(rocky planets, moons, asteroids, the comet) and the gas giants (with their moons' distances);
the time scale multiplies every period (2 is half speed, 0 freezes the scene).  ``--seed`` picks
the random layout and textures (the same seed gives byte-identical files; the default 10 is the
original's), ``--asteroids`` the number of belt bodies (by default the whole scene has the
original's 4016 models).

Everything is generated into a hidden temporary folder beside DIR, then renamed to DIR, so an
error, Ctrl-C or a kill never leaves a half-written folder (a kill may leave the hidden
``.DIR.*.tmp`` behind, never a partial DIR).  When DIR already exists, its files
of the same names are replaced one by one (each atomically, ``scene.xml`` last) and other files
are left alone.  Bad arguments are a one-line :class:`UsageError` (exit code 2 in the CLI).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from engine.core.errors import UsageError
from engine.io.obj_write import write_3d
from generator.params import Float
from generator.registry import Registry, default_registry
from generator.solar import meshes
from generator.solar.bodies import (
    BELTS, DEFAULT_ASTEROIDS, MOONS, PLANETS, RINGS_INNER, RINGS_OUTER, RINGS_TEXTURE,
    other_models,
)
from generator.solar.layout import SolarOptions, build_scene, stream
from generator.solar.textures import make_texture, save_png

NAME = "solarSystem"
USAGE = f"{NAME} [SUN ROCKY GAS TIME] DIR [--seed N] [--asteroids N]"
SUMMARY = "a solar-system scene folder: scene.xml with its models and textures"
MAX_ASTEROIDS = 200_000
MAX_SEED = 2**63 - 1
#: Largest size and time scales: beyond them bodies swallow their neighbours' orbits or stand
#: still for days, and products of scales could overflow.
MAX_SCALE = 1000.0
MAX_TIME_SCALE = 1e6

_SCALES = (Float("sun", "size scale of the Sun"),
           Float("rocky", "size scale of rocky planets, moons, asteroids and the comet"),
           Float("gas", "size scale of the gas giants and their moons' orbits"),
           Float("time", "multiplier of every period (0: nothing moves)", positive=False,
                 minimum=0.0))
_OPTIONS = {"--seed": ("seed", MAX_SEED), "--asteroids": ("asteroids", MAX_ASTEROIDS)}

#: Texture sizes (width, height): planets and the Sun, moons and small bodies, the rings.
PLANET_SIZE, MOON_SIZE, RING_SIZE = (512, 256), (256, 128), (512, 8)


def help_text() -> str:
    lines = [f"usage: generator {USAGE}", "", SUMMARY, "", "arguments:"]
    for p in _SCALES:
        lines.append(f"  {p.name.upper():<16}{p.help} (default 1; {p.constraint})")
    lines += [f"  {'DIR':<16}the folder to write (its parent must exist)", "", "options:",
              f"  {'--seed N':<16}random layout and textures (default 10; same seed, same bytes)",
              (f"  {'--asteroids N':<16}bodies in the asteroid and Kuiper belts (default "
               f"{DEFAULT_ASTEROIDS}: 4016 models in all; at most {MAX_ASTEROIDS})")]
    return "\n".join(lines)


def parse_solar_arguments(words: list[str]) -> tuple[SolarOptions, Path]:
    """(options, folder) from the words after ``solarSystem``.  Raises UsageError."""
    values: dict = {}
    positional = []
    it = iter(words)
    for word in it:
        key, eq, inline = word.partition("=")
        if key in _OPTIONS:
            field, top = _OPTIONS[key]
            text = inline if eq else next(it, None)
            if text is None:
                raise UsageError(f"{NAME}: {key} needs a value, e.g. {key} 7")
            digits = text.strip()
            if not (digits.isascii() and digits.isdigit()) or int(digits) > top:
                raise UsageError(f"{NAME}: {key} takes an integer from 0 to {top}, got '{text}'")
            values[field] = int(digits)
        elif word.startswith("--"):
            raise UsageError(f"{NAME}: unknown option '{word}' (expected --seed N or "
                             "--asteroids N)")
        else:
            positional.append(word)
    if len(positional) not in (1, 5):
        raise UsageError(f"{NAME} takes DIR or SUN ROCKY GAS TIME DIR, got {len(positional)} "
                         f"argument{'s' if len(positional) != 1 else ''}; usage: generator {USAGE}")
    *scales, folder = positional
    for param, word in zip(_SCALES, scales, strict=False):
        value = param.convert(word, NAME)
        top = MAX_TIME_SCALE if param.name == "time" else MAX_SCALE
        if value > top:
            raise UsageError(f"{NAME}: {param.name} must be at most {top:g}, got {word}")
        values[param.name] = value
    if not folder.strip():
        raise UsageError(f"{NAME}: DIR is empty")
    return SolarOptions(**values), Path(folder)


def _textures(folder: Path, seed: int) -> int:
    """Write every texture; returns how many."""
    jobs = [("sun", PLANET_SIZE, ("sun", {}))]
    jobs += [(p.name.lower(), PLANET_SIZE, p.texture) for p in PLANETS]
    jobs += [(m.name.lower(), MOON_SIZE, m.texture) for m in MOONS]
    jobs += [(b.name, MOON_SIZE, b.texture) for b in BELTS]
    jobs += [("rings", RING_SIZE, RINGS_TEXTURE),
             ("comet", MOON_SIZE, ("ice", {"stops": [(0, (90, 95, 100)), (1, (200, 210, 220))],
                                           "cracks": 0.3, "craters": 8}))]
    for name, size, (kind, params) in jobs:
        image = make_texture(kind, stream(seed, "texture", name), size, **params)
        save_png(folder / f"{name}.png", image)
    return len(jobs)


def _models(folder: Path, registry: Registry, seed: int) -> int:
    """Write the shared models (and the comet's patch file); returns how many models."""
    s = meshes.SPHERE
    write_3d(folder / "sphere.3d", meshes.sphere(registry),
             f"sphere {s['radius']:g} {s['slices']} {s['stacks']}")
    a = meshes.ASTEROID
    write_3d(folder / "asteroid.3d", meshes.asteroid(registry, stream(seed, "mesh", "asteroid")),
             f"sphere {a['radius']:g} {a['slices']} {a['stacks']}, displaced (seed {seed})")
    write_3d(folder / "ring.3d", meshes.ring(registry, RINGS_INNER, RINGS_OUTER),
             f"ring {RINGS_INNER:g} {RINGS_OUTER:g} {meshes.RING_SLICES}")
    write_3d(folder / "comet.3d", meshes.comet(registry, folder / "comet.patch",
                                               stream(seed, "mesh", "comet")),
             f"patch comet.patch {meshes.COMET_TESSELLATION}")
    t = meshes.TAIL
    write_3d(folder / "tail.3d", meshes.tail(registry),
             f"cone {t['radius']:g} {t['height']:g} {t['slices']} {t['stacks']}")
    return 5


def _generate(folder: Path, opt: SolarOptions, registry: Registry) -> dict:
    models = _models(folder, registry, opt.seed)
    textures = _textures(folder, opt.seed)
    scene, sectors = build_scene(folder / "scene.xml", opt)
    comment = (f"{NAME} {opt.sun:g} {opt.rocky:g} {opt.gas:g} {opt.time:g} (seed {opt.seed}, "
               f"{opt.asteroids} asteroids)")
    scene.write(comment=comment)
    return {"mesh_files": models, "textures": textures, "sectors": sectors}


def _publish(tmp: Path, target: Path) -> None:
    """Move the finished folder into place (see the module docstring)."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)           # mkdtemp makes 0700; give what mkdir would
    if not target.exists():
        try:
            os.rename(tmp, target)
            return
        except OSError:
            if not target.is_dir():
                raise
    names = sorted(os.listdir(tmp), key=lambda n: (n == "scene.xml", n))
    for name in names:
        if (target / name).is_dir():
            raise UsageError(f"cannot write {target / name}: it is a directory")
    for name in names:
        os.replace(tmp / name, target / name)
    os.rmdir(tmp)


def write_solar_system(directory: str | os.PathLike, opt: SolarOptions | None = None,
                       registry: Registry | None = None) -> dict:
    """Generate the scene folder ``directory``; returns counts for the summary.

    Raises:
        UsageError: the folder's parent does not exist, ``directory`` is a file, or it cannot
            be written.
    """
    target = Path(directory)
    if target.exists() and not target.is_dir():
        raise UsageError(f"cannot write {target}: it is a file, not a folder")
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise UsageError(f"cannot create {target}: folder {parent} does not exist")
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name or 'solar'}.", suffix=".tmp",
                                    dir=parent))
    except OSError as exc:
        raise UsageError(f"cannot create {target}: {exc.strerror or exc}") from None
    try:
        summary = _generate(tmp, opt or SolarOptions(), registry or default_registry())
        _publish(tmp, target)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise UsageError(f"cannot write {target}: {exc.strerror or exc}") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return summary


def solar_command(words: list[str], registry: Registry | None = None) -> str:
    """Run ``generator solarSystem ...``; returns the summary line.  Raises UsageError."""
    opt, folder = parse_solar_arguments(words)
    summary = write_solar_system(folder, opt, registry)
    return (f"wrote {folder}: {opt.asteroids + other_models()} models ({opt.asteroids} belt "
            f"bodies in {summary['sectors']} sectors), scene.xml, {summary['mesh_files']} model "
            f"files, {summary['textures']} textures")
