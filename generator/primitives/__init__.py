"""The built-in primitives, one module each (the original generator's set).

Every module follows one shape: a docstring stating the axis, winding and texture conventions,
then one function decorated with :func:`generator.registry.primitive`.

A module is imported when its primitive is asked for (``generator plane`` imports the plane
alone: issue 16 wants the generator started in 0.15 s), all of them when the registry is listed.
``from generator.primitives import sphere`` still works (module ``__getattr__``).
"""

import importlib

#: name -> (module, function), in the order ``generator list`` shows them (the assignment's).
MODULES = {
    "plane": ("plane", "plane"),
    "box": ("box", "box"),
    "sphere": ("sphere", "sphere"),
    "cone": ("cone", "cone"),
    "cylinder": ("cylinder", "cylinder"),
    "torus": ("torus", "torus"),
    "patch": ("bezier", "bezier_patches"),
    "mobiusStrip": ("mobius", "mobius_strip"),
    "kleinBottle": ("klein", "klein_bottle"),
    "gear": ("gear", "gear"),
}
_BY_FUNCTION = {function: module for module, function in MODULES.values()}


def builtin(name: str):
    """The built-in Primitive called ``name`` (its module imported now)."""
    return _function(*MODULES[name])


def _function(module: str, function: str):
    """Import ``module`` and bind the package's name ``function`` to the Primitive: importing
    a submodule binds its own name (``sphere``) in the package to the module."""
    prim = getattr(importlib.import_module(f"{__name__}.{module}"), function)
    globals()[function] = prim
    return prim


def __getattr__(attr: str):
    if attr in _BY_FUNCTION:
        return _function(_BY_FUNCTION[attr], attr)
    if attr == "BUILTINS":  # every one, in order
        return tuple(builtin(name) for name in MODULES)
    raise AttributeError(f"module {__name__!r} has no attribute {attr!r}")


__all__ = ["MODULES", "builtin"]
