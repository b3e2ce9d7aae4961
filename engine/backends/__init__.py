"""Render backends: one interface (engine.backends.base.Backend), chosen at run time by name.

Backends are plugins in the entry-point group ``cgengine.backends`` -- the project's own ``soft``
and ``gl`` are registered there as a third-party package registers its own (see
docs/PLUGINS.md).  A backend's module is imported only when that backend is asked for, so the
soft path never imports moderngl or pyglet.  The project's own two are found by name without
scanning the installed packages' entry points (importing importlib.metadata and reading every
package's metadata took 20-35 ms of each ``engine render``); a plugin cannot take their names,
as a generator plugin cannot take a built-in primitive's.
"""

from __future__ import annotations

from engine.core.errors import PluginError, RegistryError

ENTRY_POINT_GROUP = "cgengine.backends"
#: The order ``auto`` tries them in.
AUTO_ORDER = ("gl", "soft")
#: The project's own backends, as its pyproject.toml registers them.
BUILTIN = {"soft": "engine.backends.soft:SoftBackend", "gl": "engine.backends.gl:GLBackend"}


class _Builtin:
    """A built-in backend's entry, loaded as an entry point is (``value``, ``load()``)."""

    def __init__(self, name: str, value: str):
        self.name, self.value = name, value

    def load(self):
        import importlib

        module, attr = self.value.split(":")
        return getattr(importlib.import_module(module), attr)


def _entry_points(name: str | None = None) -> dict:
    """name -> entry (an importlib.metadata EntryPoint, or a built-in's :class:`_Builtin`).
    With ``name`` a built-in one, only that one (the installed packages are not scanned)."""
    if name in BUILTIN:
        return {name: _Builtin(name, BUILTIN[name])}
    from importlib import metadata

    eps = {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)
           if ep.name not in BUILTIN}
    return {**{n: _Builtin(n, v) for n, v in BUILTIN.items()}, **eps}


def names() -> list[str]:
    return sorted(_entry_points())


def backend_class(name: str):
    """The backend class registered as ``name``.  Raises RegistryError or PluginError."""
    from engine.backends.base import Backend

    eps = _entry_points(name)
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
    for candidate in AUTO_ORDER:  # the project's own: always there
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
