"""Figures for the report, when matplotlib is installed (the optional ``report`` extra).

matplotlib is imported on first use, with the non-interactive Agg canvas, and only here: without
it :func:`try_pyplot` returns None and the report keeps its tables and says the plots were
skipped.  Figures are sized and compressed to stay well under 100 KB as PNG (they go into the
repository's docs/img/).
"""

from __future__ import annotations

import io
import os

#: Figure width in inches and the PNG resolution: 900 px wide.
WIDTH_IN = 10.0
DPI = 90
#: One colour per series, the same order in every figure (matplotlib's default cycle).
COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2")

INSTALL_HINT = "pip install 'cg-scene-engine[report]' (or pip install matplotlib)"


def try_pyplot():
    """matplotlib.pyplot with the Agg backend, or None when matplotlib cannot be imported."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    return plt


def panels(plt, count: int, height_in: float = 3.3):
    """A figure of ``count`` side-by-side axes (fig, list of axes), with a light grid."""
    fig, axes = plt.subplots(1, count, figsize=(WIDTH_IN, height_in), squeeze=False)
    for ax in axes[0]:
        ax.grid(True, which="major", alpha=0.3)
        ax.tick_params(labelsize=8)
    return fig, list(axes[0])


def small_labels(*axes) -> None:
    """The report's type sizes: 9 pt titles, 8 pt axis labels (the PNGs are small)."""
    for ax in axes:
        ax.title.set_fontsize(9)
        ax.xaxis.label.set_fontsize(8)
        ax.yaxis.label.set_fontsize(8)


def plain_log_ticks(axis, values) -> None:
    """Label a log ``axis`` at 1-2-5 steps inside the range of ``values`` in plain numbers
    (matplotlib's default labels minor ticks as 3x10^1 on a range under a decade: they overlap)."""
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    lo, hi = min(values), max(values)
    ticks = [m * 10.0**e for e in range(-6, 7) for m in (1, 2, 5) if lo <= m * 10.0**e <= hi]
    if len(ticks) < 2:
        return
    axis.set_major_locator(FixedLocator(ticks))
    axis.set_major_formatter(ScalarFormatter())
    axis.set_minor_formatter(NullFormatter())


def save_png(plt, fig, path: str | os.PathLike) -> int:
    """Write ``fig`` as a PNG to ``path`` atomically and close it; returns the file size.

    A palette (256 colours) PNG is what Pillow makes of the line art: about a third of the RGBA
    size, with no visible change for plots of a few flat colours.
    """
    from PIL import Image

    from engine.io.atomic import atomic_output

    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI)
    plt.close(fig)
    buffer.seek(0)
    with Image.open(buffer) as im:
        small = im.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    out = io.BytesIO()
    small.save(out, format="PNG", optimize=True)
    with atomic_output(path) as handle:
        handle.write(out.getvalue())
    return len(out.getvalue())
