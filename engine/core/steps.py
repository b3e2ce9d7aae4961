"""Transform steps: the ordered pieces of a group's local transform, as plain data.

A group's local matrix is the product of its steps in document order, ``M = S0 @ S1 @ S2 ...``
(the first step listed is applied last to vertices, as with glTranslate/glRotate/glScale).  Static
steps are constant; timed steps are functions of the time t in seconds:

* :class:`TimedRotate` -- ``angle(t) = dir * 2 pi * (t mod period) / period``, counter-clockwise
  about the axis by the right-hand rule, ``dir = -1`` when ``clockwise``;
* :class:`CurveTranslate` -- a closed Catmull-Rom loop through ``points`` taking ``period`` seconds
  (every segment ``period / N``), optionally aligning the model's +X with the tangent
  (``align``) or pointing it away from the origin of the group's parent frame (``outward``: a
  comet's tail away from the Sun at the origin);
* :class:`TimedScale` -- a closed Catmull-Rom loop of scale factors through ``points``;
* :class:`GrowScale` -- scale factors growing linearly from 0 to ``target`` over ``period``
  seconds, then held (``<scale time=T x y z/>`` without points, an extension other engines'
  scenes use).

Angles are degrees here (as in the XML) and radians inside the kernels.  Vectors are float64.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _vec(values, n=3) -> np.ndarray:
    out = np.asarray(values, dtype=np.float64).reshape(n)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True)
class Translate:
    offset: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "offset", _vec(self.offset))


@dataclass(frozen=True, slots=True)
class Rotate:
    angle_deg: float
    axis: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "axis", _vec(self.axis))


@dataclass(frozen=True, slots=True)
class Scale:
    factors: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "factors", _vec(self.factors))


@dataclass(frozen=True, slots=True)
class TimedRotate:
    period: float
    axis: np.ndarray
    clockwise: bool = False

    def __post_init__(self):
        object.__setattr__(self, "axis", _vec(self.axis))


@dataclass(frozen=True, slots=True)
class CurveTranslate:
    period: float
    points: np.ndarray          # (N, 3), N >= 4
    align: bool = False         # +X along the tangent
    outward: bool = False       # +X away from the origin (align="outward"); excludes align

    def __post_init__(self):
        pts = np.asarray(self.points, dtype=np.float64).reshape(-1, 3)
        pts.setflags(write=False)
        object.__setattr__(self, "points", pts)


@dataclass(frozen=True, slots=True)
class TimedScale:
    period: float
    points: np.ndarray          # (N, 3) scale factors, N >= 4

    def __post_init__(self):
        pts = np.asarray(self.points, dtype=np.float64).reshape(-1, 3)
        pts.setflags(write=False)
        object.__setattr__(self, "points", pts)


@dataclass(frozen=True, slots=True)
class GrowScale:
    period: float
    target: np.ndarray          # (3,) the factors reached at t = period and kept after

    def __post_init__(self):
        object.__setattr__(self, "target", _vec(self.target))


Step = Translate | Rotate | Scale | TimedRotate | CurveTranslate | TimedScale | GrowScale
STATIC_STEPS = (Translate, Rotate, Scale)
TIMED_STEPS = (TimedRotate, CurveTranslate, TimedScale, GrowScale)


def is_timed(step) -> bool:
    return isinstance(step, TIMED_STEPS)
