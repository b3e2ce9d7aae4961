"""Image metrics (engine.render.metrics): exact values on synthetic images, the exact EDT against
brute force, and the teacher screenshots of SEED_FEATURES.md §6.3 (crop boxes, and the original
engine's MAE against them).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from engine.render.metrics import (chamfer, compare, corner_mask, edt, foreground, fraction_over,
                                   load_reference, mae)


def _black(h: int = 16, w: int = 16) -> np.ndarray:
    return np.zeros((h, w, 3), np.uint8)


def _brute_edt(mask: np.ndarray) -> np.ndarray:
    """Distance to the nearest True pixel by trying every one of them."""
    ys, xs = np.nonzero(mask)
    if ys.size == 0:
        return np.full(mask.shape, np.inf)
    yy, xx = np.mgrid[: mask.shape[0], : mask.shape[1]]
    d2 = (yy[..., None] - ys) ** 2 + (xx[..., None] - xs) ** 2
    return np.sqrt(d2.min(axis=-1))


# --- corner mask -------------------------------------------------------------------------------


def test_corner_mask_hides_two_bottom_squares():
    m = corner_mask(512, 512, 8)
    assert m.shape == (512, 512) and m.dtype == bool
    assert (~m).sum() == 2 * 64
    assert not m[504:, :8].any() and not m[504:, 504:].any()
    assert m[:504].all() and m[:, 8:504].all()  # top corners and the bottom middle are compared
    assert m[503, 0] and m[511, 8] and m[511, 503]


def test_corner_mask_sizes():
    assert corner_mask(4, 6, 0).all()
    m = corner_mask(3, 5, 2)
    assert m.astype(int).tolist() == [[1, 1, 1, 1, 1], [0, 0, 1, 0, 0], [0, 0, 1, 0, 0]]
    with pytest.raises(ValueError, match="size"):
        corner_mask(4, 4, -1)
    with pytest.raises(ValueError):
        corner_mask(0, 4)


# --- MAE and fraction over a threshold ---------------------------------------------------------


def test_mae_identical_is_zero_and_known_difference():
    a = np.random.default_rng(1).integers(0, 256, (8, 8, 3), dtype=np.uint8)
    assert mae(a, a) == 0.0
    b = _black(4, 4)
    c = b.copy()
    c[0, 0] = (30, 0, 0)  # 30 over one channel of one of 16 pixels
    assert mae(b, c) == pytest.approx(30 / 48, abs=1e-15)
    assert mae(c, b) == mae(b, c)  # no uint8 wrap-around
    mask = np.zeros((4, 4), bool)
    mask[0, :2] = True  # the differing pixel and one equal one
    assert mae(b, c, mask) == pytest.approx(30 / 6, abs=1e-15)
    assert mae(b, c, np.zeros((4, 4), bool)) == 0.0


def test_mae_full_range():
    assert mae(_black(2, 2), np.full((2, 2, 3), 255, np.uint8)) == 255.0


def test_fraction_over_is_strict_and_uses_the_largest_channel():
    a = _black(2, 2)
    b = a.copy()
    b[0, 0] = (0, 0, 32)  # not over 32
    b[0, 1] = (0, 33, 0)  # over
    b[1, 0] = (10, 20, 30)
    assert fraction_over(a, b, 32) == 0.25
    assert fraction_over(b, a, 31) == 0.5
    mask = np.array([[False, True], [False, False]])
    assert fraction_over(a, b, 32, mask) == 1.0


def test_shape_errors():
    with pytest.raises(ValueError, match="same shape"):
        mae(_black(4, 4), _black(4, 5))
    with pytest.raises(ValueError, match="mask shape"):
        fraction_over(_black(4, 4), _black(4, 4), mask=np.ones((4, 5), bool))
    with pytest.raises(ValueError):
        foreground(np.zeros((4, 4), np.uint8))


# --- foreground and chamfer --------------------------------------------------------------------


def test_foreground_threshold():
    img = _black(1, 4)
    img[0] = [(40, 0, 0), (0, 41, 0), (0, 0, 255), (40, 40, 40)]
    assert foreground(img).tolist() == [[False, True, True, False]]
    assert foreground(img, threshold=0).tolist() == [[True, True, True, True]]


def test_chamfer_of_a_line_shifted_by_one_pixel_is_one():
    a = np.zeros((32, 32), bool)
    a[10, 4:28] = True
    assert chamfer(a, np.roll(a, 1, axis=0)) == 1.0
    assert chamfer(a, np.roll(a, -1, axis=0)) == 1.0
    diag = np.eye(32, dtype=bool)
    beside = np.eye(32, k=1, dtype=bool)  # one column to the right: still 1 from every pixel
    assert chamfer(diag, beside) == 1.0
    assert chamfer(a, a) == 0.0


def test_chamfer_known_values():
    a = np.zeros((16, 16), bool)
    b = np.zeros((16, 16), bool)
    a[0, 0] = True
    b[3, 4] = True
    assert chamfer(a, b) == 5.0  # a 3-4-5 triangle
    b[0, 0] = True  # A -> B: 0; B -> A: (0 + 5) / 2
    assert chamfer(a, b) == 0.5 * (0.0 + 2.5)
    assert chamfer(b, a) == chamfer(a, b)


def test_chamfer_empty_sets():
    empty = np.zeros((8, 8), bool)
    one = empty.copy()
    one[2, 3] = True
    assert chamfer(empty, empty) == 0.0
    assert chamfer(one, empty) == np.inf
    assert chamfer(empty, one) == np.inf


# --- exact Euclidean distance transform --------------------------------------------------------


@pytest.mark.parametrize("seed", range(40))
def test_edt_equals_brute_force_on_random_masks(seed):
    rng = np.random.default_rng(seed)
    h, w = rng.integers(1, 24, 2)
    p = [0.003, 0.03, 0.2, 0.6, 0.97][seed % 5]
    mask = rng.random((h, w)) < p
    assert np.array_equal(edt(mask), _brute_edt(mask))  # exact: both are sqrt of an integer


def test_edt_special_cases():
    assert np.all(edt(np.zeros((5, 7), bool)) == np.inf)
    assert np.all(edt(np.ones((5, 7), bool)) == 0.0)
    m = np.zeros((512, 512), bool)
    m[0, 0] = True
    d = edt(m)
    assert d[511, 511] == np.hypot(511, 511) and d[0, 511] == 511.0 and d[300, 0] == 300.0
    with pytest.raises(ValueError):
        edt(np.zeros((2, 2, 2), bool))


def test_edt_matches_scipy():
    ndimage = pytest.importorskip("scipy.ndimage")
    mask = np.random.default_rng(7).random((200, 300)) < 0.01
    assert np.allclose(edt(mask), ndimage.distance_transform_edt(~mask), rtol=0, atol=1e-12)


def test_chamfer_is_fast_at_512():
    rng = np.random.default_rng(3)
    a = rng.random((512, 512)) < 0.02
    b = rng.random((512, 512)) < 0.02
    best = min(_timed(chamfer, a, b) for _ in range(3))
    assert best < 0.5


def _timed(fn, *args) -> float:
    t = time.perf_counter()
    fn(*args)
    return time.perf_counter() - t


# --- compare -----------------------------------------------------------------------------------


def test_compare_report_and_default_corner_mask():
    a = _black(32, 32)
    a[5, 2:30] = 255
    b = np.roll(a, 1, axis=0)
    r = compare(a, b)
    assert set(r) == {"mae", "frac_over_32", "chamfer"}
    assert r["chamfer"] == 1.0
    assert r["frac_over_32"] == pytest.approx(2 * 28 / (32 * 32 - 128))
    c = a.copy()
    c[31, 0] = 255  # inside the bottom-left corner square: ignored by default
    assert compare(a, c)["mae"] == 0.0
    assert compare(a, c, np.ones((32, 32), bool))["mae"] > 0.0


# --- load_reference on synthetic screenshots ---------------------------------------------------


def _screenshot(tmp_path: Path, size: tuple[int, int], box, name: str = "shot.png") -> np.ndarray:
    """Write a fake screenshot: grey border, white title bar, a random client area in ``box``."""
    w, h = size
    img = np.full((h, w, 4), 255, np.uint8)
    img[:, :, :3] = 200
    img[:30] = 255
    l, t, r, b = box
    client = np.random.default_rng(0).integers(0, 256, (b - t, r - l, 3), dtype=np.uint8)
    img[t:b, l:r, :3] = client
    Image.fromarray(img, "RGBA").save(tmp_path / name)
    return client


def test_load_reference_usual_crop(tmp_path):
    client = _screenshot(tmp_path, (514, 544), (1, 31, 513, 543))
    ref = load_reference(tmp_path / "shot.png", "test_1_1")
    assert ref.shape == (512, 512, 3) and ref.dtype == np.uint8
    assert np.array_equal(ref, client)


def test_load_reference_pads_cut_rows_and_reports_them(tmp_path):
    client = _screenshot(tmp_path, (514, 540), (1, 30, 513, 540))
    ref, valid = load_reference(tmp_path / "shot.png", "test_2_3", return_valid=True)
    assert ref.shape == (512, 512, 3) and valid.shape == (512, 512)
    assert np.array_equal(ref[:510], client) and not ref[510:].any()
    assert valid[:510].all() and not valid[510:].any()


def test_load_reference_errors(tmp_path):
    Image.new("RGB", (100, 80)).save(tmp_path / "odd.png")
    with pytest.raises(ValueError, match="unknown screenshot size 100x80"):
        load_reference(tmp_path / "odd.png", "test_1_1")
    _screenshot(tmp_path, (514, 544), (1, 31, 513, 543))
    with pytest.raises(ValueError, match="'test_2_3' should be 514x540"):
        load_reference(tmp_path / "shot.png", "test_2_3")
    _screenshot(tmp_path, (514, 540), (1, 30, 513, 540), "cut.png")
    with pytest.raises(ValueError, match="should be 514x544"):
        load_reference(tmp_path / "cut.png", "4_1")
    assert load_reference(tmp_path / "cut.png", None).shape == (512, 512, 3)  # by size alone


# --- the teacher screenshots and the original engine's renders (need ../shared) ----------------

#: SEED_FEATURES.md §6.3, "Original engine vs teacher": scene -> (MAE, frac > 32 or None), as
#: printed there; a measurement matches when it rounds to the printed digits.
SEED_TABLE = {
    "4_1": ("0.04", "0.0004"),
    "4_2": ("0.04", "0.0004"),
    "4_3": ("0.74", "0.009"),
    "4_4": ("1.14", "0.013"),
    "4_5": ("2.05", "0.040"),
    "4_6": ("17.6", "0.32"),
    "1_1": ("2.4", None),
    "1_2": ("18.4", None),
    "2_1": ("2.0", None),
    "2_4": ("23.9", None),
    "3_1": ("3.1", None),
    "3_2": ("20.3", None),
}


def _teacher_png(shared: Path, key: str) -> Path:
    scenes = shared / "seed-tests" / "scenes"
    found = sorted(scenes.glob(f"*/test_{key}.png")) + sorted(scenes.glob(f"*/{key}.png"))
    assert len(found) == 1, f"teacher screenshot for {key}: {found}"
    return found[0]


def _pair(shared: Path, key: str):
    """(original render, cropped teacher reference, mask = captured pixels & corner mask)."""
    ours = np.asarray(Image.open(shared / "seed-tests" / "original-renders" / f"prof_test_{key}.png")
                      .convert("RGB"))
    ref, valid = load_reference(_teacher_png(shared, key), key, return_valid=True)
    return ours, ref, valid & corner_mask(*valid.shape, 8)


def _rounds_to(value: float, printed: str) -> bool:
    decimals = len(printed.split(".")[1])
    return abs(value - float(printed)) <= 0.5 * 10.0**-decimals + 1e-12


def test_every_teacher_screenshot_crops_to_its_client_area(shared):
    pngs = sorted((shared / "seed-tests" / "scenes").glob("*/*.png"))
    assert len(pngs) == 18
    for png in pngs:
        ref, valid = load_reference(png, png.stem, return_valid=True)
        expected = (800, 800) if png.stem == "4_7" else (512, 512)
        assert ref.shape == (*expected, 3), png.name
        rows = {"test_2_3": 510, "test_2_4": 511}.get(png.stem, expected[0])
        assert valid.sum() == rows * expected[1], png.name
        # No title bar or border left: the background is black along all four edges.
        top, left, right = ref[0].max(axis=1), ref[:, 0].max(axis=1), ref[:, -1].max(axis=1)
        bottom = ref[rows - 1, 8:-8].max(axis=1)  # between the masked corners
        for edge in (top, left, right, bottom):
            assert np.median(edge) < 40, png.name


@pytest.mark.parametrize("key", ["1_1", "2_2", "2_3", "2_4", "4_1"])
def test_crops_align_with_the_original_renders(shared, key):
    ours, ref, mask = _pair(shared, key)
    inner = mask.copy()
    inner[:3], inner[-3:], inner[:, :3], inner[:, -3:] = False, False, False, False
    errors = {(dy, dx): mae(np.roll(ours, (dy, dx), (0, 1)), ref, inner)
              for dy in range(-3, 4) for dx in range(-3, 4)}
    assert min(errors, key=errors.get) == (0, 0)


def test_original_render_of_4_1_matches_the_teacher(shared):
    ours, ref, mask = _pair(shared, "4_1")
    r = compare(ours, ref, mask)
    assert abs(r["mae"] - 0.04) <= 0.02
    assert r["mae"] == pytest.approx(0.0372, abs=1e-4)  # measured; 0.0404 without the corner mask
    assert r["frac_over_32"] == pytest.approx(0.00037, abs=1e-5)
    assert r["chamfer"] < 0.01


@pytest.mark.parametrize("key", sorted(SEED_TABLE))
def test_original_renders_reproduce_the_seed_table(shared, key):
    ours, ref, mask = _pair(shared, key)
    mae_printed, frac_printed = SEED_TABLE[key]
    assert _rounds_to(mae(ours, ref, mask), mae_printed)
    if frac_printed is not None:
        assert _rounds_to(fraction_over(ours, ref, 32, mask), frac_printed)


def test_the_seed_table_needs_the_corner_mask(shared):
    """Without the corner mask 4_5 would read 2.06, not the printed 2.05."""
    ours, ref, mask = _pair(shared, "4_5")
    valid = np.ones(mask.shape, bool)
    assert _rounds_to(mae(ours, ref, mask), "2.05")
    assert not _rounds_to(mae(ours, ref, valid), "2.05")
