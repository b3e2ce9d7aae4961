"""Image metrics for comparing our renders with the teacher's reference screenshots.

Pure numpy + Pillow.  Conventions, stated once:

* an image is an ``(H, W, 3) uint8`` RGB array, **top row first** (as Pillow gives it);
* a mask is an ``(H, W) bool`` array, True where a pixel takes part in a comparison;
* distances are in pixels, colour differences in 0-255 units.

The teacher's screenshots are Windows 11 windows (SEED_FEATURES.md §6.3): a 1 px border, a 30 px
title bar and rounded bottom corners around the 512×512 client area.  :func:`load_reference`
crops the client area; :func:`corner_mask` hides the anti-aliased bottom corners.

Metrics: :func:`mae` (mean absolute difference per channel), :func:`fraction_over` (share of
pixels with a large difference), :func:`chamfer` (symmetric chamfer distance between foreground
sets, for wireframes that are right in shape but a pixel off), bundled by :func:`compare`.
The chamfer distance uses :func:`edt`, an exact Euclidean distance transform (Felzenszwalb &
Huttenlocher 2012, "Distance transforms of sampled functions"), vectorised over rows.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path

import numpy as np
from PIL import Image

__all__ = [
    "chamfer",
    "compare",
    "corner_mask",
    "edt",
    "foreground",
    "fraction_over",
    "load_reference",
    "mae",
]

#: Screenshot size (W, H) -> (PIL crop box (l, t, r, b), client size (W, H)); SEED_FEATURES §6.3.
#: The box may be shorter than the client area (test_2_3, test_2_4: bottom rows cut off); the
#: missing rows are padded with black and reported as invalid by ``load_reference``.
_CROPS: dict[tuple[int, int], tuple[tuple[int, int, int, int], tuple[int, int]]] = {
    (514, 544): ((1, 31, 513, 543), (512, 512)),  # the usual window
    (515, 544): ((1, 31, 513, 543), (512, 512)),  # test_2_2: one extra column right of the window
    (514, 540): ((1, 30, 513, 540), (512, 512)),  # test_2_3: no top border, bottom 2 rows cut
    (513, 542): ((0, 31, 512, 542), (512, 512)),  # test_2_4: no left border, bottom row cut
    (802, 832): ((1, 31, 801, 831), (800, 800)),  # 4_7: an 800×800 window
}
#: The scenes whose screenshot has an unusual size; every other scene is 514×544.
_SPECIAL_SIZES: dict[str, tuple[int, int]] = {
    "2_2": (515, 544),
    "2_3": (514, 540),
    "2_4": (513, 542),
    "4_7": (802, 832),
}
_USUAL_SIZE = (514, 544)


def _scene_key(scene_name: str) -> str:
    """``"test_2_3"``, ``"2_3.png"``, ``"test_4_1.xml"`` -> ``"2_3"`` / ``"4_1"``."""
    key = Path(scene_name).stem
    return key[len("test_"):] if key.startswith("test_") else key


def load_reference(
    png_path: str | PathLike[str],
    scene_name: str | None = None,
    *,
    return_valid: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """The client area of a teacher screenshot, without the window decoration.

    Parameters:
        png_path : a teacher PNG (RGB or RGBA), e.g. ``.../test_files_phase_2/test_2_3.png``
        scene_name : ``"test_2_3"``, ``"2_3"`` or a file name; when given, it is checked against
            the screenshot size (the four unusual sizes belong to test_2_2, test_2_3, test_2_4 and
            4_7 only), so a swapped file fails loudly.  None: go by the size alone.
        return_valid : also return which pixels were actually captured.
    Returns:
        (512, 512, 3) uint8 (``(800, 800, 3)`` for 4_7, whose window is 800×800), top row first.
        test_2_3 / test_2_4 lack their bottom 2 / 1 client rows: those rows are black.
        With ``return_valid``: ``(image, valid)`` where ``valid`` is (H, W) bool, False on the
        padded rows; combine it with :func:`corner_mask` for comparisons.
    Raises:
        ValueError: the screenshot size is not one of §6.3's, or does not match ``scene_name``.
    """
    with Image.open(png_path) as im:
        size = im.size
        if size not in _CROPS:
            known = ", ".join(f"{w}x{h}" for w, h in _CROPS)
            raise ValueError(
                f"{png_path}: unknown screenshot size {size[0]}x{size[1]}; "
                f"known sizes (SEED_FEATURES.md §6.3): {known}"
            )
        if scene_name is not None:
            key = _scene_key(scene_name)
            expected = _SPECIAL_SIZES.get(key, _USUAL_SIZE)
            if size != expected:
                raise ValueError(
                    f"{png_path}: screenshot of scene {scene_name!r} should be "
                    f"{expected[0]}x{expected[1]}, got {size[0]}x{size[1]}"
                )
        box, (cw, ch) = _CROPS[size]
        crop = np.asarray(im.convert("RGB").crop(box), dtype=np.uint8)
    out = np.zeros((ch, cw, 3), np.uint8)
    # The crop is top-left aligned with the client area; only bottom rows can be missing.
    out[: crop.shape[0], : crop.shape[1]] = crop
    if not return_valid:
        return out
    valid = np.zeros((ch, cw), bool)
    valid[: crop.shape[0], : crop.shape[1]] = True
    return out, valid


def corner_mask(h: int, w: int, size: int = 8) -> np.ndarray:
    """(h, w) bool, True where pixels are compared: False in a ``size``×``size`` square at the
    bottom-left and bottom-right corners (the window's rounded, anti-aliased corners).

    size=8 covers all the corner pixels seen in the teacher screenshots (they reach 7 px in).
    """
    if h <= 0 or w <= 0 or size < 0:
        raise ValueError(f"corner_mask: need h, w > 0 and size >= 0, got h={h} w={w} size={size}")
    mask = np.ones((h, w), bool)
    if size:
        mask[-size:, :size] = False
        mask[-size:, -size:] = False
    return mask


def _check_pair(a: np.ndarray, b: np.ndarray, mask: np.ndarray | None) -> np.ndarray:
    """Validate two (H, W, 3) images and a mask; return the mask ((H, W) bool, all True if None)."""
    a = np.asarray(a)
    b = np.asarray(b)
    if a.shape != b.shape or a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"need two (H, W, 3) images of the same shape, got {a.shape} and {b.shape}")
    if mask is None:
        return np.ones(a.shape[:2], bool)
    mask = np.asarray(mask, bool)
    if mask.shape != a.shape[:2]:
        raise ValueError(f"mask shape {mask.shape} does not match image shape {a.shape[:2]}")
    return mask


def mae(a: np.ndarray, b: np.ndarray, mask: np.ndarray | None = None) -> float:
    """Mean absolute difference per channel, in 0-255 units, over the masked pixels.

    Parameters:
        a, b : (H, W, 3) uint8 images
        mask : (H, W) bool, or None for every pixel
    Returns:
        mean of |a - b| over the masked pixels and their 3 channels; 0.0 if the mask is empty.
    """
    mask = _check_pair(a, b, mask)
    if not mask.any():
        return 0.0
    diff = np.abs(np.asarray(a, np.int16) - np.asarray(b, np.int16))
    return float(diff[mask].mean())


def fraction_over(
    a: np.ndarray, b: np.ndarray, threshold: int = 32, mask: np.ndarray | None = None
) -> float:
    """Fraction of the masked pixels whose largest channel difference exceeds ``threshold``.

    Parameters:
        a, b : (H, W, 3) uint8 images
        threshold : 0-255; a pixel counts when max_c |a - b| > threshold
        mask : (H, W) bool, or None for every pixel
    Returns:
        in [0, 1]; 0.0 if the mask is empty.
    """
    mask = _check_pair(a, b, mask)
    if not mask.any():
        return 0.0
    diff = np.abs(np.asarray(a, np.int16) - np.asarray(b, np.int16)).max(axis=2)
    return float((diff[mask] > threshold).mean())


def foreground(img: np.ndarray, threshold: int = 40) -> np.ndarray:
    """(H, W) bool: pixels that are not the black background (some channel > ``threshold``).

    Parameters:
        img : (H, W, 3) uint8
    """
    img = np.asarray(img)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"need an (H, W, 3) image, got shape {img.shape}")
    return img.max(axis=2) > threshold


def _column_distance(masks: np.ndarray) -> np.ndarray:
    """(N, H, W) float64: distance along each column to the nearest True pixel (inf if none).

    Parameters:
        masks : (N, H, W) bool, N independent images
    """
    h = masks.shape[1]
    rows = np.arange(h, dtype=np.int32)[None, :, None]
    far = np.int32(-2 * h)  # "no True pixel yet": farther than any real one
    # Row of the nearest True pixel at or above each pixel.
    above = np.where(masks, rows, far)
    np.maximum.accumulate(above, axis=1, out=above)
    # The same scan on the flipped masks: r = h-1-y there, so the nearest at or below is h-1-r.
    below = np.where(masks[:, ::-1], rows, far)
    np.maximum.accumulate(below, axis=1, out=below)
    below = (h - 1) - below[:, ::-1]
    g = np.minimum(rows - above, below - rows).astype(np.float64)
    g[np.broadcast_to(~masks.any(axis=1, keepdims=True), g.shape)] = np.inf
    return g


def _row_envelope(f: np.ndarray) -> np.ndarray:
    """Squared distance transform along rows: d[y, x] = min_q (x - q)^2 + f[y, q].

    Felzenszwalb & Huttenlocher's lower envelope of parabolas (Theory of Computing 8, 2012,
    algorithm DT(f)), run for all rows at once: the loop is over the sites q, and each step pops
    (for the rows that must) until every row can push q.  Sites with f = inf are skipped; a row
    without any finite site stays inf.  The last site of each row's envelope (``last_v``,
    ``last_z``, ``last_c``) is kept in flat arrays so most rows never touch the 2-D stacks.

    Parameters:
        f : (H, W) float64, >= 0 or inf
    Returns:
        (H, W) float64
    """
    h, w = f.shape
    c = f + np.arange(w, dtype=np.float64) ** 2  # f[q] + q^2: the parabola's constant term
    c_flat, c_cols = c.ravel(), np.ascontiguousarray(c.T)  # c_cols[q] = column q
    v = np.zeros(h * (w + 1), np.int64)  # row y's envelope sites: v[y*(w+1) + 0..k[y]]
    z = np.full(h * (w + 1), np.inf)  # site v[j] is lowest on [z[j], z[j+1]]
    base, c_base = np.arange(h) * (w + 1), np.arange(h) * w
    k = np.full(h, -1, np.int64)  # index of the last site; -1 = empty envelope
    last_v, last_z, last_c = np.zeros(h, np.int64), np.full(h, -np.inf), np.zeros(h)
    for q in range(w):
        cq = c_cols[q]
        live = np.isfinite(cq)
        first = np.nonzero(live & (k < 0))[0]
        idx = np.nonzero(live & (k >= 0))[0]
        while idx.size:
            # Where parabola q crosses the last one; at or before that site's start it hides it.
            s = (cq[idx] - last_c[idx]) / (2.0 * (q - last_v[idx]))
            pop = s <= last_z[idx]  # z[0] = -inf, so k never drops below 0
            done, s_done = idx[~pop], s[~pop]
            idx = idx[pop]
            if idx.size:
                k[idx] -= 1
                at = base[idx] + k[idx]
                last_v[idx], last_z[idx] = v[at], z[at]
                last_c[idx] = c_flat[c_base[idx] + last_v[idx]]
            k[done] += 1
            at = base[done] + k[done]
            v[at], z[at] = q, s_done
            last_v[done], last_z[done], last_c[done] = q, s_done, cq[done]
        k[first] = 0
        v[base[first]], z[base[first]] = q, -np.inf
        last_v[first], last_z[first], last_c[first] = q, -np.inf, cq[first]
    # Read the envelope at x = 0..w-1: the site is v[j] with j = #{m in 1..k : z[m] < x}.
    # One global searchsorted: each row's boundaries are offset into its own band of keys.
    z = z.reshape(h, w + 1)[:, 1:]
    z = np.where(np.arange(1, w + 1)[None, :] <= k[:, None], z, w)  # stale slots never count
    band = (w + 3) * np.arange(h)[:, None]
    keys = (np.clip(z, -1.0, float(w)) + band).ravel()
    queries = (np.arange(w, dtype=np.float64)[None, :] + band).ravel()
    j = np.searchsorted(keys, queries, side="left").reshape(h, w) - w * np.arange(h)[:, None]
    rows = np.arange(h)[:, None]
    site = v.reshape(h, w + 1)[rows, j]
    d = (np.arange(w)[None, :] - site) ** 2 + f[rows, site]
    d[k < 0] = np.inf
    return d


def _edt_stack(masks: np.ndarray) -> np.ndarray:
    """Exact EDT of N masks at once: (N, H, W) bool -> (N, H, W) float64 (see :func:`edt`).

    The row pass is one envelope over all N*H rows, so two images cost about as much as one.
    """
    n, h, w = masks.shape
    g2 = _column_distance(masks).reshape(n * h, w) ** 2
    return np.sqrt(_row_envelope(g2)).reshape(n, h, w)


def edt(mask: np.ndarray) -> np.ndarray:
    """Exact Euclidean distance from every pixel to the nearest True pixel of ``mask``.

    Parameters:
        mask : (H, W) bool
    Returns:
        (H, W) float64: 0 on True pixels; all inf if ``mask`` has no True pixel.
        (This is ``scipy.ndimage.distance_transform_edt(~mask)``.)
    """
    mask = np.asarray(mask, bool)
    if mask.ndim != 2:
        raise ValueError(f"edt: need an (H, W) mask, got shape {mask.shape}")
    if not mask.any():
        return np.full(mask.shape, np.inf)
    return _edt_stack(mask[None])[0]


def chamfer(a_mask: np.ndarray, b_mask: np.ndarray) -> float:
    """Symmetric chamfer distance, in pixels, between two foreground pixel sets.

    The mean over A's pixels of the distance to the nearest pixel of B, and the same from B to A;
    the result is the mean of the two.  A line shifted by one pixel gives exactly 1.0.

    Parameters:
        a_mask, b_mask : (H, W) bool, same shape
    Returns:
        0.0 if both sets are empty, inf if exactly one is.
    """
    a_mask = np.asarray(a_mask, bool)
    b_mask = np.asarray(b_mask, bool)
    if a_mask.shape != b_mask.shape or a_mask.ndim != 2:
        raise ValueError(f"chamfer: need two (H, W) masks of one shape, got {a_mask.shape} and {b_mask.shape}")
    a_any, b_any = a_mask.any(), b_mask.any()
    if not a_any and not b_any:
        return 0.0
    if not (a_any and b_any):
        return float("inf")
    dist_to_b, dist_to_a = _edt_stack(np.stack([b_mask, a_mask]))
    a_to_b = dist_to_b[a_mask].mean()
    b_to_a = dist_to_a[b_mask].mean()
    return float(0.5 * (a_to_b + b_to_a))


def compare(
    ours: np.ndarray, reference: np.ndarray, mask: np.ndarray | None = None
) -> dict[str, float]:
    """The standard report of one render against its reference.

    Parameters:
        ours, reference : (H, W, 3) uint8
        mask : (H, W) bool; None means :func:`corner_mask` (h, w, 8), the usual teacher mask.
            Pass ``np.ones((h, w), bool)`` to compare every pixel.
    Returns:
        ``{"mae": mae, "frac_over_32": fraction_over(threshold=32), "chamfer": chamfer of the
        two foregrounds (threshold 40) restricted to the mask}``.
    """
    if mask is None:
        h, w = np.asarray(ours).shape[:2]
        mask = corner_mask(h, w, 8)
    mask = _check_pair(ours, reference, mask)
    return {
        "mae": mae(ours, reference, mask),
        "frac_over_32": fraction_over(ours, reference, 32, mask),
        "chamfer": chamfer(foreground(ours) & mask, foreground(reference) & mask),
    }
