"""Primitives that ship with the project but register like third-party plugins.

Nothing here is imported by the generator directly: each primitive is listed only in the
``cgengine.primitives`` entry-point group of pyproject.toml, exactly as an outside package would
list its own (docs/PLUGINS.md).
"""
