"""File formats: models (``.3d``/OBJ), Bezier patches, scenes (XML read, built, written), and
atomic output."""

from engine.io.atomic import atomic_output
from engine.io.obj_read import parse_obj, read_obj
from engine.io.obj_write import encode_3d, write_3d
from engine.io.patch_file import PatchSet, parse_patch, read_patch
from engine.io.scene_build import SceneBuilder
from engine.io.scene_write import write_scene
from engine.io.scene_xml import read_scene

__all__ = [
    "PatchSet",
    "SceneBuilder",
    "atomic_output",
    "encode_3d",
    "parse_obj",
    "parse_patch",
    "read_obj",
    "read_patch",
    "read_scene",
    "write_3d",
    "write_scene",
]
