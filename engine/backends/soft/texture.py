"""OpenGL-equivalent texture sampling in numpy, vectorised over fragments.

What the OpenGL backend asks of GL, done here on the CPU:

    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, image)
    glGenerateMipmap(GL_TEXTURE_2D)
    GL_TEXTURE_WRAP_S = GL_TEXTURE_WRAP_T = GL_REPEAT
    GL_TEXTURE_MAG_FILTER = GL_LINEAR
    GL_TEXTURE_MIN_FILTER = GL_LINEAR_MIPMAP_LINEAR

Orientation
    Images come from ``TextureStore.images`` (engine/ecs/stores.py): (height, width, 4) uint8 RGBA
    stored **bottom row first**, so texel (i, j) -- column i, row j -- is ``image[j, i]``, with
    s = (i + 0.5) / width at its centre and t = (j + 0.5) / height; t = 0 is the image bottom, as
    in GL.  Alpha is dropped (GL_RGB internal format): every sample is RGB in [0, 1].

Mipmaps (``MipChain``)
    The levels of engine/core/mipmaps.py (the gl backend uploads the same ones): GL's sizes
    down to 1x1, each the area average of the level above as stored in 8 bits; for even sizes,
    and so on every level of a power-of-two texture, glGenerateMipmap's box filter.

Sampling (``sample``)
    GL_REPEAT on both axes (the coordinate's fractional part, and texel indices taken modulo the
    level size); bilinear filtering with texel centres at (i + 0.5) / w:
        x = frac(s) * w - 0.5,  i0 = floor(x),  a = x - i0,  i1 = i0 + 1   (both mod w)
    and the same on t; the result is (1-a)(1-b) T[i0,j0] + a(1-b) T[i1,j0] + (1-a)b T[i0,j1]
    + ab T[i1,j1].  With lambda = lod: lambda <= 0 magnifies (GL_LINEAR on level 0); lambda > 0
    minifies with GL_LINEAR_MIPMAP_LINEAR: bilinear in levels d1 = floor(lambda) and d2 = d1 + 1,
    blended (1 - frac(lambda)) * c1 + frac(lambda) * c2; lambda >= q (the last level) uses
    level q alone.  The blend weights are exact at the ends: a texel centre returns that texel
    exactly, and an integer lambda returns that level's bilinear result exactly.
    Non-finite input: NaN or +-inf in s, t or lambda is replaced by 0 before anything else, so
    it never raises and never yields NaN.
    The other two RenderOptions.texture_filter modes: ``bilinear`` is ``sample`` with lambda = 0
    everywhere (GL_LINEAR as the minification filter too: level 0 only, no mipmaps read), and
    ``sample_nearest`` is GL_NEAREST on level 0: texel floor(frac(s) * w), floor(frac(t) * h).

Level of detail (``lod_from_derivatives``)
    GL 4.5 §8.14.1 (scale factor and level of detail), in its exact form (the spec lets an
    implementation approximate rho; this is the reference it approximates), with u = s * w and
    v = t * h in level-0 texel units and x, y the window coordinates:
        rho = max( sqrt((du/dx)^2 + (dv/dx)^2), sqrt((du/dy)^2 + (dv/dy)^2) )
        lambda = log2(rho)
    clamped to [-1000, 1000] (GL's default TEXTURE_MIN_LOD / MAX_LOD), so a zero footprint gives
    -1000 (magnification) rather than -inf; NaN derivatives give 0.  A texture of 256 texels
    spread over 64 pixels has ds/dx = 1/64, so rho = 4 and lambda = 2.
"""

from __future__ import annotations

import numpy as np

from engine.core.mipmaps import mip_levels, mip_sizes

__all__ = ["MipChain", "lod_from_derivatives", "mip_sizes", "sample", "sample_level",
           "sample_nearest"]

_CHUNK = 1 << 14  # samples per pass: every temporary (<= 256 KiB) stays in the CPU cache


class MipChain:
    """A texture's mip chain, built once from its (height, width, 4|3) uint8 image.

    ``levels[k]`` is an (h_k, w_k, 3) float32 RGB array in [0, 1], bottom row first (computed
    from the atlas on request); ``sizes[k]`` is (w_k, h_k).

    Levels are filtered in float32 and stored as 8-bit RGB, as an RGB8 texture's mipmaps are in
    OpenGL.  For sampling, all levels live in one flat (texels, 4) uint8 ``atlas`` (RGB plus a
    zero pad, so a texel is one 4-byte element: one gather per texel), each level
    with a one-texel GL_REPEAT border on all four sides: level k occupies an (h_k + 2) x (w_k + 2)
    block starting at row ``offsets[k]``, where padded texel (ii, jj) holds level texel
    ((ii - 1) mod w_k, (jj - 1) mod h_k).  A bilinear footprint then never needs an index wrap:
    its four texels are ``base``, ``base + 1``, ``base + pitch`` and ``base + pitch + 1`` with
    ``pitch = w_k + 2``.  Memory: 4 bytes per texel, about 5.4 bytes per level-0 texel in all.
    """

    def __init__(self, image: np.ndarray):
        image = np.asarray(image)
        if image.ndim != 3 or image.shape[2] not in (3, 4):
            raise ValueError(f"expected an (H, W, 4) or (H, W, 3) image, got shape {image.shape}")
        h, w = image.shape[:2]
        self.sizes = mip_sizes(w, h)
        counts = [(lw + 2) * (lh + 2) for lw, lh in self.sizes]
        self.offsets = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.intp)
        self.widths = np.array([s[0] for s in self.sizes], dtype=np.intp)
        self.heights = np.array([s[1] for s in self.sizes], dtype=np.intp)
        self.pitches = self.widths + 2
        self._widths_f = self.widths.astype(np.float32)
        self._heights_f = self.heights.astype(np.float32)
        self.atlas = np.zeros((sum(counts), 4), dtype=np.uint8)

        self._counts = counts
        for k, (quantised, (lw, lh)) in enumerate(zip(mip_levels(image), self.sizes)):
            block = self.atlas[self.offsets[k]:self.offsets[k] + counts[k]]
            block = block.reshape(lh + 2, lw + 2, 4)
            block[..., :3] = np.pad(quantised, ((1, 1), (1, 1), (0, 0)), mode="wrap")
        # Read-only: the borders must stay copies of the levels they wrap.
        self.atlas.flags.writeable = False
        self._texels = self.atlas.view(np.uint32).reshape(-1)  # one element per texel

    @property
    def levels(self) -> list[np.ndarray]:
        """The levels as read-only (h_k, w_k, 3) float32 arrays in [0, 1] (made on request)."""
        out = []
        for k, (lw, lh) in enumerate(self.sizes):
            block = self.atlas[self.offsets[k]:self.offsets[k] + self._counts[k]]
            level = block.reshape(lh + 2, lw + 2, 4)[1:-1, 1:-1, :3].astype(np.float32) / 255
            level.flags.writeable = False
            out.append(level)
        return out

    @property
    def width(self) -> int:
        return self.sizes[0][0]

    @property
    def height(self) -> int:
        return self.sizes[0][1]

    @property
    def num_levels(self) -> int:
        return len(self.sizes)

    def __repr__(self) -> str:
        return f"MipChain({self.width}x{self.height}, {self.num_levels} levels)"


def _finite(x) -> np.ndarray:
    """``x`` as a 1-D float array with NaN and +-inf replaced by 0."""
    x = np.asarray(x)
    if x.dtype.kind != "f":
        x = x.astype(np.float64)
    x = np.ravel(x)
    bad = ~np.isfinite(x)
    if bad.any():
        x = np.where(bad, x.dtype.type(0), x)
    return x


def _wrap_coord(u: np.ndarray) -> np.ndarray:
    """frac(u) in [0, 1] as float32 (GL_REPEAT).  The float32 cast may round a value just below
    1 up to exactly 1.0; the atlas border makes that sample the same as at 0."""
    return (u - np.floor(u)).astype(np.float32, copy=False)


def _footprint(chain: MipChain, fu: np.ndarray, fv: np.ndarray, level):
    """Bilinear footprint in ``level`` (an int, or an (N,) intp array) at wrapped coordinates
    fu, fv in [0, 1]: (atlas index of the lower-left texel, row pitch, a, b) where a, b are the
    (N,) float32 weights of the right column and the top row."""
    if np.ndim(level) and level.shape[0] and level.min() == level.max():
        level = level[0]  # one level for the whole block (the usual case): scalar parameters
    if np.ndim(level) == 0:
        wf = np.float32(chain._widths_f[level])
        hf = np.float32(chain._heights_f[level])
        pitch = np.intp(chain.pitches[level])
        off = np.intp(chain.offsets[level])
    else:
        wf = chain._widths_f[level]
        hf = chain._heights_f[level]
        pitch = chain.pitches[level]
        off = chain.offsets[level]
    # Texel centres at (i + 0.5) / w: x = s*w - 0.5, shifted by the one-texel border to
    # s*w + 0.5 in [0.5, w + 0.5], so floor(x) in [0, w] and floor(x) + 1 <= w + 1: in the block.
    half = np.float32(0.5)
    x = fu * wf
    x += half
    y = fv * hf
    y += half
    xf = np.floor(x)
    yf = np.floor(y)
    x -= xf  # stays float32 (subtracting an intp index would promote to float64)
    y -= yf
    base = yf.astype(np.intp)
    base *= pitch
    base += xf.astype(np.intp)
    base += off
    return base, pitch, x, y


def _bilinear(chain: MipChain, fu: np.ndarray, fv: np.ndarray, level, out: np.ndarray,
              scale=None, accumulate: bool = False) -> None:
    """Bilinear GL_REPEAT lookup in ``level`` at wrapped coordinates, optionally multiplied by
    the (N,) ``scale``, written (or with ``accumulate`` added) into the planar (3, N) float32
    ``out`` (channel rows: the arithmetic runs on contiguous rows)."""
    base, pitch, a, b = _footprint(chain, fu, fv, level)
    one = np.float32(1.0)
    a1 = one - a
    b1 = one - b
    if scale is not None:
        b *= scale
        b1 *= scale
    n = base.shape[0]
    texels = chain._texels
    tmp = np.empty(n, dtype=np.float32)
    # (1-a) T0 + a T1 weights: exact at a = 0 and a = 1 (a texel centre returns the texel).
    # Taps: lower-left at base, lower-right base + 1, upper-left base + pitch, upper-right + 1.
    k = np.float32(1.0 / 255.0)  # the 8-bit texels' scale, folded into the weights
    taps = ((None, a1 * b1 * k), (1, a * b1 * k), (pitch - 1, a1 * b * k), (1, a * b * k))
    for t, (step, weight) in enumerate(taps):
        if step is not None:
            base += step
        # One 16-byte gather per texel (np.take without out= is the fast path), then the RGB
        # columns as strided views.
        rgba = np.take(texels, base).view(np.uint8).reshape(n, 4)
        for c in range(3):
            if t == 0 and not accumulate:
                np.multiply(rgba[:, c], weight, out=out[c])
            else:
                np.multiply(rgba[:, c], weight, out=tmp)
                out[c] += tmp


def sample_level(chain: MipChain, u, v, level: int) -> np.ndarray:
    """Bilinear GL_REPEAT sample of one mip level at (u, v); (N, 3) float32.  (A whole-number
    lod samples exactly that level.)"""
    if not 0 <= level < chain.num_levels:
        raise IndexError(f"level {level} out of range for {chain!r}")
    return sample(chain, u, v, float(level))


def sample(chain: MipChain, u, v, lod) -> np.ndarray:
    """GL-equivalent sample of ``chain`` at texture coordinates (u, v) with level of detail
    ``lod`` (all (N,) arrays, or scalars that broadcast); returns (N, 3) float32 RGB.

    lod <= 0: GL_LINEAR magnification on level 0.  lod > 0: GL_LINEAR_MIPMAP_LINEAR, bilinear
    in levels floor(lod) and floor(lod) + 1 blended by frac(lod), clamped at the last level.
    GL_REPEAT on both axes.  NaN/inf in any input count as 0.
    """
    u, v, lod = np.broadcast_arrays(np.ravel(u), np.ravel(v), np.ravel(lod))
    n = u.shape[0]
    out = np.empty((n, 3), dtype=np.float32)
    planar = np.empty((3, min(n, _CHUNK)), dtype=np.float32)
    for start in range(0, n, _CHUNK):
        stop = min(n, start + _CHUNK)
        block = planar[:, :stop - start]
        _sample_block(chain, u[start:stop], v[start:stop], lod[start:stop], block)
        out[start:stop] = block.T
    return out


def _sample_block(chain: MipChain, u, v, lod, out: np.ndarray) -> None:
    """``sample`` on one block, into the planar (3, n) ``out``."""
    fu = _wrap_coord(_finite(u))
    fv = _wrap_coord(_finite(v))
    last = chain.num_levels - 1
    lam = np.clip(_finite(lod), 0.0, float(last)).astype(np.float32, copy=False)

    if last == 0 or not (lam > 0).any():
        # Pure magnification (or a 1x1 texture): level 0 only.
        _bilinear(chain, fu, fv, 0, out)
        return

    d1 = lam.astype(np.intp)  # floor: lam >= 0
    f = lam - d1.astype(np.float32)
    d2 = np.minimum(d1 + 1, last)
    # (1-f) c1 + f c2 with the blend folded into the bilinear weights; exact at f = 0 (integer
    # lod, every lod <= 0 and every lod >= the last level).
    _bilinear(chain, fu, fv, d1, out, np.float32(1.0) - f)
    _bilinear(chain, fu, fv, d2, out, f, accumulate=True)


def sample_nearest(chain: MipChain, u, v) -> np.ndarray:
    """GL_NEAREST GL_REPEAT sample of level 0 at (u, v): the texel whose square holds the
    point, exactly; (N, 3) float32.  NaN/inf count as 0."""
    fu = _wrap_coord(_finite(u)).astype(np.float64)
    fv = _wrap_coord(_finite(v)).astype(np.float64)
    w, h = chain.width, chain.height
    col = np.minimum((fu * w).astype(np.intp), w - 1) + 1  # + 1: the one-texel border
    row = np.minimum((fv * h).astype(np.intp), h - 1) + 1
    rgba = np.take(chain._texels, row * chain.pitches[0] + col + chain.offsets[0])
    return rgba.view(np.uint8).reshape(-1, 4)[:, :3].astype(np.float32) * np.float32(1 / 255)


def lod_from_derivatives(dudx, dvdx, dudy, dvdy, width: int, height: int) -> np.ndarray:
    """GL's level of detail lambda (GL 4.5 §8.14.1) from the screen-space derivatives of the
    normalised texture coordinates (s, t) and the level-0 size; (N,) float32.

        rho    = max(sqrt((ds/dx * W)^2 + (dt/dx * H)^2), sqrt((ds/dy * W)^2 + (dt/dy * H)^2))
        lambda = log2(rho), clamped to [-1000, 1000]; NaN -> 0

    The derivatives are (N,) arrays or scalars that broadcast; a zero footprint gives -1000
    (magnification), an infinite one 1000 (the last level), any NaN derivative 0.
    """
    W = float(width)
    H = float(height)
    dudx, dvdx, dudy, dvdy = np.broadcast_arrays(*(np.ravel(np.asarray(d, dtype=np.float64))
                                                   for d in (dudx, dvdx, dudy, dvdy)))
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        rx = np.hypot(dudx * W, dvdx * H)
        ry = np.hypot(dudy * W, dvdy * H)
        rho = np.maximum(rx, ry)  # a NaN anywhere propagates (and becomes 0 below)
        lam = np.log2(np.maximum(rho, 2.0 ** -1000))  # rho = 0 -> exactly -1000
    lam = np.clip(lam, -1000.0, 1000.0)
    lam = np.where(np.isnan(lam), 0.0, lam)
    return lam.astype(np.float32)
