"""The report of ``engine check``: ``report.json`` for machines, ``index.html`` for people.

The JSON holds every image's verdict and measures, the settings and the totals.  The page
lists them in a table and shows, for each image that did not pass, the golden, the new render
and their difference (brightened eight times) side by side; those images are written under
``images/``.  Every file is written atomically.
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path

import numpy as np

#: How much the difference image is brightened: a difference of 32 shows as full white.
DIFF_GAIN = 8


def _measure(value, digits=3):
    return "" if value is None else f"{value:.{digits}f}"


def write_check_report(results, folder: Path, settings: dict, seconds: float) -> dict:
    """Write ``folder``/report.json, index.html and the images of what did not pass; returns
    the paths written."""
    from engine.io.atomic import atomic_output
    from engine.render.offscreen import save_image

    folder.mkdir(parents=True, exist_ok=True)
    rows, shown = [], []
    for r in results:
        entry = {k: _number(getattr(r, k)) for k in ("scene", "time", "golden", "status", "mae",
                                                      "over_32", "chamfer", "seconds",
                                                      "message", "warnings")}
        if r.status in ("fail", "missing") and r.images:
            entry["images"] = {}
            for kind, image in r.images.items():
                if kind == "diff":
                    image = np.repeat(np.minimum(image.astype(np.int32) * DIFF_GAIN, 255)
                                      .astype(np.uint8)[..., None], 3, axis=2)
                name = f"images/{r.golden[:-len('.png')]}.{kind}.png"
                target = folder / name
                target.parent.mkdir(parents=True, exist_ok=True)
                save_image(image, target)
                entry["images"][kind] = name
            shown.append(entry)
        rows.append(entry)
    totals = {s: sum(r.status == s for r in results)
              for s in ("pass", "updated", "fail", "missing", "error")}
    report = {"settings": settings, "seconds": round(seconds, 3), "totals": totals,
              "results": rows}
    written = {"json": folder / "report.json", "html": folder / "index.html"}
    with atomic_output(written["json"]) as out:
        out.write(json.dumps(report, indent=1, allow_nan=False).encode())
    with atomic_output(written["html"]) as out:
        out.write(_page(report, shown).encode())
    return written


def _number(value):
    """JSON has no infinity: a chamfer distance to an empty drawing is written as null."""
    return None if isinstance(value, float) and not math.isfinite(value) else value


def _page(report: dict, shown: list[dict]) -> str:
    esc = html.escape
    totals = ", ".join(f"{n} {s}" for s, n in report["totals"].items() if n)
    head = ("<tr><th>status</th><th>scene</th><th>t</th><th>MAE</th><th>over 32</th>"
            "<th>chamfer</th><th>seconds</th><th>note</th></tr>")
    body = []
    for r in report["results"]:
        over = "" if r["over_32"] is None else f"{100 * r['over_32']:.2f}%"
        when = "" if r["time"] is None else f"{r['time']:g}"
        body.append(f"<tr class='{r['status']}'><td>{r['status']}</td><td>{esc(r['scene'])}"
                    f"</td><td>{when}</td><td>{_measure(r['mae'])}</td><td>{over}</td>"
                    f"<td>{_measure(r['chamfer'], 2)}</td><td>{r['seconds']:.2f}</td>"
                    f"<td>{esc(r['message'])}</td></tr>")
    figures = []
    for r in shown:
        cells = "".join(f"<figure><img src='{esc(path)}' alt='{kind}'><figcaption>{kind}"
                        f"</figcaption></figure>" for kind, path in
                        sorted(r["images"].items(), key=lambda kv: ("golden", "render",
                                                                    "diff").index(kv[0])))
        figures.append(f"<section><h2>{esc(r['golden'])}: {r['status']}</h2>"
                       f"<p>{esc(r['message'])}</p><div class='row'>{cells}</div></section>")
    settings = esc(json.dumps(report["settings"]))
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>engine check</title>
<style>
body {{ font-family: sans-serif; margin: 1.5em; }}
table {{ border-collapse: collapse; }} td, th {{ padding: 2px 8px; border-bottom: 1px solid #ddd; }}
tr.fail td, tr.missing td, tr.error td {{ background: #fde; }}
.row {{ display: flex; gap: 1em; flex-wrap: wrap; }} img {{ max-width: 420px; image-rendering: pixelated; }}
figure {{ margin: 0; }}
</style></head><body>
<h1>engine check</h1>
<p>{totals} in {report['seconds']:.1f} s. Settings: <code>{settings}</code></p>
<table>{head}{''.join(body)}</table>
{''.join(figures)}
</body></html>
"""
