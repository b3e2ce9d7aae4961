"""Fragment shading: the lighting equations of SEED_FEATURES.md section 4.6, over arrays.

Per light, with N the unit normal, V the unit direction to the camera and L the unit direction
to the light (a directional light's XML direction points towards the light; a point or spot
light's L is normalize(position - fragment)):

    D = Kd max(N.L, 0)
    S = Ks max(V.R, 0)^shininess, R = reflect(-L, N), only where N.L > 0 and shininess > 0
    a spot lights a fragment only where dot(L, -spot_direction) > cos(cutoff) (a hard edge)

and, with the ambient added once (global ambient 1, lights white, no attenuation):

    untextured: Ka + Ke + sum D + sum S
    textured:   tex.rgb (Ka + Ke + sum D) + sum S

Values are not clamped here; the framebuffer write clamps to [0, 1].  With no lights only
Ka + Ke is computed (no lighting work).  Gouraud shading evaluates the same terms at the
vertices instead (``vertex_colors``) and interpolates them.

    pos, normal : (P, 3) float64 · material : (P, 13) float64 · returns rgb (P, 3)
"""

from __future__ import annotations

import numpy as np

from engine.core.frame import LightData
from engine.core.normals import normalize


def light_terms(pos, normal, material, camera, lights: LightData):
    """(Ka + Ke + sum D, sum S), each (P, 3), or (Ka + Ke, None) without lights: the two parts
    the textured formula keeps apart (the texture scales the first only)."""
    kd, ka, ks, ke = material[:, 0:3], material[:, 3:6], material[:, 6:9], material[:, 9:12]
    shininess = material[:, 12]
    base = ka + ke
    if not len(lights):
        return base, None
    n, _ = normalize(normal, fallback=(0.0, 0.0, 0.0))
    v = None
    lambert = np.zeros(len(pos))      # sum over lights of max(N.L, 0): Kd is common to all
    specular = None
    shiny = shininess > 0
    for kind, lpos, ldir, cos_cut in zip(lights.kind.tolist(), lights.position,
                                         lights.direction, lights.cos_cutoff.tolist()):
        if kind == 0:
            l = ldir  # one direction for every fragment
            ndl = n @ ldir
        else:
            l, _ = normalize(lpos - pos, fallback=(0.0, 0.0, 0.0))
            ndl = np.einsum("ij,ij->i", n, l)
        on = ndl > 0
        if kind == 2:
            on &= (l @ -ldir) > cos_cut
        lambert += np.where(on, ndl, 0.0)
        spec_on = on & shiny
        if spec_on.any():
            if v is None:
                v, _ = normalize(camera - pos, fallback=(0.0, 0.0, 0.0))
                specular = np.zeros_like(pos)
            r = 2 * ndl[:, None] * n - l  # reflect(-L, N)
            vr = np.maximum(np.einsum("ij,ij->i", v, r), 0.0)
            power = np.where(spec_on, vr ** np.where(spec_on, shininess, 1.0), 0.0)
            specular += ks * power[:, None]
    return base + kd * lambert[:, None], specular


def combine(lit, specular, tex_rgb=None) -> np.ndarray:
    """tex.rgb lit + specular (a missing texture is white, a missing specular 0)."""
    rgb = lit * tex_rgb if tex_rgb is not None else lit.copy()
    if specular is not None:
        rgb += specular
    return rgb


def shade(pos, normal, material, camera, lights: LightData, tex_rgb=None) -> np.ndarray:
    """Per-fragment (Phong) shading: the formulas above at every pixel."""
    return combine(*light_terms(pos, normal, material, camera, lights), tex_rgb)


def vertex_colors(pos, normal, material, camera, lights: LightData):
    """Gouraud's per-vertex half: (lit, specular) each clamped to [0, 1], specular zeros where
    there is none.  The rasterizer interpolates both and the fragment is
    ``combine(lit, specular, tex)``: the texture scales ``lit`` only, as in the textured formula
    above.  That is fixed-function GL with GL_SEPARATE_SPECULAR_COLOR; its default
    (GL_SINGLE_COLOR) would clamp and texture lit + specular together, which the teacher's
    scenes cannot tell apart (their highlights are shininess 128, invisible per vertex)."""
    lit, specular = light_terms(pos, normal, material, camera, lights)
    np.clip(lit, 0.0, 1.0, out=lit)
    if specular is None:
        return lit, np.zeros_like(lit)
    return lit, np.clip(specular, 0.0, 1.0, out=specular)
