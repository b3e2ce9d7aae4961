"""Shared fixtures.  Tests that need the reference material in ../shared skip without it."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# the parsed-scene, texture, mesh, path and level-of-detail caches stay out of the user's home; tests of them give
# them a folder of their own
os.environ["CGENGINE_SCENE_CACHE"] = "off"
os.environ["CGENGINE_TEXTURE_CACHE"] = "off"
os.environ["CGENGINE_MESH_CACHE"] = "off"
os.environ["CGENGINE_PATH_CACHE"] = "off"
os.environ["CGENGINE_LOD_CACHE"] = "off"

SHARED = Path(__file__).resolve().parents[1].parent / "shared"


@pytest.fixture
def shared() -> Path:
    """The ../shared reference folder; the test is skipped when it is absent (a user's clone)."""
    if not (SHARED / "seed").is_dir():
        pytest.skip(f"reference material not found at {SHARED}")
    return SHARED


@pytest.fixture
def gl() -> str:
    """'gl' where the gl backend runs; skips without a context (fails in CI: tests/glcheck.py)."""
    from tests.glcheck import gl_or_skip

    return gl_or_skip()


@pytest.fixture
def teapot() -> Path:
    """Newell's teapot as the generator ships it (tests/test_teapot_data.py checks it against
    the reference material's copy)."""
    from generator.data import TEAPOT

    return TEAPOT


@pytest.fixture(scope="session")
def examples(tmp_path_factory) -> Path:
    """A copy of examples/ with the models and textures examples/build.py writes (they are not
    committed), built once per test run: scenes of a known look for tests that need any."""
    import importlib.util
    import shutil

    source = Path(__file__).resolve().parents[1] / "examples"
    folder = tmp_path_factory.mktemp("examples")
    for xml in source.glob("*.xml"):
        shutil.copy(xml, folder)
    shutil.copytree(source / "parts", folder / "parts")
    spec = importlib.util.spec_from_file_location("examples_build_shared", source / "build.py")
    build = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build)
    build.build(folder)
    return folder
