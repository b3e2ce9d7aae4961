"""The model generator: primitives (built-in and plugins) written as ``.3d`` files.

Use ``generator --help`` on the command line, or from Python::

    from generator import default_registry
    mesh = default_registry().get("sphere")(radius=1.0, slices=32, stacks=16)
"""

from generator.params import Flag, Float, Int, Param, Path
from generator.registry import ENTRY_POINT_GROUP, Primitive, Registry, default_registry, primitive

__all__ = [
    "ENTRY_POINT_GROUP",
    "Flag",
    "Float",
    "Int",
    "Param",
    "Path",
    "Primitive",
    "Registry",
    "default_registry",
    "primitive",
]
