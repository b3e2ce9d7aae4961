"""``engine render --cluster``: frames drawn by the workers of a Dask cluster.

The scene's files are shipped (no shared file system: the tests move the originals away), the
output is the bytes ``--workers 1`` writes, and a worker killed mid-run costs nothing but time.
"""

from __future__ import annotations

import os
import shutil
import signal
from pathlib import Path

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")

from engine.cli import main  # noqa: E402
from engine.ecs.scene import load_scene  # noqa: E402
from engine.render import cluster as cluster_module  # noqa: E402
from engine.render.cluster import ClusterFarm, bundle, on_worker, scene_files  # noqa: E402
from engine.render.farm import SceneJob, render_times  # noqa: E402
from engine.render.offscreen import render_animation  # noqa: E402



@pytest.fixture
def animation(examples) -> Path:
    return examples / "animation.xml"


@pytest.fixture(scope="module")
def local_cluster():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=":0")
    yield cluster
    cluster.close()


def test_cluster_frames_are_the_bytes_of_one_worker(animation, tmp_path, local_cluster, capsys):
    outputs = []
    for extra in (["--workers", "1"], ["--cluster", local_cluster.scheduler_address]):
        out = tmp_path / f"{len(outputs)}.webp"
        assert main(["render", str(animation), "-o", str(out), "--frames", "6", "--size",
                     "64x48", "--backend", "soft", *extra]) == 0
        outputs.append(out.read_bytes())
    assert outputs[0] == outputs[1]
    assert "2 cluster workers" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["0.webp", "1.webp"]


def _scene_elsewhere(tmp_path: Path, examples: Path) -> tuple[Path, Path, Path]:
    """A scene that finds its files in all the ways a scene can: an include beside it, a model
    in an --assets folder, a texture by absolute path.  Returns (scene, assets, texture)."""
    project = tmp_path / "project"
    (project / "parts").mkdir(parents=True)
    assets = tmp_path / "shared_models"
    assets.mkdir()
    shutil.copy(examples / "models" / "box_1_1.3d", assets / "crate.3d")
    texture = tmp_path / "pictures" / "wood.png"
    texture.parent.mkdir()
    rng = np.random.default_rng(3)
    from PIL import Image

    Image.fromarray(rng.integers(0, 255, (16, 16, 3), dtype=np.uint8)).save(texture)
    (project / "parts" / "crate.xml").write_text(
        f"<world><group><transform><rotate time='4' x='0' y='1' z='0'/></transform><models>"
        f"<model file='crate.3d'><texture file='{texture}'/></model></models></group></world>")
    scene = project / "scene.xml"
    scene.write_text(
        "<world><window width='48' height='36'/><camera><position x='2' y='2' z='3'/>"
        "<lookAt x='0' y='0' z='0'/></camera><lights><light type='point' posX='3' posY='4' "
        "posZ='5'/></lights><group file='parts/crate.xml'/></world>")
    return scene, assets, texture


def test_a_bundle_holds_what_loading_reads_and_renders_without_the_originals(tmp_path,
                                                                             examples):
    scene, assets, texture = _scene_elsewhere(tmp_path, examples)
    files = scene_files(str(scene), (str(assets),))
    assert set(files) == {str(scene), str(scene.parent / "parts" / "crate.xml"),
                          str(assets / "crate.3d"), str(texture)}
    job = SceneJob(scene=str(scene), assets=(str(assets),), backend="soft")
    here = render_times(job, [0.0, 1.0])
    shipped = bundle(job.scene, job.assets)
    moved = tmp_path.parent / (tmp_path.name + "-moved")
    tmp_path.rename(moved)  # as on another machine: none of the original paths exist
    try:
        with pytest.raises(Exception):
            load_scene(scene, assets=[assets])
        there = on_worker(shipped, render_times, job, [0.0, 1.0])
    finally:
        moved.rename(tmp_path)
    assert all(np.array_equal(a, b) for a, b in zip(here, there))
    assert not np.array_equal(here[0], here[1])  # the crate turns: two different frames


def test_a_worker_killed_mid_run_is_recomputed(animation, tmp_path, local_cluster):
    scene = load_scene(animation)
    render_animation(scene, tmp_path / "one.gif", 16, 8.0, size=(48, 36), backend="soft")
    killed = []

    def kill_one_worker(done, total):
        if not killed:  # both workers hold tasks now: one dies with its frames in flight
            nanny = next(iter(local_cluster.workers.values()))
            os.kill(nanny.process.process.pid, signal.SIGKILL)
            killed.append(done)

    with distributed.Client(local_cluster, set_as_default=False) as client, \
            ClusterFarm("", client=client) as farm:
        render_animation(scene, tmp_path / "cluster.gif", 16, 8.0, size=(48, 36),
                         backend="soft", progress=kill_one_worker, farm=farm)
    assert killed and killed[0] < 16
    assert (tmp_path / "one.gif").read_bytes() == (tmp_path / "cluster.gif").read_bytes()


def test_an_unreachable_scheduler_is_one_line(animation, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cluster_module, "CONNECT_TIMEOUT", 1)
    assert main(["render", str(animation), "-o", str(tmp_path / "a.gif"), "--frames", "3",
                 "--backend", "soft", "--cluster", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in err
    assert not list(tmp_path.iterdir())


def test_without_dask_the_cluster_option_says_what_to_install(animation, tmp_path, capsys,
                                                              monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "distributed", None)  # import fails
    assert main(["render", str(animation), "-o", str(tmp_path / "a.gif"), "--frames", "3",
                 "--cluster", "tcp://127.0.0.1:9"]) == 2
    assert "pip install 'cg-scene-engine[cluster]'" in capsys.readouterr().err


def test_check_on_a_cluster_gives_the_local_verdicts(examples, tmp_path, local_cluster):
    import json

    scenes = [examples / name for name in ("animation.xml", "primitives.xml")]
    bad = tmp_path / "bad.xml"
    bad.write_text("<world><group>")  # cannot even be read to ship it: one error line
    golden = tmp_path / "golden"
    # the same scenes each time: their names are their paths below the scenes' common folder
    assert main(["check", *map(str, scenes), str(bad), "--golden", str(golden), "--update",
                 "--report", str(tmp_path / "r0"), "--size", "64x48", "--workers", "1"]) == 1
    assert main(["check", *map(str, scenes), str(bad), "--golden", str(golden), "--report",
                 str(tmp_path / "r1"), "--size", "64x48", "--cluster",
                 local_cluster.scheduler_address]) == 1
    data = json.loads((tmp_path / "r1" / "report.json").read_text())
    assert [(r["status"], r["mae"]) for r in data["results"]] == [("pass", 0.0), ("pass", 0.0),
                                                                  ("error", None)]
