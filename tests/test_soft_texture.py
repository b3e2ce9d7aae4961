"""Software texture sampling (engine/backends/soft/texture.py) against what GL does."""

from __future__ import annotations

import numpy as np
import pytest

from engine.backends.soft import texture as tex
from engine.backends.soft.texture import (
    MipChain,
    lod_from_derivatives,
    mip_sizes,
    sample,
    sample_level,
)


def rgba(rgb) -> np.ndarray:
    """(H, W, 3) uint8 -> (H, W, 4) with opaque alpha, as TextureStore holds images."""
    rgb = np.asarray(rgb, dtype=np.uint8)
    return np.concatenate([rgb, np.full(rgb.shape[:2] + (1,), 255, np.uint8)], axis=2)


def random_image(h, w, seed=0) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, (h, w, 4), dtype=np.uint8)


def centre(i, n):
    return (i + 0.5) / n


# A 2x2 checker, bottom row first: row 0 = (red, green), row 1 = (blue, white).
CHECKER = rgba([[[255, 0, 0], [0, 255, 0]],
                [[0, 0, 255], [255, 255, 255]]])


def reference_bilinear(level: np.ndarray, u, v) -> np.ndarray:
    """Plain GL_LINEAR + GL_REPEAT in float64 with modulo indexing (no border tricks)."""
    h, w = level.shape[:2]
    x = np.asarray(u, np.float64) * w - 0.5
    y = np.asarray(v, np.float64) * h - 0.5
    i0 = np.floor(x).astype(int)
    j0 = np.floor(y).astype(int)
    a = (x - i0)[:, None]
    b = (y - j0)[:, None]
    i1, j1 = (i0 + 1) % w, (j0 + 1) % h
    i0, j0 = i0 % w, j0 % h
    L = level.astype(np.float64)
    return ((1 - a) * (1 - b) * L[j0, i0] + a * (1 - b) * L[j0, i1]
            + (1 - a) * b * L[j1, i0] + a * b * L[j1, i1])


def reference_trilinear(chain: MipChain, u, v, lod) -> np.ndarray:
    lam = np.clip(np.asarray(lod, np.float64), 0, chain.num_levels - 1)
    d1 = np.floor(lam).astype(int)
    d2 = np.minimum(d1 + 1, chain.num_levels - 1)
    f = (lam - d1)[:, None]
    # every level at every point, then pick the two each point needs
    per_level = np.stack([reference_bilinear(np.asarray(L), u, v) for L in chain.levels])
    idx = np.arange(len(u))
    c1 = per_level[d1, idx]
    c2 = per_level[d2, idx]
    return (1 - f) * c1 + f * c2


# --- magnification: bilinear, texel centres, wrapping, orientation ---------------------------

def test_checker_texel_centres_are_exact():
    chain = MipChain(CHECKER)
    u = np.array([centre(0, 2), centre(1, 2), centre(0, 2), centre(1, 2)])
    v = np.array([centre(0, 2), centre(0, 2), centre(1, 2), centre(1, 2)])
    out = sample(chain, u, v, np.zeros(4))
    expect = CHECKER[[0, 0, 1, 1], [0, 1, 0, 1], :3].astype(np.float32) / 255
    assert out.dtype == np.float32 and out.shape == (4, 3)
    np.testing.assert_array_equal(out, expect)


def test_texel_centres_of_a_random_npot_texture():
    img = random_image(3, 5)
    chain = MipChain(img)
    jj, ii = np.mgrid[0:3, 0:5]
    out = sample(chain, centre(ii.ravel(), 5), centre(jj.ravel(), 3), -1.0)
    np.testing.assert_allclose(out, img[jj.ravel(), ii.ravel(), :3] / 255, atol=1e-6)


def test_bilinear_halfway_between_two_texels_is_their_mean():
    chain = MipChain(CHECKER)
    # s = 0.5 lies halfway between column 0 and column 1 (centres 0.25 and 0.75), on row 0.
    out = sample(chain, np.array([0.5]), np.array([0.25]), np.array([0.0]))[0]
    red, green = CHECKER[0, 0, :3] / 255, CHECKER[0, 1, :3] / 255
    np.testing.assert_allclose(out, (red + green) / 2, atol=1e-7)
    # t halfway between rows, and the 4-texel centre point
    out = sample(chain, np.array([0.25, 0.5]), np.array([0.5, 0.5]), np.zeros(2))
    np.testing.assert_allclose(out[0], (CHECKER[0, 0, :3] + CHECKER[1, 0, :3].astype(float)) / 510,
                               atol=1e-7)
    np.testing.assert_allclose(out[1], CHECKER[:, :, :3].reshape(-1, 3).mean(0) / 255, atol=1e-7)


def test_repeat_wrapping():
    chain = MipChain(random_image(4, 8, seed=3))
    rng = np.random.default_rng(1)
    u = rng.random(200)
    v = rng.random(200)
    lod = rng.uniform(-1, 4, 200)
    base = sample(chain, u, v, lod)
    np.testing.assert_allclose(sample(chain, np.full(1, 1.25), np.full(1, 0.3), 0.0),
                               sample(chain, np.full(1, 0.25), np.full(1, 0.3), 0.0), atol=1e-6)
    for du, dv in [(1, 0), (0, 1), (-1, 0), (3, -2), (-17, 40)]:
        np.testing.assert_allclose(sample(chain, u + du, v + dv, lod), base, atol=2e-5)


def test_repeat_wraps_across_the_edge():
    """Bilinear at s = 0 blends the last and first columns, as GL_REPEAT does."""
    chain = MipChain(CHECKER)
    out = sample(chain, np.array([0.0, 1.0]), np.array([0.25, 0.25]), np.zeros(2))
    expect = (CHECKER[0, 0, :3] + CHECKER[0, 1, :3].astype(float)) / 510
    np.testing.assert_allclose(out, [expect, expect], atol=1e-7)


def test_bottom_row_first_orientation():
    """Row 0 of the stored image is t = 0 (the bottom): v near 0 reads row 0, v near 1 the top."""
    h = 8
    img = np.zeros((h, 4, 4), np.uint8)
    img[0, :, :3] = (255, 0, 0)        # row 0: red
    img[h - 1, :, :3] = (0, 0, 255)    # top row: blue
    chain = MipChain(img)
    out = sample(chain, np.array([0.3, 0.3]), np.array([0.5 / h, 1 - 0.5 / h]), np.zeros(2))
    np.testing.assert_array_equal(out, [[1, 0, 0], [0, 0, 1]])
    # slightly above row 0's centre: still dominated by row 0, mixed with row 1 only
    out = sample(chain, np.array([0.3]), np.array([0.6 / h]), np.zeros(1))[0]
    assert out[0] > 0.85 and out[2] == 0


def test_matches_a_plain_reference_everywhere():
    """Random coordinates (far outside [0, 1] too), NPOT sizes, mixed lods, more samples than
    one internal block: equal to a straightforward float64 GL_LINEAR_MIPMAP_LINEAR."""
    rng = np.random.default_rng(7)
    for h, w in [(3, 5), (37, 64), (1, 9)]:
        chain = MipChain(random_image(h, w, seed=h * w))
        n = tex._CHUNK + 1234
        u = rng.uniform(-20, 20, n)
        v = rng.uniform(-20, 20, n)
        lod = rng.uniform(-2, chain.num_levels + 1, n)
        lod[:100] = np.round(lod[:100])  # integer lods too
        np.testing.assert_allclose(sample(chain, u, v, lod), reference_trilinear(chain, u, v, lod),
                                   atol=5e-5)


# --- mipmaps -------------------------------------------------------------------------------

def test_mip_level_sizes():
    assert mip_sizes(5, 3) == [(5, 3), (2, 1), (1, 1)]
    assert mip_sizes(256, 256) == [(2 ** k, 2 ** k) for k in range(8, -1, -1)]
    assert mip_sizes(1, 1) == [(1, 1)]
    assert mip_sizes(8, 2) == [(8, 2), (4, 1), (2, 1), (1, 1)]
    chain = MipChain(random_image(3, 5))
    assert [lv.shape for lv in chain.levels] == [(3, 5, 3), (1, 2, 3), (1, 1, 3)]
    assert chain.sizes == [(5, 3), (2, 1), (1, 1)] and chain.num_levels == 3
    chain = MipChain(random_image(256, 256))
    assert [lv.shape[:2] for lv in chain.levels] == [(2 ** k, 2 ** k) for k in range(8, -1, -1)]
    assert all(lv.dtype == np.float32 for lv in chain.levels)


#: Mip levels are stored as 8-bit RGB (as an RGB8 texture's are in OpenGL): a level is the
#: rounded average of the level above, within half a step of 1/255.
QUANT = 0.5 / 255 + 1e-6


def test_even_levels_are_2x2_box_averages_and_alpha_is_dropped():
    img = random_image(8, 16, seed=5)
    img[..., 3] = np.random.default_rng(0).integers(0, 256, img.shape[:2])
    chain = MipChain(img)
    np.testing.assert_allclose(chain.levels[0], img[..., :3] / 255, atol=1e-7)
    for k in range(1, chain.num_levels):
        prev = np.asarray(chain.levels[k - 1], np.float64)
        h, w = prev.shape[0] // 2, prev.shape[1] // 2
        if prev.shape[0] == 1:
            box = (prev[:, 0::2] + prev[:, 1::2]) / 2
        else:
            box = prev.reshape(h, 2, w, 2, 3).mean(axis=(1, 3))
        np.testing.assert_allclose(chain.levels[k], box, atol=QUANT)


def area_average(level: np.ndarray, m_h: int, m_w: int) -> np.ndarray:
    """Exact area average by supersampling: repeat every texel (m_h, m_w) times, so each
    destination texel is a block of (n_h, n_w) units."""
    n_h, n_w = level.shape[:2]
    fine = np.repeat(np.repeat(level.astype(np.float64), m_h, 0), m_w, 1)
    return fine.reshape(m_h, n_h, m_w, n_w, 3).mean(axis=(1, 3))


@pytest.mark.parametrize("h,w", [(3, 5), (7, 9), (5, 6), (1, 3), (11, 1)])
def test_odd_levels_are_area_averages(h, w):
    chain = MipChain(random_image(h, w, seed=h + w))
    for k in range(1, chain.num_levels):
        prev = np.asarray(chain.levels[k - 1])
        m_w, m_h = chain.sizes[k]
        np.testing.assert_allclose(chain.levels[k], area_average(prev, m_h, m_w), atol=QUANT)
    # 5 -> 2 along s uses the weights (1, 1, 0.5)/2.5 and (0.5, 1, 1)/2.5
    row = np.arange(5, dtype=np.uint8)[None, :, None].repeat(3, 2) * 50
    lvl1 = np.asarray(MipChain(rgba(row.repeat(2, 0))).levels[1])[0, :, 0] * 255
    np.testing.assert_allclose(lvl1, np.rint([(0 + 50 + 50) / 2.5, (50 + 150 + 200) / 2.5]),
                               atol=1e-4)


def test_constant_texture_is_constant_at_any_lod():
    rng = np.random.default_rng(2)
    for h, w in [(256, 256), (3, 5), (17, 40)]:
        img = np.empty((h, w, 4), np.uint8)
        img[...] = (200, 10, 77, 255)
        chain = MipChain(img)
        n = 500
        lod = np.concatenate([rng.uniform(-5, 15, n - 4), [0.0, 0.5, 1e6, -1e6]])
        out = sample(chain, rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), lod)
        np.testing.assert_allclose(out, np.broadcast_to(np.array([200, 10, 77]) / 255, (n, 3)),
                                   atol=1e-6)


def test_lod_beyond_the_last_level_uses_the_1x1_level():
    img = random_image(16, 16, seed=9)
    chain = MipChain(img)
    mean = img[..., :3].reshape(-1, 3).mean(0) / 255
    for lod in (4.0, 4.5, 100.0):
        out = sample(chain, np.array([0.1, 0.9]), np.array([0.7, 0.2]), lod)
        # each of the 4 levels below level 0 rounds once to 8 bits
        np.testing.assert_allclose(out, [mean, mean], atol=4 * QUANT)


def test_trilinear_halfway_is_the_mean_of_the_two_levels():
    chain = MipChain(random_image(64, 32, seed=4))
    rng = np.random.default_rng(3)
    u, v = rng.uniform(-2, 2, 1000), rng.uniform(-2, 2, 1000)
    half = sample(chain, u, v, np.full(1000, 0.5))
    l0 = sample_level(chain, u, v, 0)
    l1 = sample_level(chain, u, v, 1)
    np.testing.assert_allclose(half, (l0 + l1) / 2, atol=1e-6)
    # integer lods give the level exactly; lod <= 0 is level 0 (magnification)
    np.testing.assert_array_equal(sample(chain, u, v, np.ones(1000)), l1)
    np.testing.assert_array_equal(sample(chain, u, v, np.full(1000, -3.0)), l0)
    np.testing.assert_array_equal(sample(chain, u, v, np.zeros(1000)), l0)
    np.testing.assert_allclose(sample(chain, u, v, 2.25),
                               0.75 * sample_level(chain, u, v, 2)
                               + 0.25 * sample_level(chain, u, v, 3), atol=1e-6)


# --- level of detail -------------------------------------------------------------------------

def test_lod_formula_on_a_known_scaling():
    # 256 texels across 64 pixels: ds/dx = 1/64 -> rho = 4 texels per pixel -> lambda = 2
    lam = lod_from_derivatives(np.array([1 / 64]), np.array([0.0]),
                               np.array([0.0]), np.array([1 / 64]), 256, 256)
    np.testing.assert_allclose(lam, [2.0], atol=1e-6)
    # the larger of the two axes wins; non-square textures scale each axis by its own size
    lam = lod_from_derivatives([1 / 64, 1 / 512, 0.0], [0.0, 0.0, 1 / 32], [0.0, 0.0, 0.0],
                               [1 / 256, 1 / 512, 0.0], 256, 128)
    np.testing.assert_allclose(lam, [2.0, -1.0, 2.0], atol=1e-6)
    # rotation does not change rho: a 30 degree rotated footprint of 8 texels per pixel
    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    lam = lod_from_derivatives(8 * c / 256, 8 * s / 256, -8 * s / 256, 8 * c / 256, 256, 256)
    np.testing.assert_allclose(lam, [3.0], atol=1e-5)
    # exact definition: log2(max(|(dudx W, dvdx H)|, |(dudy W, dvdy H)|))
    rng = np.random.default_rng(0)
    d = rng.normal(size=(4, 100)) * 0.05
    expect = np.log2(np.maximum(np.hypot(d[0] * 300, d[1] * 200), np.hypot(d[2] * 300, d[3] * 200)))
    np.testing.assert_allclose(lod_from_derivatives(*d, 300, 200), expect, atol=1e-5)


def test_lod_degenerate_inputs_are_finite():
    lam = lod_from_derivatives([0.0, np.nan, np.inf, np.nan], [0.0, 0.0, 0.0, np.nan],
                               [0.0, 0.0, 0.0, np.nan], [0.0, 0.0, 0.0, np.nan], 64, 64)
    assert np.isfinite(lam).all()
    # zero footprint: GL's default MIN_LOD; infinite: MAX_LOD; any NaN derivative: 0
    np.testing.assert_array_equal(lam, [-1000, 0, 1000, 0])


# --- robustness ----------------------------------------------------------------------------

def test_nan_and_inf_inputs_give_finite_outputs():
    chain = MipChain(random_image(16, 8, seed=1))
    bad = np.array([np.nan, np.inf, -np.inf, 0.3, np.nan, 1e30, -1e30, 0.7])
    lod = np.array([0.5, np.nan, np.inf, -np.inf, np.nan, 2.0, 1.0, np.nan])
    out = sample(chain, bad, bad[::-1], lod)
    assert out.shape == (8, 3) and np.isfinite(out).all()
    assert (out >= 0).all() and (out <= 1).all()
    # non-finite values count as 0
    np.testing.assert_array_equal(sample(chain, [np.nan], [np.inf], [np.nan]),
                                  sample(chain, [0.0], [0.0], [0.0]))
    out = sample_level(chain, bad, bad, 2)
    assert np.isfinite(out).all()


def test_inputs_scalars_dtypes_and_empty():
    chain = MipChain(CHECKER)
    u32 = np.array([0.25, 0.75], np.float32)
    np.testing.assert_array_equal(sample(chain, u32, np.float32(0.25), 0),
                                  sample(chain, u32.astype(float), [0.25, 0.25], [0.0, 0.0]))
    assert sample(chain, np.array([]), np.array([]), np.array([])).shape == (0, 3)
    rgb = MipChain(CHECKER[..., :3])
    np.testing.assert_array_equal(rgb.levels[0], MipChain(CHECKER).levels[0])
    with pytest.raises(ValueError):
        MipChain(np.zeros((4, 4), np.uint8))
    with pytest.raises(IndexError):
        sample_level(chain, [0.0], [0.0], 5)


def test_levels_are_read_only():
    chain = MipChain(CHECKER)
    with pytest.raises(ValueError):
        chain.levels[0][0, 0, 0] = 1.0
