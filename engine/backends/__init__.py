"""Render backends: one interface (engine.backends.base.Backend), chosen at run time by name.

Backends are plugins in the entry-point group ``cgengine.backends`` -- the project's own ``soft``
and ``gl`` are registered there exactly as a third-party package registers its own (see
docs/PLUGINS.md).  An entry point is loaded (its module imported) only when that backend is
asked for, so the soft path never imports moderngl or pyglet.
"""

from __future__ import annotations

from importlib import metadata

from engine.core.errors import PluginError, RegistryError

ENTRY_POINT_GROUP = "cgengine.backends"
#: The order ``auto`` tries them in.
AUTO_ORDER = ("gl", "soft")


def _entry_points() -> dict[str, metadata.EntryPoint]:
    return {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}


def names() -> list[str]:
    return sorted(_entry_points())


def backend_class(name: str):
    """The backend class registered as ``name``.  Raises RegistryError or PluginError."""
    from engine.backends.base import Backend

    eps = _entry_points()
    if name not in eps:
        raise RegistryError(f"unknown backend '{name}' (available: {', '.join(sorted(eps)) or 'none'})")
    try:
        cls = eps[name].load()
    except Exception as exc:  # noqa: BLE001 - a plugin's import failure, reported by name
        raise PluginError(f"backend '{name}' ({eps[name].value}) failed to load: "
                          f"{type(exc).__name__}: {exc}") from None
    if not (isinstance(cls, type) and issubclass(cls, Backend)):
        raise PluginError(f"backend '{name}' ({eps[name].value}) is not an engine.backends.base.Backend")
    return cls


def describe() -> list[tuple[str, bool, str]]:
    """(name, can it run here, why not / where it comes from) for every registered backend."""
    out = []
    for name, ep in sorted(_entry_points().items()):
        try:
            ok, why = backend_class(name).availability()
        except (RegistryError, PluginError) as exc:
            ok, why = False, str(exc)
        out.append((name, ok, why or ep.value))
    return out


def choose(name: str):
    """The class for ``name``; 'auto' tries AUTO_ORDER and returns (class, message saying which
    runs and why).  Raises RegistryError when nothing can run, naming every reason."""
    if name != "auto":
        cls = backend_class(name)
        ok, why = cls.availability()
        if not ok:
            raise RegistryError(f"backend '{name}' cannot run here: {why}")
        return cls, f"using the {name} backend"
    reasons = []
    registered = _entry_points()
    for candidate in AUTO_ORDER:
        if candidate not in registered:
            reasons.append(f"{candidate}: not installed")
            continue
        try:
            cls = backend_class(candidate)
            ok, why = cls.availability()
        except (RegistryError, PluginError) as exc:
            ok, why = False, str(exc)
        if ok:
            note = f"; {'; '.join(reasons)}" if reasons else ""
            return cls, f"using the {candidate} backend{note}"
        reasons.append(f"{candidate}: {why}")
    raise RegistryError("no backend can run here (" + "; ".join(reasons) + ")")
