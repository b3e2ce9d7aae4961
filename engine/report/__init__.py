"""Run time against error: a report a user can read (``engine bench --report DIR``).

Three sections, each a module that measures, writes its Markdown tables and draws its figure:

    primitives   per primitive, tessellation level -> generation time, triangles, position
                 and normal error (the generator's own measurements, generator/accuracy.py)
    renderers    per backend (soft, gl), frame time -> image error against a 4x supersampled
                 soft reference, across resolutions and triangle counts
    animation    Catmull-Rom path preview: samples per loop -> deviation from the exact curve

This package sits above both the engine and the generator (it generates the models it renders);
nothing else in ``engine`` imports it.  matplotlib is optional (the ``report`` extra): without it
the tables are still written and the report says the plots were skipped.
"""

from engine.report.document import SECTIONS, main, write_report

__all__ = ["SECTIONS", "main", "write_report"]
