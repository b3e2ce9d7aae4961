"""File formats: models (``.3d``/OBJ), Bezier patches, and atomic output."""

from engine.io.atomic import atomic_output
from engine.io.obj_read import parse_obj, read_obj
from engine.io.obj_write import encode_3d, write_3d
from engine.io.patch_file import PatchSet, parse_patch, read_patch

__all__ = [
    "PatchSet",
    "atomic_output",
    "encode_3d",
    "parse_obj",
    "parse_patch",
    "read_obj",
    "read_patch",
    "write_3d",
]
