"""The compiled soft rasterizer (engine/backends/soft/kernels.py) against its numpy reference:
the same pictures, depth and ids on the teacher's scenes and the examples in every look, on
random meshes with ties and shared edges, and with any number of threads."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("numba")

from engine.backends.soft import SoftBackend  # noqa: E402
from engine.backends.soft.backend import compiled_kernels  # noqa: E402
from engine.core.frame import RenderOptions  # noqa: E402
from engine.ecs import load_scene  # noqa: E402
from engine.render.offscreen import render_frame  # noqa: E402
from tests.test_soft_backend import batch, frame, material  # noqa: E402
from engine.core.frame import Batch, LightData, Lines  # noqa: E402
from engine.core.mesh import MeshData  # noqa: E402

SHARED_SCENES = Path(__file__).resolve().parents[2] / "shared" / "seed-tests" / "scenes"
LOOKS = {
    "phong, trilinear": RenderOptions(),
    "gouraud": RenderOptions(shading="gouraud"),
    "bilinear": RenderOptions(texture_filter="bilinear"),
    "nearest": RenderOptions(texture_filter="nearest"),
}


def both_ways(scene, options, size=(320, 240), t=0.0):
    """(numpy buffers, compiled buffers): each (color, depth, ids)."""
    out = []
    for kernels in (None, compiled_kernels()):
        target = render_frame(scene, t, size, options)
        target.compiled = kernels
        target = render_frame(scene, t, size, options)
        out.append((target.read_color(), target.read_depth(), target.read_ids()))
    assert out[1] is not None
    return out


def assert_same(reference, compiled, what):
    (c0, d0, i0), (c1, d1, i1) = reference, compiled
    mae = np.abs(c0.astype(float) - c1.astype(float)).mean()
    assert mae <= 0.1, f"{what}: MAE {mae:.3f} against the numpy reference"
    assert (i0 == i1).mean() >= 0.999 and (d0 == d1).mean() >= 0.999, what


def test_the_compiled_kernels_are_what_the_backend_runs_unless_told(monkeypatch):
    assert SoftBackend(4, 4).compiled is not None
    monkeypatch.setenv("CGENGINE_SOFT_KERNELS", "numpy")
    assert SoftBackend(4, 4).compiled is None


@pytest.mark.skipif(not SHARED_SCENES.is_dir(), reason="../shared/seed-tests is not there")
@pytest.mark.parametrize("path", sorted(SHARED_SCENES.glob("*/*.xml")) if SHARED_SCENES.is_dir()
                         else [], ids=lambda p: p.stem)
def test_every_teacher_scene_renders_as_the_numpy_reference(path):
    scene = load_scene(path)
    assert_same(*both_ways(scene, RenderOptions(axes=scene.desc.axes)), path.name)


@pytest.mark.parametrize("look", LOOKS)
def test_textured_and_lit_examples_in_every_look(examples, look):
    for name in ("textures.xml", "light_spot.xml", "thirdperson.xml"):
        scene = load_scene(examples / name)
        assert_same(*both_ways(scene, LOOKS[look], t=1.5), f"{name}, {look}")


def random_mesh(rng, n):
    """n triangles across the view, some sharing edges (a fan), some drawn twice at the same
    depth (a tie, which the later one wins), some degenerate."""
    p = rng.uniform(-1.5, 1.5, (n, 3, 3))
    p[:, :, 2] *= 0.5
    if n >= 6:
        centre = rng.uniform(-0.5, 0.5, 3)
        angles = np.sort(rng.uniform(0, 2 * np.pi, n // 3 + 1))
        rim = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], 1) + centre
        fan = n // 3
        p[:fan, 0], p[:fan, 1], p[:fan, 2] = centre, rim[:-1], rim[1:]
        p[fan:fan + 2] = p[fan + 2:fan + 4]          # exact ties
        p[-1, 2] = p[-1, 1]                            # a degenerate one
    positions = p.reshape(-1, 3)
    faces = np.arange(len(positions)).reshape(-1, 3)
    normals = rng.normal(size=positions.shape)
    texcoords = rng.uniform(-2, 3, (len(positions), 2))
    return MeshData(positions, faces, normals=normals, texcoords=texcoords)


@settings(max_examples=50, deadline=None, derandomize=True)
@given(st.integers(1, 60), st.integers(0, 2**32 - 1), st.booleans(), st.booleans(),
       st.booleans())
def test_random_meshes_give_the_reference_buffers_exactly(n, seed, textured, two_sided, filled):
    """Filled, or in wireframe with overlay segments from far behind the camera to far in
    front, huge and tiny, horizontal and vertical ones: every buffer as the numpy path's."""
    rng = np.random.default_rng(seed)
    mesh = random_mesh(rng, n)
    image = rng.integers(0, 256, (8, 16, 4), dtype=np.uint8)
    lights = LightData(np.array([1, 2]), np.array([[1.0, 2, 3], [0, 0, 4]]),
                       np.array([[0, 0, 1.0], [0, 0, -1.0]]), np.array([0.0, 0.9]))
    mat = material(ambient=(0.1, 0.2, 0.1), diffuse=(0.6, 0.5, 0.4), specular=(1, 1, 1),
                   shininess=float(rng.integers(0, 3)) * 16)
    two = Batch(0, 0 if textured else -1, np.stack([np.eye(4), np.eye(4)]),
                np.stack([mat, material(emissive=(0.3, 0, 0))]), np.array([7, 9], np.uint32),
                two_sided=two_sided)
    ends = rng.uniform(-3, 3, (2 * n, 3)) * rng.choice([1.0, 1e-3, 1e6], (2 * n, 1))
    ends[0::4, 0] = ends[1::4, 0]          # vertical and horizontal ones
    ends[2::4, 1] = ends[3::4, 1]
    overlay = Lines(ends, rng.uniform(0, 1.2, (n, 3)))
    buffers = []
    for kernels in (None, compiled_kernels()):
        b = SoftBackend(37, 29)
        b.compiled = kernels
        b.upload([mesh], [image])
        b.draw(frame([two], w=37, h=29, lights=lights, cull=not two_sided, filled=filled,
                     lines=overlay))
        buffers.append((b.read_color(), b.read_depth(), b.read_ids(), b.g_lod.copy()))
    for reference, compiled in zip(*buffers):
        assert np.array_equal(reference, compiled)
    assert n < 6 or (buffers[0][2] > 0).any()  # the case drew something


def test_any_number_of_threads_gives_the_same_frame(examples, monkeypatch):
    scene = load_scene(examples / "thirdperson.xml")
    frames = []
    for threads in ("1", "3"):
        monkeypatch.setenv("CGENGINE_SOFT_THREADS", threads)
        target = render_frame(scene, 2.0, (300, 200))
        frames.append((target.read_color(), target.read_depth(), target.read_ids()))
    for one, three in zip(*frames):
        assert np.array_equal(one, three)
    assert (frames[0][2] > 0).mean() > 0.3  # the frame holds enough for every thread


def test_a_lone_quad_in_the_middle_of_the_screen_is_the_same_both_ways():
    # the simplest frame through every kernel stage, with the exact pixel values known
    from tests.test_soft_backend import quad

    values = []
    for kernels in (None, compiled_kernels()):
        b = SoftBackend(8, 8)
        b.compiled = kernels
        b.upload([quad()], [])
        b.draw(frame([batch(0, material(ambient=(0.2, 0.2, 0.2)))]))
        values.append(b.read_color())
    assert np.array_equal(values[0], values[1])
    assert tuple(values[1][4, 4]) == (51, 51, 51)
