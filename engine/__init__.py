"""A Python 3D scene-graph engine.

Subpackages:
    engine.core  -- plain data and kernels shared by everything (errors, mesh data, tolerances,
                    atomic file output, normals);
    engine.io    -- file formats: the ``.3d``/Wavefront OBJ reader and writer, Bezier ``.patch``.

Importing ``engine`` pulls in numpy only; nothing here imports OpenGL or a window toolkit.
"""

__version__ = "0.1.0"
