"""Third-party primitives through the ``cgengine.primitives`` entry-point group."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from engine.core.errors import PluginError, RegistryError
from engine.io import read_obj
from generator import ENTRY_POINT_GROUP, Float, Int, Registry, default_registry, primitive

STAR = textwrap.dedent('''
    """A throw-away plugin: a flat star polygon facing +Y."""
    import numpy as np
    from engine.core.mesh import MeshData
    from generator import Float, Int, primitive
    from generator.surface import flat_texcoords

    @primitive("star", "flat star facing +Y", Float("radius", "tip radius"),
               Int("points", "number of tips", minimum=3),
               estimate=lambda radius, points: (2 * points + 1, 2 * points))
    def star(radius, points):
        a = np.arange(2 * points) * np.pi / points
        r = np.where(np.arange(2 * points) % 2 == 0, radius, radius / 2)
        ring = np.stack([r * np.cos(a), np.zeros_like(a), r * np.sin(a)], 1)
        pos = np.vstack([[0.0, 0.0, 0.0], ring])
        k = np.arange(2 * points)
        tris = np.stack([np.zeros_like(k), (k + 1) % (2 * points) + 1, k + 1], 1)
        uv = flat_texcoords(pos[:, [0, 2]], True, 2 * radius)
        return MeshData(pos, tris, np.tile([0.0, 1.0, 0.0], (len(pos), 1)), uv)

    sphere = star.__class__("sphere", "clashes with the built-in", star.params, star.generate,
                            star.estimate)
''')


def _distribution(site, name, module_source, entry_points):
    """A minimal installed distribution: a module plus NAME-0.1.dist-info with entry points."""
    (site / f"{name}.py").write_text(module_source)
    info = site / f"{name}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    lines = "\n".join(f"{k} = {v}" for k, v in entry_points.items())
    (info / "entry_points.txt").write_text(f"[{ENTRY_POINT_GROUP}]\n{lines}\n")


@pytest.fixture
def site(tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    _distribution(site, "starplug", STAR, {"star": "starplug:star", "sphere2": "starplug:sphere"})
    _distribution(site, "brokenplug", "raise ImportError('no such thing')\n",
                  {"broken": "brokenplug:thing"})
    return site


def _generator(site, *args, cwd):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), *sys.path]))
    return subprocess.run([sys.executable, "-m", "generator.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=60)


def test_an_installed_plugin_is_listed_and_generates(site, tmp_path):
    listing = _generator(site, "list", cwd=tmp_path)
    assert listing.returncode == 0, listing.stderr
    assert "\nstar\n    generator star RADIUS POINTS OUTPUT" in listing.stdout
    assert "[plugin starplug:star]" in listing.stdout
    # Broken and clashing plugins are skipped with one warning each; the rest still works.
    assert "skipped primitive plugin 'broken'" in listing.stderr
    assert "duplicate primitive 'sphere' from plugin starplug:sphere" in listing.stderr

    made = _generator(site, "star", "2", "5", "star.3d", cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    mesh = read_obj(tmp_path / "star.3d")
    assert mesh.triangle_count == 10 and np.allclose(mesh.normals, [0, 1, 0])
    assert (tmp_path / "star.3d").read_text().startswith("# star 2 5\n")

    bad = _generator(site, "star", "2", "2", "x.3d", cwd=tmp_path)
    assert bad.returncode == 2 and "points must be >= 3" in bad.stderr


def test_in_repo_plugin_is_registered_only_through_entry_points():
    from generator.primitives import BUILTINS

    assert "ring" not in {p.name for p in BUILTINS}
    ring = default_registry().get("ring")
    assert ring.source == "plugin plugins.ring:ring"


def test_installed_console_script_runs(tmp_path):
    exe = shutil.which("generator")
    if exe is None:
        pytest.skip("the generator console script is not installed on PATH")
    result = subprocess.run([exe, "ring", "1", "2", "8", str(tmp_path / "r.3d")],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert read_obj(tmp_path / "r.3d").triangle_count == 32


def test_registry_refuses_duplicates_and_non_primitives():
    @primitive("thing", "x", Float("size", "s"), Int("n", "n"), estimate=lambda size, n: (0, 0))
    def thing(size, n):
        raise AssertionError

    registry = Registry()
    registry.register(thing)
    with pytest.raises(PluginError, match="duplicate primitive 'thing'"):
        registry.register(thing)
    with pytest.raises(PluginError, match="is not a generator.registry.Primitive"):
        registry.register(lambda: None)
    with pytest.raises(RegistryError, match="unknown primitive 'thin'; did you mean 'thing'"):
        registry.get("thin")


def test_a_built_in_is_imported_when_asked_for_and_listings_keep_their_order():
    """``generator plane`` imports the plane's module alone, and writes without tempfile
    (issue 16: start-up; pathlib is not checked: an editable install's finder imports it); a listing
    after that still shows the assignment's order, and a plugin cannot take a built-in's name
    before its module was imported."""
    code = textwrap.dedent("""
        import sys
        from generator import default_registry
        registry = default_registry()
        registry.get("sphere")
        loaded = sorted(m.split(".")[-1] for m in sys.modules
                        if m.startswith("generator.primitives."))
        print(",".join(loaded))
        print("tempfile" in sys.modules, "difflib" in sys.modules)
        from generator.cli import main
        main(["plane", "1", "1", "p.3d"])
        print("tempfile" in sys.modules, "difflib" in sys.modules)
        print(",".join(p.name for p in registry))
    """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, cwd=os.environ.get("TMPDIR", "/tmp"))
    assert done.returncode == 0, done.stderr
    loaded, before, after, listed = done.stdout.splitlines()[:2] + done.stdout.splitlines()[3:]
    assert loaded == "sphere" and before == "False False" and after == "False False"
    assert listed.split(",")[:10] == ["plane", "box", "sphere", "cone", "cylinder", "torus",
                                     "patch", "mobiusStrip", "kleinBottle", "gear"]

    @primitive("box", "x", Float("size", "s"), estimate=lambda size: (0, 0))
    def fake_box(size):
        raise AssertionError

    with pytest.raises(PluginError, match="duplicate primitive 'box'"):
        default_registry().register(fake_box)
    from generator.primitives import sphere

    assert sphere.name == "sphere"  # the Primitive, not its module
