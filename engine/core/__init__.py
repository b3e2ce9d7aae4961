"""Plain data and numpy kernels shared by the engine and the generator.

The error classes are imported eagerly (they need nothing); the mesh names on first use
(PEP 562), so a module that only raises UsageError does not import numpy.
"""

from importlib import import_module

from engine.core.errors import (
    BudgetError,
    EngineError,
    FormatError,
    PluginError,
    RegistryError,
    SourcePos,
    UsageError,
)

_WHERE = {"MeshData": "engine.core.mesh", "vertex_normals": "engine.core.normals"}

__all__ = [
    "BudgetError",
    "EngineError",
    "FormatError",
    "MeshData",
    "PluginError",
    "RegistryError",
    "SourcePos",
    "UsageError",
    "vertex_normals",
]


def __getattr__(name: str):
    if name in _WHERE:
        value = getattr(import_module(_WHERE[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'engine.core' has no attribute '{name}'")


def __dir__():
    return sorted(set(globals()) | set(_WHERE))
