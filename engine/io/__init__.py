"""File formats: models (``.3d``/OBJ), Bezier patches, scenes (XML read, built, written), and
atomic output.

The names below are imported on first use (PEP 562), so ``import engine.io.atomic`` -- what the
generator needs -- does not load lxml and the scene modules (about 0.1 s of a cold start).
"""

from importlib import import_module

#: public name -> the module defining it
_WHERE = {
    "atomic_output": "engine.io.atomic",
    "parse_obj": "engine.io.obj_read",
    "read_obj": "engine.io.obj_read",
    "encode_3d": "engine.io.obj_write",
    "write_3d": "engine.io.obj_write",
    "PatchSet": "engine.io.patch_file",
    "parse_patch": "engine.io.patch_file",
    "read_patch": "engine.io.patch_file",
    "SceneBuilder": "engine.io.scene_build",
    "write_scene": "engine.io.scene_write",
    "read_scene": "engine.io.scene_xml",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name in _WHERE:
        value = getattr(import_module(_WHERE[name]), name)
        globals()[name] = value  # looked up once
        return value
    raise AttributeError(f"module 'engine.io' has no attribute '{name}'")


def __dir__():
    return sorted(set(globals()) | set(_WHERE))
