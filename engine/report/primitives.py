"""Section 1: per primitive, tessellation level against generation time, size and error.

The measurements are the generator's own (generator/accuracy.py through the ladders of
generator/bench.py): the chord error (largest distance from the analytic surface, at triangle
centroids and edge midpoints), the normal a renderer interpolates at each triangle centroid
against the exact normal there, and the vertex normals against the exact ones.  The teapot has no
closed-form distance: its position error is the midpoint error (the gap between the surface
point at each cell's parameter midpoint and the mesh point there, an upper bound of the distance),
and its interpolated normal is compared here with the exact P_v x P_u at the parameter centroid
of each triangle (:func:`patch_centroid_normal_error`).

    result = {"primitives": [{"name", "label", "rows": [row, ...]}, ...], "notes": [str, ...]}
    row = {"level", "vertices", "triangles", "time_s", "pos_err", "normal_err_deg",
           "vertex_normal_err_deg", "area_rel_err"}   (an error without a reference is None)
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from engine.core.mesh import MeshData
from engine.report.tables import markdown_table, ms, order, sci

TITLE = "Primitives: tessellation level against time and error"
#: The analytic primitives shown, in this order (the teapot follows).
PRIMITIVES = ("sphere", "torus", "cone", "cylinder")
FIGURE = "primitives.png"
_KEYS = ("level", "vertices", "triangles", "time_s", "pos_err", "normal_err_deg",
         "vertex_normal_err_deg", "area_rel_err")


def patch_centroid_normal_error(control: np.ndarray, mesh: MeshData, tessellation: int) -> float:
    """Largest angle (degrees) between the normal interpolated at a triangle's centroid (the mean
    of its three vertex normals) and the exact P_v x P_u at the triangle's parameter centroid.

    The patch mesh is a (T+1)^2 grid per patch, vertex ``p (T+1)^2 + i (T+1) + j`` at
    (u, v) = (i/T, j/T) (generator/primitives/bezier.py), so a grid triangle's parameter centroid
    is ((i0 + a/3)/T, (j0 + b/3)/T) with a, b in {1, 2}: four grids of exact normals cover every
    triangle whichever diagonal splits the cells.

    Parameters:
        control : (P, 4, 4, 3) float64 control points (engine.io.read_patch(...).control)
        mesh : the patch primitive's output for ``tessellation``
    Raises:
        ValueError: the mesh is not a T x T grid per patch.
    """
    from generator.accuracy import angle_deg, patch_normals

    n = tessellation
    if mesh.vertex_count != len(control) * (n + 1) ** 2:
        raise ValueError(f"expected {len(control)} patches of {(n + 1) ** 2} vertices, got "
                         f"{mesh.vertex_count} vertices")
    patch, rest = np.divmod(mesh.indices.astype(np.int64), (n + 1) ** 2)  # (F, 3) each
    i, j = np.divmod(rest, n + 1)
    i0, a = np.divmod(i.sum(axis=1), 3)  # 3 x the centroid, in grid steps
    j0, b = np.divmod(j.sum(axis=1), 3)
    exact = np.full((mesh.triangle_count, 3), np.nan)
    for da in (1, 2):
        for db in (1, 2):
            pick = (a == da) & (b == db)
            if pick.any():
                grid = patch_normals(control, (np.arange(n) + da / 3) / n,
                                     (np.arange(n) + db / 3) / n)  # (P, T, T, 3)
                exact[pick] = grid[patch[pick, 0], i0[pick], j0[pick]]
    if np.isnan(exact).any():
        raise ValueError("a triangle is not one half of a grid cell")
    interpolated = mesh.normals[mesh.indices].mean(axis=1)
    return float(angle_deg(interpolated, exact).max())


def _row(level: int, measured: dict) -> dict:
    return {k: (level if k == "level" else measured.get(k)) for k in _KEYS}


def measure(quick: bool, teapot: str | Path | None = None, progress=None) -> dict:
    """Run the ladders of :data:`PRIMITIVES` and the teapot (``generator.bench.TEAPOT`` unless
    ``teapot`` is given; skipped with a note when the file is absent)."""
    from engine.io.patch_file import read_patch
    from generator.bench import LADDERS, TEAPOT, primitive_rows, teapot_rows
    from generator.registry import default_registry

    ladders = {ladder.name: ladder for ladder in LADDERS}
    out: dict = {"primitives": [], "notes": []}
    for name in PRIMITIVES:
        start = time.perf_counter()
        rows = [_row(r["level"], r) for r in primitive_rows(ladders[name], quick)]
        out["primitives"].append({"name": name, "label": ladders[name].label, "rows": rows})
        if progress:
            progress(f"  {name}: {len(rows)} levels, {time.perf_counter() - start:.1f} s")
    path = Path(teapot) if teapot is not None else TEAPOT
    if not path.is_file():
        out["notes"].append(f"The teapot was skipped: no patch file at {path}.")
        return out
    start = time.perf_counter()
    control = read_patch(path).control
    patch = default_registry().get("patch")
    rows = []
    for r in teapot_rows(path, quick):
        row = _row(r["level"], r)
        mesh = patch.generate(patch_file=str(path), tessellation=r["level"])
        row["normal_err_deg"] = patch_centroid_normal_error(control, mesh, r["level"])
        rows.append(row)
    out["primitives"].append({"name": "teapot", "label": f"{path.name}, T x T per patch",
                              "rows": rows})
    if progress:
        progress(f"  teapot: {len(rows)} levels, {time.perf_counter() - start:.1f} s")
    return out


_COLUMNS = ("n", "triangles", "time ms", "pos err", "order", "normal err °", "vertex normal °",
            "area rel err")


def markdown(result: dict) -> str:
    """The section's text: what is measured, then one table per primitive."""
    parts = [
        ("Generation time is the best of up to five runs in memory (no file written). *pos err* is "
        "the largest distance of the mesh from the exact surface, in model units (the radius or "
        "major radius is 1), measured at triangle centroids and edge midpoints; *order* is the "
        "observed convergence order (2 = error falls as 1/n²). *normal err* is the normal a "
        "renderer interpolates at each triangle's centroid against the exact normal there "
        "(0 for the sphere and the cylinder, whose interpolated normals point exactly radially); "
        "*vertex normal* is the largest error of the written normals. The teapot's *pos err* is "
        "its midpoint error (surface point at each cell's parameter midpoint against the mesh "
        "there) and its *normal err* is taken at each triangle's parameter centroid."),
    ]
    for prim in result["primitives"]:
        rows, prev = [], None
        for r in prim["rows"]:
            rows.append((r["level"], f"{r['triangles']:,}", ms(r["time_s"]), sci(r["pos_err"]),
                         "-" if prev is None else order(prev["pos_err"], r["pos_err"],
                                                        prev["level"], r["level"]),
                         sci(r["normal_err_deg"]), sci(r["vertex_normal_err_deg"]),
                         "-" if r["area_rel_err"] is None else f"{r['area_rel_err']:+.2e}"))
            prev = r
        parts.append(f"### {prim['name']} ({prim['label']})\n\n" + markdown_table(_COLUMNS, rows))
    parts.extend(result["notes"])
    return "\n\n".join(parts)


def figure(result: dict, plt):
    """Three log-log panels against the triangle count: position error, interpolated normal
    error, generation time; one line per primitive."""
    from engine.report.plots import COLORS, panels, small_labels

    fig, (pos, nrm, tim) = panels(plt, 3)
    for color, prim in zip(COLORS, result["primitives"]):
        tri = np.array([r["triangles"] for r in prim["rows"]], np.float64)
        pos.loglog(tri, [r["pos_err"] for r in prim["rows"]], "o-", ms=3, color=color,
                   label=prim["name"])
        normal = np.array([r["normal_err_deg"] for r in prim["rows"]], np.float64)
        if (normal > 0).any():  # exactly 0 for the sphere and the cylinder
            keep = normal > 0
            nrm.loglog(tri[keep], normal[keep], "o-", ms=3, color=color, label=prim["name"])
        tim.loglog(tri, [1e3 * r["time_s"] for r in prim["rows"]], "o-", ms=3, color=color,
                   label=prim["name"])
    pos.set(xlabel="triangles", ylabel="position error (model units)",
            title="distance to the exact surface")
    nrm.set(xlabel="triangles", ylabel="normal error (degrees)",
            title="interpolated normal at centroids")
    tim.set(xlabel="triangles", ylabel="generation time (ms)", title="generation time")
    small_labels(pos, nrm, tim)
    pos.legend(fontsize=7)
    nrm.legend(fontsize=7, title="sphere, cylinder: 0", title_fontsize=7)
    return fig
