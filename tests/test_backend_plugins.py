"""Backends are plugins: a third-party backend registered in ``cgengine.backends`` renders
through ``engine render --backend NAME``; the registry reports what can run and why."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from PIL import Image

from engine.backends import ENTRY_POINT_GROUP, choose, describe
from engine.core.errors import RegistryError
from engine.io import write_3d
from generator.registry import default_registry

IDS_BACKEND = textwrap.dedent('''
    """A tiny third-party backend: the entity-id buffer as colours, from the soft rasterizer."""
    import numpy as np
    from engine.backends.base import Backend
    from engine.backends.soft import SoftBackend

    class IdColours(Backend):
        name = "idcolours"

        def __init__(self, width, height):
            super().__init__(width, height)
            self.inner = SoftBackend(width, height)

        def upload(self, meshes, textures):
            self.inner.upload(meshes, textures)

        def draw(self, frame):
            self.inner.draw(frame)

        def read_ids(self):
            return self.inner.read_ids()

        def read_color(self):
            ids = self.read_ids()
            rgb = np.stack([(ids * 80) % 256, (ids * 40) % 256, (ids > 0) * 255], axis=-1)
            return rgb.astype(np.uint8)

    class Never(Backend):
        name = "never"

        @classmethod
        def availability(cls):
            return False, "needs hardware this machine lacks"
''')


def _install(site):
    (site / "idplug.py").write_text(IDS_BACKEND)
    info = site / "idplug-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: idplug\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        f"[{ENTRY_POINT_GROUP}]\nidcolours = idplug:IdColours\nnever = idplug:Never\n"
        "broken = idplug:DoesNotExist\n")


def test_third_party_backend_renders_through_the_cli(tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    _install(site)
    write_3d(tmp_path / "ball.3d", default_registry().get("sphere")(radius=1, slices=12, stacks=6))
    (tmp_path / "s.xml").write_text(
        "<world><window width='32' height='32'/><camera><position x='0' y='0' z='5'/>"
        "<lookAt x='0' y='0' z='0'/></camera><lights><light type='point' posX='0' posY='0' "
        "posZ='5'/></lights><group><models><model file='ball.3d' name='b'/></models></group>"
        "</world>")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), *sys.path]))

    def engine(*args):
        return subprocess.run([sys.executable, "-m", "engine.cli", *args], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=120)

    listing = engine("backends")
    assert listing.returncode == 0
    lines = {line.split()[0]: line for line in listing.stdout.splitlines()}
    assert "available" in lines["soft"] and "available" in lines["idcolours"]
    assert "unavailable" in lines["never"] and "hardware this machine lacks" in lines["never"]
    assert "unavailable" in lines["broken"] and "failed to load" in lines["broken"]

    done = engine("render", "s.xml", "-o", "ids.png", "--backend", "idcolours", "--no-axes")
    assert done.returncode == 0, done.stderr
    img = np.asarray(Image.open(tmp_path / "ids.png"))
    assert tuple(img[0, 0]) == (0, 0, 0) and img[16, 16, 2] == 255  # background / the ball

    refused = engine("render", "s.xml", "-o", "x.png", "--backend", "never")
    assert refused.returncode == 2 and "cannot run here" in refused.stderr
    assert not (tmp_path / "x.png").exists()


def test_registry_names_what_is_available():
    names = {name for name, _, _ in describe()}
    assert "soft" in names
    cls, message = choose("auto")
    assert message.startswith("using the ")
    with pytest.raises(RegistryError, match="unknown backend 'nope'"):
        choose("nope")


def test_soft_path_does_not_import_opengl(tmp_path):
    code = ("import sys; from engine.backends import choose; cls, _ = choose('soft'); "
            "cls(4, 4); import engine.render.offscreen; "
            "print(any(m.split('.')[0] in ('moderngl', 'pyglet') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "False", out.stderr


def test_builtin_backends_are_found_without_scanning_the_installed_packages():
    """``gl`` and ``soft`` load without importlib.metadata (20-35 ms of every start), and they
    are the ones the project's pyproject.toml registers."""
    import tomllib
    from pathlib import Path

    from engine.backends import BUILTIN, ENTRY_POINT_GROUP

    pyproject = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())
    assert pyproject["project"]["entry-points"][ENTRY_POINT_GROUP] == BUILTIN
    code = ("import sys; from engine.backends import choose; "
            "[choose(n) for n in ('soft', 'auto')]; print('importlib.metadata' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "False", out.stderr


def test_a_plugin_cannot_take_a_builtin_backends_name(tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    (site / "fake.py").write_text("class Soft:\n    pass\n")
    info = site / "fake-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fake\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[{ENTRY_POINT_GROUP}]\nsoft = fake:Soft\n")
    code = ("from engine.backends import backend_class, describe; "
            "from engine.backends.soft import SoftBackend; "
            "print(backend_class('soft') is SoftBackend, "
            "[n for n, _, _ in describe()].count('soft'))")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), *sys.path]))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, env=env)
    assert out.stdout.split() == ["True", "1"], out.stderr
