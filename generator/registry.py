"""The one registry of primitives: built-ins plus those that packages add through entry points.

A primitive is a generating function plus its declared parameters (see :mod:`generator.params`),
made with the :func:`primitive` decorator.  Third-party packages publish primitives in the entry
point group ``cgengine.primitives``; each entry point names a :class:`Primitive` object::

    [project.entry-points."cgengine.primitives"]
    star = "my_package.star:star"

The in-repository ``plugins`` package is registered the same way and no other (docs/PLUGINS.md).
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from dataclasses import dataclass, field

from engine.core.errors import PluginError, RegistryError, UsageError
from engine.core.mesh import MeshData
from generator.params import Param

ENTRY_POINT_GROUP = "cgengine.primitives"

#: Texture layouts a primitive can be written with (``generator ... --uv LAYOUT``).  "readable":
#: the one convention of every primitive (README, "Texture layouts"): seen from outside, s grows
#: to the right and t upwards.  "original": the original generator's layouts, for textures painted
#: for them; only primitives whose layout changed declare it (``original_uv``), the others write
#: their one layout under either name.
UV_LAYOUTS = ("readable", "original")

log = logging.getLogger("generator")


@dataclass(frozen=True, slots=True)
class Primitive:
    """A named generator of :class:`MeshData`.

    generate:
        called with one keyword argument per parameter, returns the mesh.
    estimate:
        called with the same arguments, returns ``(vertices, triangles)`` cheaply, so that a
        tessellation beyond the memory budget is refused before any work.
    check:
        optional; called with the same arguments, raises UsageError for combinations the
        individual constraints cannot express (e.g. an inner radius above the outer one).
    original_uv:
        whether ``generate`` also takes ``uv="readable" | "original"`` (see UV_LAYOUTS).
    """

    name: str
    summary: str
    params: tuple[Param, ...]
    generate: Callable[..., MeshData]
    estimate: Callable[..., tuple[int, int]]
    check: Callable[..., None] | None = None
    source: str = "built-in"
    original_uv: bool = False

    @property
    def usage(self) -> str:
        return " ".join([self.name, *(p.metavar for p in self.params), "OUTPUT"])

    def __call__(self, uv: str = "readable", **kwargs) -> MeshData:
        if self.check is not None:
            self.check(**kwargs)
        return self.build(kwargs, uv)

    def build(self, values: dict, uv: str = "readable") -> MeshData:
        """The mesh for already checked ``values`` in texture layout ``uv`` (UV_LAYOUTS)."""
        if uv not in UV_LAYOUTS:
            raise UsageError(f"unknown texture layout '{uv}' (choose {' or '.join(UV_LAYOUTS)})")
        if self.original_uv:
            return self.generate(**values, uv=uv)
        return self.generate(**values)


def primitive(name: str, summary: str, *params: Param, estimate, check=None,
              original_uv: bool = False):
    """Decorator turning a generating function into a :class:`Primitive` (not yet registered)."""

    def wrap(function) -> Primitive:
        return Primitive(name, summary, tuple(params), function, estimate, check,
                         original_uv=original_uv)

    return wrap


@dataclass
class Registry:
    """Name -> Primitive.  Duplicates are refused with a PluginError naming both sources."""

    entries: dict[str, Primitive] = field(default_factory=dict)
    #: an entry-point group not loaded yet: loaded on the first name missing from ``entries``,
    #: or when the whole registry is listed (a built-in primitive never waits for plugins)
    deferred: str | None = None
    #: names -> a function returning the Primitive, for built-ins not imported yet: each is
    #: registered when asked for by name, all of them (in order) before plugins or a listing
    lazy: dict[str, Callable[[], Primitive]] = field(default_factory=dict)

    def __post_init__(self):
        self.builtin_order = list(self.lazy)

    def _load_lazy(self, name: str | None = None) -> None:
        """Register the lazy built-in ``name``, or all of them (in their declared order, ahead
        of everything registered since)."""
        if name is not None:
            if name in self.lazy:
                self.register(self.lazy.pop(name)())
            return
        if not self.lazy:
            return
        order = self.builtin_order
        for key in list(self.lazy):
            self.register(self.lazy.pop(key)())
        first = {key: self.entries[key] for key in order if key in self.entries}
        self.entries = {**first, **{k: v for k, v in self.entries.items() if k not in first}}

    def _load_deferred(self) -> None:
        self._load_lazy()
        if self.deferred is not None:
            group, self.deferred = self.deferred, None
            self.load_entry_points(group)

    def register(self, prim: Primitive) -> None:
        if not isinstance(prim, Primitive):
            raise PluginError(f"{prim!r} is not a generator.registry.Primitive")
        if prim.name in self.lazy:  # a built-in not imported yet
            raise PluginError(f"duplicate primitive '{prim.name}' from {prim.source} "
                              "(already registered by built-in)")
        if prim.name in self.entries:
            other = self.entries[prim.name]
            raise PluginError(f"duplicate primitive '{prim.name}' from {prim.source} "
                              f"(already registered by {other.source})")
        self.entries[prim.name] = prim

    def get(self, name: str) -> Primitive:
        """The primitive called ``name``.  Raises RegistryError with the closest names."""
        self._load_lazy(name)
        if name not in self.entries:
            self._load_deferred()
        try:
            return self.entries[name]
        except KeyError:
            pass
        import difflib

        close = difflib.get_close_matches(name, self.entries, n=1, cutoff=0.5)
        lowered = {n.lower(): n for n in self.entries}
        hint = lowered.get(name.lower()) or (close[0] if close else None)
        message = f"unknown primitive '{name}'"
        if hint:
            message += f"; did you mean '{hint}'?"
        message += f" (available: {', '.join(sorted(self.entries))})"
        raise RegistryError(message)

    def __iter__(self):
        self._load_deferred()
        return iter(self.entries.values())

    def __contains__(self, name: str) -> bool:
        if name in self.lazy:
            return True
        if name not in self.entries:
            self._load_deferred()
        return name in self.entries

    def load_entry_points(self, group: str = ENTRY_POINT_GROUP) -> None:
        """Add every primitive published in ``group``.

        A plugin that fails to import, is not a Primitive or clashes with a registered name is
        skipped with one warning: a broken third-party package must not break the generator.
        """
        from importlib import metadata  # ~30 ms: only when a plugin may be wanted

        for ep in sorted(metadata.entry_points(group=group), key=lambda e: e.name):
            source = f"plugin {ep.value}"
            try:
                prim = ep.load()
                if isinstance(prim, Primitive):
                    prim = _with_source(prim, source)
                self.register(prim)
            except PluginError as exc:
                log.warning("skipped primitive plugin '%s': %s", ep.name, exc)
            except Exception as exc:  # noqa: BLE001 - any failure inside foreign code
                log.warning("skipped primitive plugin '%s' (%s): %s: %s",
                            ep.name, ep.value, type(exc).__name__, exc)


def _with_source(prim: Primitive, source: str) -> Primitive:
    return dataclasses.replace(prim, source=source)


def default_registry() -> Registry:
    """A fresh registry with the built-in primitives and every installed plugin.  The plugins
    are looked up on the first name that is not built in (or on listing): a plugin may not
    take a built-in name anyway, so ``generator plane`` never pays for the entry-point scan."""
    from functools import partial

    from generator.primitives import MODULES, builtin

    registry = Registry(lazy={name: partial(builtin, name) for name in MODULES})
    registry.deferred = ENTRY_POINT_GROUP
    return registry
