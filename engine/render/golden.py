"""``engine check``: render scenes and compare them with golden images, for CI.

Every (scene, time) is one image, named after the scene's path relative to the scenes' common
folder (``phase_2/test_2_3.png``; ``NAME.t2.5.png`` for ``--time 2.5``), so a course's hundreds
of ``student*/scene.xml`` keep apart.  A scene is one task for the farm's workers
(``engine.render.farm``): the worker loads it, draws each time and sends the images back;
the comparison happens here, where the goldens are.  A scene that fails to load is one line and
one entry in the report, never the end of the run.

The measures are the project's own (``engine.render.metrics``): MAE per channel, the fraction
of pixels off by more than 32 in some channel, and for line art (a scene drawn as a wireframe)
the chamfer distance between the two drawings.  An image passes when its MAE is at most
``max_mae``; a missing golden fails until ``--update`` writes it.
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from engine.core.console import KeptWarnings
from engine.core.errors import EngineError, UsageError

#: The default ``--max-mae``: a change that moves no pixel by more than a rounding passes.
DEFAULT_MAX_MAE = 1.0


@dataclass
class Result:
    """One image of the check: its scene, time, golden name, verdict and measures."""

    scene: str
    time: float | None
    golden: str
    status: str = "pass"          # pass, fail, missing, updated, error
    mae: float | None = None
    over_32: float | None = None  # fraction of pixels off by more than 32
    chamfer: float | None = None  # line art only
    seconds: float = 0.0          # the scene's load and draw, in its worker
    message: str = ""
    warnings: list = field(default_factory=list)  # what loading and drawing warned about
    images: dict = field(default_factory=dict, repr=False)  # render, golden, diff (arrays)


def scene_list(paths) -> list[Path]:
    """The scene files of ``paths``: files as given, folders for every ``*.xml`` below them
    (sorted); each once.  Raises UsageError for a path that is neither."""
    found = []
    for path in map(Path, paths):
        if path.is_dir():
            found.extend(sorted(path.rglob("*.xml")))
        elif path.exists():
            found.append(path)
        else:
            raise UsageError(f"no scene or folder at {path}")
    return list(dict.fromkeys(p.resolve() for p in found))


def golden_names(scenes: list[Path], times: list[float | None]) -> list[list[str]]:
    """Per scene, the golden file name of each time: the path relative to the scenes' common
    folder, ``.png`` for the scene's own start time, ``.tT.png`` for ``--time T``."""
    common = Path(os.path.commonpath([s.parent for s in scenes])) if scenes else Path()
    names = []
    for scene in scenes:
        stem = scene.relative_to(common).with_suffix("").as_posix()
        names.append([f"{stem}.png" if t is None else f"{stem}.t{t:g}.png" for t in times])
    return names


def check_scene(job, times: list[float | None], look: dict) -> dict:
    """A worker's task: ``{"images": [...], "line_art": bool, "seconds": s}`` for the scene of
    ``job`` at each time (None: its start time), or ``{"error": one line, "seconds": s}``."""
    from dataclasses import replace

    from engine.core.frame import RenderOptions
    from engine.ecs.frame import fills
    from engine.render.farm import _scene
    from engine.render.offscreen import render

    start = time.perf_counter()
    logger, kept = logging.getLogger("engine"), KeptWarnings()
    propagate, logger.propagate = logger.propagate, False  # they go in the report instead
    logger.addHandler(kept)
    try:
        scene = _scene(job)
        options = replace(RenderOptions(axes=scene.desc.axes), **look)
        images = [render(scene, scene.desc.start_time if t is None else t, job.size, options,
                         job.backend) for t in times]
    except EngineError as exc:  # the scene's own fault: one line in the report
        return {"error": str(exc), "seconds": time.perf_counter() - start}
    finally:
        logger.removeHandler(kept)
        logger.propagate = propagate
    return {"images": images, "line_art": not fills(scene, options.polygon),
            "warnings": kept.messages, "seconds": time.perf_counter() - start}


def _read_png(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as img:
        return np.asarray(img.convert("RGB"))


def judge(result: Result, image: np.ndarray, golden: Path, line_art: bool, max_mae: float,
          update: bool) -> None:
    """Compare ``image`` with the golden file (or write it, ``update``) into ``result``."""
    from engine.render.metrics import chamfer, foreground, fraction_over, mae
    from engine.render.offscreen import save_image

    result.images["render"] = image
    if update:
        golden.parent.mkdir(parents=True, exist_ok=True)
        save_image(image, golden)
        result.status = "updated"
        return
    if not golden.is_file():
        result.status, result.message = "missing", "no golden image (--update writes it)"
        return
    try:
        expected = _read_png(golden)
    except (OSError, ValueError) as exc:
        result.status, result.message = "fail", f"golden image unreadable: {exc}"
        return
    result.images["golden"] = expected
    if expected.shape != image.shape:
        result.status = "fail"
        result.message = (f"size {image.shape[1]}x{image.shape[0]}, golden "
                          f"{expected.shape[1]}x{expected.shape[0]}")
        return
    if np.array_equal(image, expected):  # the usual answer in CI, and each measure's zero
        result.mae, result.over_32 = 0.0, 0.0
        result.chamfer = 0.0 if line_art else None
        return
    result.mae = mae(image, expected)
    result.over_32 = fraction_over(image, expected, 32)
    if line_art:  # a distance transform: about half a second at 512x512
        result.chamfer = chamfer(foreground(image), foreground(expected))
    result.images["diff"] = np.abs(image.astype(np.int16) - expected).max(axis=2).astype(np.uint8)
    if not result.mae <= max_mae:
        result.status, result.message = "fail", f"over --max-mae {max_mae:g}"


def run_check(scenes: list[Path], golden: Path, times: list[float | None], farm, *,
              backend: str = "soft", size=None, assets=(), look=None,
              max_mae: float = DEFAULT_MAX_MAE, update: bool = False, say=print) -> list[Result]:
    """Check every scene at every time; ``say(line)`` as each scene finishes (in the order
    given); the results in that order.  ``farm``: a LocalFarm or ClusterFarm, or None to draw
    here."""
    from engine.render.farm import SceneJob, ordered

    names = golden_names(scenes, times)
    jobs = [SceneJob(scene=str(s), assets=tuple(os.path.abspath(a) for a in assets), size=size,
                     backend=backend) for s in scenes]
    look = look or {}
    outcomes = _outcomes(jobs, times, look, farm)
    results = []
    for k, outcome in enumerate(ordered(outcomes, len(jobs))):
        for name, t, image in zip(names[k], times, outcome.get("images") or [None] * len(times)):
            result = Result(scene=relative(scenes[k]), time=t, golden=name,
                            seconds=outcome["seconds"], warnings=outcome.get("warnings", []))
            if "error" in outcome:
                result.status, result.message = "error", outcome["error"]
            else:
                judge(result, image, golden / name, outcome["line_art"], max_mae, update)
            if result.status in ("pass", "updated"):
                result.images = {}  # only what did not pass is shown: hundreds of scenes fit
            results.append(result)
            say(line(result))
    return results


def _outcomes(jobs, times, look, farm):
    """``(index, outcome)`` of each scene's task as it finishes."""
    if farm is None:
        from engine.render.farm import forget

        for k, job in enumerate(jobs):
            try:
                yield k, check_scene(job, times, look)
            finally:
                forget()  # not kept past this run: its files may change before the next
        return
    tasks, early = [], {}
    for k, job in enumerate(jobs):
        try:
            tasks.append((k, farm.task(check_scene, job, times, look)))
        except EngineError as exc:  # a cluster could not read it to ship it
            early[k] = {"error": str(exc), "seconds": 0.0}
    yield from early.items()
    from engine.render.farm import forget

    try:
        for position, outcome in farm.run([task for _, task in tasks]):
            yield tasks[position][0], outcome
    finally:
        forget()  # the last scene this process checked itself (a local farm's share)


def relative(path: Path) -> str:
    """``path`` as printed: relative to the working folder when it is below it."""
    text = os.path.relpath(path)
    return str(path) if text.startswith("..") else text


def line(result: Result) -> str:
    """The one line printed for an image."""
    when = "" if result.time is None else f" t={result.time:g}"
    head = f"{result.status.upper():7s} {result.scene}{when}"
    if result.status == "error":
        return f"{head}: {result.message}"
    parts = []
    if result.mae is not None:
        parts.append(f"MAE {result.mae:.3f}, {100 * result.over_32:.2f}% over 32")
    if result.chamfer is not None:
        parts.append(f"chamfer {result.chamfer:.2f} px")
    if result.message:
        parts.append(result.message)
    if result.warnings:
        count = len(result.warnings)
        parts.append(f"{count} warning{'s' * (count != 1)}, the first: {result.warnings[0]}")
    shown = f" ({'; '.join(parts)})" if parts else ""
    return f"{head}{shown} [{result.seconds:.2f} s]"


def summary(results: list[Result], seconds: float) -> str:
    counts = {}
    for r in results:
        counts[r.status] = counts.get(r.status, 0) + 1
    scenes = len({r.scene for r in results})
    parts = [f"{counts[s]} {s if s != 'pass' else 'passed'}" for s in
             ("pass", "updated", "fail", "missing", "error") if counts.get(s)]
    return (f"{scenes} scene{'s' * (scenes != 1)}, {len(results)} image"
            f"{'s' * (len(results) != 1)}: {', '.join(parts) or 'nothing checked'} "
            f"in {seconds:.1f} s")


def failed(results: list[Result]) -> bool:
    return any(r.status in ("fail", "missing", "error") for r in results)
