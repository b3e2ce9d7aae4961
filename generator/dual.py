"""Forward-mode automatic differentiation over numpy arrays, for analytic surface normals.

A :class:`Dual` carries a value and its derivatives with respect to the two surface parameters.
Writing a surface formula once with ``Dual`` arithmetic gives the position and the exact partial
derivatives (to rounding), so a normal ``du x dv`` needs no hand-derived formula and no finite
difference.  Only what the primitives need: + - * / by scalars and duals, integer powers, sin, cos.
"""

from __future__ import annotations

import numpy as np


class Dual:
    __slots__ = ("val", "du", "dv")

    def __init__(self, val, du=0.0, dv=0.0):
        self.val, self.du, self.dv = val, du, dv

    @staticmethod
    def _lift(x) -> Dual:
        return x if isinstance(x, Dual) else Dual(x)

    def __add__(self, o):
        o = Dual._lift(o)
        return Dual(self.val + o.val, self.du + o.du, self.dv + o.dv)

    __radd__ = __add__

    def __neg__(self):
        return Dual(-self.val, -self.du, -self.dv)

    def __sub__(self, o):
        return self + (-Dual._lift(o))

    def __rsub__(self, o):
        return Dual._lift(o) - self

    def __mul__(self, o):
        o = Dual._lift(o)
        return Dual(self.val * o.val, self.du * o.val + self.val * o.du,
                    self.dv * o.val + self.val * o.dv)

    __rmul__ = __mul__

    def __truediv__(self, o):
        if isinstance(o, Dual):
            raise TypeError("division by a Dual is not needed by any primitive")
        return Dual(self.val / o, self.du / o, self.dv / o)

    def __pow__(self, n: int):
        if not isinstance(n, int) or n < 1:
            raise TypeError("only positive integer powers")
        k = n * self.val ** (n - 1)
        return Dual(self.val**n, k * self.du, k * self.dv)


def sin(x: Dual) -> Dual:
    c = np.cos(x.val)
    return Dual(np.sin(x.val), c * x.du, c * x.dv)


def cos(x: Dual) -> Dual:
    s = -np.sin(x.val)
    return Dual(np.cos(x.val), s * x.du, s * x.dv)


def parameters(u: np.ndarray, v: np.ndarray) -> tuple[Dual, Dual]:
    """The two surface parameters as duals (du/du = 1, dv/dv = 1)."""
    ones, zeros = np.ones_like(u), np.zeros_like(u)
    return Dual(u, ones, zeros), Dual(v, zeros, ones)


def evaluate(xyz: tuple[Dual, Dual, Dual]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, d/du and d/dv as (N, 3) arrays from three coordinate duals."""
    def stack(attr):
        return np.stack([np.broadcast_to(getattr(c, attr), np.shape(xyz[0].val)).ravel()
                         for c in xyz], axis=1).astype(np.float64)
    return stack("val"), stack("du"), stack("dv")
