"""The mip levels of a texture, as both backends use them (glGenerateMipmap done on the CPU).

Level 0 is the image's RGB.  Level k+1 has size ``max(1, floor(w_k / 2)) x max(1, floor(h_k /
2))`` (GL 4.5 §8.14.3), down to 1x1, and each of its texels is the **area average** of the
level-k texels its footprint covers, computed separably (along t, then along s): destination
texel i of a size-n -> size-m axis covers the source interval [i * n / m, (i + 1) * n / m),
every source texel weighted by its overlap with it (weights with denominator n, summing to 1).
For an even size that is exactly the 2x2 box filter; an odd size 2k + 1 -> k takes at most 3
taps (5 -> 2 uses (1, 1, 0.5)/2.5 and (0.5, 1, 1)/2.5; 3 -> 1 averages all three); an axis of
size 1 is copied.  Each level is filtered in float32 from the 8-bit values stored for the level
above, and stored as 8-bit, as an RGB8 texture's mipmaps are in OpenGL.

The soft backend samples these levels (backends/soft/texture.py), and the gl backend uploads
them instead of asking the driver: glGenerateMipmap leaves the filter to the implementation
(drivers differ on odd sizes), and on llvmpipe its first call JIT-compiles a blit shader for
each path (POT and NPOT), about 0.3 s of the solar system's first frame (issue 16, part 3).
"""

from __future__ import annotations

import numpy as np


def mip_sizes(width: int, height: int) -> list[tuple[int, int]]:
    """The (width, height) of every level, level 0 first, down to 1x1 (GL's floor(size/2) rule)."""
    if width < 1 or height < 1:
        raise ValueError(f"texture size must be positive, got {width}x{height}")
    sizes = [(int(width), int(height))]
    while sizes[-1] != (1, 1):
        w, h = sizes[-1]
        sizes.append((max(1, w // 2), max(1, h // 2)))
    return sizes


def reduce_axis(img: np.ndarray, axis: int) -> np.ndarray:
    """Area-average ``axis`` (0: rows, 1: columns) of the float32 ``img`` from n to
    max(1, n // 2), in place along that axis (no transposed copies)."""
    n = img.shape[axis]
    m = max(1, n // 2)
    if m == n:
        return img.copy()
    if n == 2 * m:  # even: the plain 2x2 box filter along this axis
        if axis == 0:
            return (img[0::2] + img[1::2]) * np.float32(0.5)
        return (img[:, 0::2] + img[:, 1::2]) * np.float32(0.5)
    # Work in units of 1/m of a source texel: dst texel i covers [i*n, (i+1)*n),
    # source texel j covers [j*m, (j+1)*m); the overlap over n is the weight.
    i = np.arange(m, dtype=np.int64)
    lo, hi = i * n, (i + 1) * n
    j0 = lo // m
    taps = int(((hi - 1) // m - j0).max()) + 1
    shape = [1] * img.ndim
    shape[axis] = m
    out = None
    for k in range(taps):
        j = j0 + k
        overlap = np.minimum(hi, (j + 1) * m) - np.maximum(lo, j * m)
        w = (np.clip(overlap, 0, None) / n).reshape(shape)
        j = np.minimum(j, n - 1)  # out-of-range taps carry zero weight
        term = w * np.take(img, j, axis=axis)
        out = term if out is None else out + term
    return out.astype(np.float32)


#: id(image) -> (weak reference to it, a Future of its levels): levels made ahead of the upload
_KNOWN: dict[int, tuple] = {}


def levels_ahead(image: np.ndarray) -> None:
    """Make ``image``'s levels now (on a thread of the caller's), for ``mip_levels`` to give
    back for as long as the image lives; a ``mip_levels`` call meanwhile waits for them
    instead of making them twice.  ``image`` is made read-only: the levels stay its levels."""
    known = _KNOWN.get(id(image))
    if known is not None and known[0]() is image:
        return  # made already, or read back with the image (engine.io.texture_cache)
    levels = _remember(image)
    try:
        levels.set_result(_make_levels(image))
    except BaseException as exc:  # said where the levels are asked for
        levels.set_exception(exc)


def known_levels(image: np.ndarray, levels: list[np.ndarray]) -> None:
    """``levels`` are ``image``'s (as ``mip_levels`` would make them: read back from the
    texture cache), for ``mip_levels`` to give back for as long as the image lives."""
    _remember(image).set_result(list(levels))


def _remember(image: np.ndarray):
    """A Future of ``image``'s levels, in _KNOWN while the image lives; the image made
    read-only: the levels stay its levels."""
    import weakref
    from concurrent.futures import Future

    key, levels = id(image), Future()
    if image.flags.writeable:
        image.setflags(write=False)
    # the table bound now: the callback may run at exit, after the module's globals are gone
    _KNOWN[key] = (weakref.ref(image, lambda _, key=key, known=_KNOWN: known.pop(key, None)),
                   levels)
    return levels


def mip_levels(image: np.ndarray) -> list[np.ndarray]:
    """Every level of ``image`` ((H, W, 3|4) uint8, or float in [0, 1]; rows in the image's
    order) as (h_k, w_k, 3) uint8 RGB arrays, level 0 first (alpha is dropped: GL_RGB).  Level
    0 of a uint8 image is a view of its RGB (the gl backend uploads the image itself as level 0
    and the soft one copies it into its atlas: a contiguous copy was a quarter of the time)."""
    known = _KNOWN.get(id(image))
    if known is not None and known[0]() is image:
        return list(known[1].result())
    return _make_levels(image)


def _make_levels(image: np.ndarray) -> list[np.ndarray]:
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] not in (3, 4):
        raise ValueError(f"expected an (H, W, 4) or (H, W, 3) image, got shape {image.shape}")
    if image.dtype == np.uint8:  # cast and scale in one pass (the same float32 products)
        level = np.multiply(image[..., :3], np.float32(1.0 / 255.0), dtype=np.float32)
    elif image.dtype.kind == "f":  # already-normalised float images are taken as they are
        level = np.asarray(image[..., :3], dtype=np.float32)
    else:
        raise TypeError(f"expected a uint8 (or float in [0, 1]) image, got {image.dtype}")
    h, w = image.shape[:2]
    sizes = mip_sizes(w, h)
    # level 0 is the image itself (x / 255 stored in 8 bits is x again)
    out = [image[..., :3] if image.dtype == np.uint8 else _stored(level)]
    if image.dtype != np.uint8:
        level = out[0].astype(np.float32) * np.float32(1.0 / 255.0)
    for lw, lh in sizes[1:]:
        level = reduce_axis(reduce_axis(level, 0), 1)   # along t, then along s
        assert level.shape[:2] == (lh, lw)
        out.append(_stored(level, scratch=True))
        # filter what is stored
        level = np.multiply(out[-1], np.float32(1.0 / 255.0), dtype=np.float32)
    return out


def _stored(level: np.ndarray, scratch: bool = False) -> np.ndarray:
    """A float level in [0, 1] as the 8 bits an RGB8 texture keeps (``scratch``: ``level``
    may be overwritten on the way, saving three temporaries)."""
    if not scratch:
        level = level.copy()
    np.clip(level, 0.0, 1.0, out=level)
    level *= np.float32(255.0)
    np.rint(level, out=level)
    return level.astype(np.uint8)
