"""Plain data and numpy kernels shared by the engine and the generator."""

from engine.core.errors import (
    BudgetError,
    EngineError,
    FormatError,
    PluginError,
    RegistryError,
    SourcePos,
    UsageError,
)
from engine.core.mesh import MeshData
from engine.core.normals import vertex_normals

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
