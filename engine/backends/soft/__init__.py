"""The soft backend: a numpy software rasterizer (engine.backends.soft.backend.SoftBackend).

Public surface: SoftBackend.  The stages live in clip.py, raster.py, shading.py, texture.py.
"""

from engine.backends.soft.backend import SoftBackend

__all__ = ["SoftBackend"]
