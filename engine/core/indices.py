"""The distinct values of an array of small non-negative integers (levels, handles, indices),
without np.unique.

np.unique without return flags asks numpy.ma whether its argument is masked, and importing
numpy.ma takes 10-15 ms of the solar system's first frame, where every call here comes from;
for values bounded by the array's own scale a bincount is faster as well (the levels of 16 000
path chunks: about 20 us against 70).
"""

from __future__ import annotations

import numpy as np


def distinct(values) -> np.ndarray:
    """The distinct values of ``values`` (integers >= 0, any shape), ascending, as int64.
    Takes memory for max(values) + 1 counts: for values no larger than a few times the
    array's size, or small ones."""
    values = np.asarray(values).reshape(-1)
    if not len(values):
        return np.zeros(0, np.int64)
    return np.flatnonzero(np.bincount(values))
