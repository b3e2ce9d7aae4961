"""The built-in primitives, one module each (the original generator's set).

Every module follows one shape: a docstring stating the axis, winding and texture conventions,
then one function decorated with :func:`generator.registry.primitive`.
"""

from generator.primitives.bezier import bezier_patches
from generator.primitives.box import box
from generator.primitives.cone import cone
from generator.primitives.cylinder import cylinder
from generator.primitives.gear import gear
from generator.primitives.klein import klein_bottle
from generator.primitives.mobius import mobius_strip
from generator.primitives.plane import plane
from generator.primitives.sphere import sphere
from generator.primitives.torus import torus

#: In the order ``generator list`` shows them (the assignment's order).
BUILTINS = (plane, box, sphere, cone, cylinder, torus, bezier_patches, mobius_strip,
            klein_bottle, gear)

__all__ = ["BUILTINS"]
