"""``generator solarSystem``: a whole solar-system scene folder, written through the scene API.

The Sun (emissive, with a point light at its centre), eight planets on Keplerian ellipses with
their real relative periods, spins and tilts, twenty major moons, Saturn's rings, an asteroid belt
and a Kuiper belt in culling-friendly sector groups, and a Bezier comet on an eccentric aligned
orbit; a handful of shared models and seeded procedural textures.  Modules: ``bodies`` (the
data), ``layout`` (the scene hierarchy), ``meshes`` and ``textures`` (the files it uses),
``noise``, ``command`` (arguments and the atomic folder).
"""

from generator.solar.command import USAGE, parse_solar_arguments, solar_command, write_solar_system
from generator.solar.layout import SolarOptions, build_scene

__all__ = ["USAGE", "SolarOptions", "build_scene", "parse_solar_arguments", "solar_command",
           "write_solar_system"]
