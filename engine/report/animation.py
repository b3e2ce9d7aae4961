"""Section 3: the Catmull-Rom path preview, sample count against deviation from the exact curve.

A path is drawn as a closed polyline through samples of its curve (engine/ecs/frame.py draws
``CurveSet.polyline(PATH_ERROR)``).  Its error is the chord error: each chord stands in for the
arc between its two samples, and the deviation is the largest distance from a point of that arc
(the exact curve, ``CurveSet.evaluate_at``, at :data:`DENSE` or more phases per loop) to its
chord.  Measured for uniform sampling (S equal phase steps per loop) and for the adaptive
``polyline(rel_error)``, whose promise is a deviation within rel_error times the loop's size (the
largest extent of its control points).

    result = {"loops": [{"name", "size", "uniform": [row, ...], "adaptive": [row, ...]}, ...]}
    uniform row = {"samples", "deviation", "relative", "time_s"}
    adaptive row = {"rel_error", "samples", "deviation", "relative", "time_s"}
"""

from __future__ import annotations

import time

import numpy as np

from engine.report.tables import markdown_table, order, sci

TITLE = "Animation: Catmull-Rom path preview, samples against deviation"
FIGURE = "animation.png"
UNIFORM = (4, 8, 16, 32, 64, 128, 256, 512, 1024)
QUICK_UNIFORM = (4, 8, 16, 32, 64, 128, 256)
REL_ERRORS = (1e-2, 1e-3, 2e-4, 1e-4, 1e-5, 1e-6)
QUICK_REL_ERRORS = (1e-2, 1e-3, 2e-4, 1e-4)
#: Exact points per loop at least (spread over its chords, and at least 32 per chord).
DENSE = 16384
_PER_CHORD = 32

#: name -> control points of a closed loop.
LOOPS: dict[str, np.ndarray] = {
    # examples/animation.xml: the cone's flight, rising and falling around the turnstile
    "flyer (examples/animation.xml, 8 points)": np.array(
        [[3, 0.5, 0], [2.1, 1.5, 2.1], [0, 0.5, 3], [-2.1, 1.5, 2.1], [-3, 0.5, 0],
         [-2.1, 1.5, -2.1], [0, 0.5, -3], [2.1, 1.5, -2.1]], np.float64),
    # an orbit as the solar-system scenes write one: points on a circle of radius 5
    "orbit (12 points on a circle)": np.stack(
        [5 * np.cos(np.arange(12) * np.pi / 6), np.zeros(12), 5 * np.sin(np.arange(12) * np.pi / 6)],
        axis=1),
    # segments of very different lengths: uniform phases waste samples on the short ones
    "uneven (6 points, short and long legs)": np.array(
        [[0, 0, 0], [0.2, 0, 0.1], [0.3, 0, 0.4], [4, 1, 2], [3, 0, -3], [-2, 0.5, -1]],
        np.float64),
}


def chord_deviation(curves, phase: np.ndarray, dense: int = DENSE) -> float:
    """Largest distance from the exact arc between consecutive samples to their chord.

    Parameters:
        curves : engine.core.curves.CurveSet holding one loop
        phase : (S,) float64 sample phases in [0, 1), S >= 2 (sorted here; the loop closes from
            the last back to the first)
        dense : exact points per loop at least; each chord gets max(32, dense / S) of them
    Returns:
        the deviation in model units.
    """
    phase = np.sort(np.asarray(phase, np.float64))
    if phase.ndim != 1 or len(phase) < 2:
        raise ValueError(f"expected (S,) phases with S >= 2, got shape {phase.shape}")
    s = len(phase)
    step = np.append(phase[1:], phase[0] + 1.0) - phase  # (S,) phase span of each chord
    per = max(_PER_CHORD, -(-dense // s))
    frac = np.arange(1, per) / per                        # interior points of each arc
    zero = np.zeros(s, np.int64)
    a, _ = curves.evaluate_at(zero, phase)                # (S, 3) chord starts
    b = np.roll(a, -1, axis=0)                            # (S, 3) chord ends
    q = (phase[:, None] + step[:, None] * frac[None, :]) % 1.0
    p, _ = curves.evaluate_at(np.zeros(q.size, np.int64), q.ravel())
    p = p.reshape(s, per - 1, 3)                          # (S, per - 1, 3) exact arc points
    ab = b - a
    length2 = np.einsum("ij,ij->i", ab, ab)
    t = np.einsum("ikj,ij->ik", p - a[:, None], ab) / np.where(length2 > 0, length2, 1.0)[:, None]
    foot = a[:, None] + np.clip(t, 0.0, 1.0)[..., None] * ab[:, None]
    return float(np.linalg.norm(p - foot, axis=2).max())


def best_time(fn, budget_s: float = 0.05, runs: int = 50) -> float:
    """Best of up to ``runs`` calls of ``fn()`` while their total stays under ``budget_s``."""
    best, total, count = np.inf, 0.0, 0
    while count == 0 or (count < runs and total + best < budget_s):
        start = time.perf_counter()
        fn()
        elapsed = time.perf_counter() - start
        best, total, count = min(best, elapsed), total + elapsed, count + 1
    return float(best)


def measure(quick: bool, progress=None) -> dict:
    """Uniform and adaptive sampling of every loop of :data:`LOOPS`."""
    from engine.core.curves import CurveSet

    counts = QUICK_UNIFORM if quick else UNIFORM
    levels = QUICK_REL_ERRORS if quick else REL_ERRORS
    budget = 0.01 if quick else 0.05
    out = []
    for name, points in LOOPS.items():
        curves = CurveSet([points], [10.0])
        size = float(np.ptp(points, axis=0).max())
        uniform = []
        for s in counts:
            phase = np.arange(s) / s
            which = np.zeros(s, np.int64)
            seconds = best_time(lambda c=curves, w=which, p=phase: c.evaluate_at(w, p), budget)
            dev = chord_deviation(curves, phase)
            uniform.append({"samples": s, "deviation": dev, "relative": dev / size,
                            "time_s": seconds})
        adaptive = []
        for rel in levels:
            _, phase, per_loop, _ = curves.polyline(rel)
            seconds = best_time(lambda c=curves, r=rel: c.polyline(r), budget)
            dev = chord_deviation(curves, phase)
            adaptive.append({"rel_error": rel, "samples": int(per_loop[0]), "deviation": dev,
                             "relative": dev / size, "time_s": seconds})
        out.append({"name": name, "size": size, "uniform": uniform, "adaptive": adaptive})
        if progress:
            progress(f"  {name}: done")
    return {"loops": out}


def _us(seconds: float) -> str:
    return f"{seconds * 1e6:.0f}" if seconds >= 1e-4 else f"{seconds * 1e6:.1f}"


def markdown(result: dict) -> str:
    """The section's text: the measure, then the uniform and the adaptive table."""
    from engine.core.paths import PATH_ERROR

    parts = [
        ("Each chord of the drawn polyline stands in for the arc of the exact curve between its "
        "two samples; *deviation* is the largest distance from that arc to the chord (model "
        "units), *relative* the same divided by the loop's size (largest extent of its control "
        "points). *µs* is the time to compute the samples (best of repeated runs). The engine "
        f"draws paths with the adaptive sampling at rel_error = {PATH_ERROR:g}."),
    ]
    rows = []
    for loop in result["loops"]:
        prev = None
        for r in loop["uniform"]:
            rows.append((loop["name"], r["samples"], sci(r["deviation"]), sci(r["relative"]),
                         "-" if prev is None else order(prev["deviation"], r["deviation"],
                                                        prev["samples"], r["samples"]),
                         _us(r["time_s"])))
            prev = r
    parts.append("### Uniform sampling (S equal phase steps per loop)\n\n" + markdown_table(
        ("loop", "samples S", "deviation", "relative", "order", "µs"), rows))
    rows = []
    for loop in result["loops"]:
        for r in loop["adaptive"]:
            rows.append((loop["name"], f"{r['rel_error']:g}", r["samples"],
                         sci(r["deviation"]), sci(r["relative"]),
                         "yes" if r["relative"] <= r["rel_error"] else "**no**",
                         _us(r["time_s"])))
    parts.append("### Adaptive sampling (`CurveSet.polyline(rel_error)`)\n\n" + markdown_table(
        ("loop", "rel_error", "samples", "deviation", "relative", "within rel_error", "µs"),
        rows))
    return "\n\n".join(parts)


def figure(result: dict, plt):
    """Two log-log panels: relative deviation against samples per loop (uniform lines, adaptive
    markers) and against the time to compute the samples."""
    from engine.report.plots import COLORS, panels, plain_log_ticks, small_labels

    fig, (count, speed) = panels(plt, 2)
    for color, loop in zip(COLORS, result["loops"]):
        short = loop["name"].split(" (")[0]
        u, a = loop["uniform"], loop["adaptive"]
        count.loglog([r["samples"] for r in u], [r["relative"] for r in u], "-", color=color,
                     label=f"{short}, uniform")
        count.loglog([r["samples"] for r in a], [r["relative"] for r in a], "D", ms=4,
                     color=color, label=f"{short}, adaptive")
        speed.loglog([1e6 * r["time_s"] for r in u], [r["relative"] for r in u], "-",
                     color=color, label=f"{short}, uniform")
        speed.loglog([1e6 * r["time_s"] for r in a], [r["relative"] for r in a], "D", ms=4,
                     color=color, label=f"{short}, adaptive")
    samples = [r["samples"] for loop in result["loops"] for r in loop["uniform"]]
    if samples:
        s = np.array([min(samples), max(samples)], np.float64)
        count.loglog(s, 2.0 / s**2, ":", color="gray", label="1/S² slope")
    count.set(xlabel="samples per loop", ylabel="deviation / loop size",
              title="chord deviation against samples")
    speed.set(xlabel="time to sample (µs)", ylabel="deviation / loop size",
              title="chord deviation against time")
    small_labels(count, speed)
    count.legend(fontsize=6, ncol=2)
    plain_log_ticks(speed.xaxis, [1e6 * r["time_s"] for loop in result["loops"]
                                  for r in loop["uniform"] + loop["adaptive"]])
    return fig
