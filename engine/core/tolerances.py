"""Named numerical tolerances, so that kernels and tests agree on what "zero" means."""

#: A squared length below ``EPS_NORMAL2 * scale**2`` is treated as a zero vector when normalising
#: (float64 keeps ~16 digits; 1e-24 leaves the direction of what survives good to ~1e-4 rad).
EPS_NORMAL2 = 1e-24

#: Coordinates closer to zero than this (relative to the model's scale) are written as 0, so that
#: ``sin(pi)`` appears as ``0`` and not ``1.22465e-16`` in model files.
EPS_SNAP = 1e-12

#: Unit-length tolerance promised for every normal a primitive writes.
UNIT_ATOL = 1e-6
