"""The gl backend (moderngl on Mesa llvmpipe through EGL) against the soft backend.

Without a GL context the tests skip on a user's machine but FAIL in CI (CI=true), where
.ci/run installs Mesa's EGL and llvmpipe: a missing context there is a broken setup.
"""

from __future__ import annotations


import numpy as np
import pytest

from engine.ecs import load_scene
from engine.render import metrics
from engine.render.offscreen import render, render_frame
from engine.render.reference import regenerate_scene
from tests.glcheck import gl_or_skip


@pytest.fixture(scope="module", autouse=True)
def gl_available():
    gl_or_skip()


def _teacher_scenes(shared):
    return sorted((shared / "seed-tests" / "scenes").glob("*/*.xml"))


def test_gl_matches_soft_on_every_teacher_scene(shared, tmp_path):
    worst = []
    for xml in _teacher_scenes(shared):
        scene = load_scene(regenerate_scene(xml, tmp_path, shared / "seed-tests" / "models"))
        soft = render(scene, 0.0, backend="soft")
        gl = render(scene, 0.0, backend="gl")
        diff = np.abs(soft.astype(int) - gl).max(axis=2)
        worst.append((xml.stem, metrics.mae(soft, gl), float((diff > 32).mean())))
    for name, mae, over in worst:
        print(f"{name}: gl vs soft MAE {mae:.3f}, {100 * over:.2f} % over 32")
        assert mae <= 1.0, name
        assert over <= 0.005, name


def test_gl_ids_depth_and_colour_agree_with_soft(shared):
    from engine.core.frame import RenderOptions

    scene = load_scene(shared / "seed-tests" / "scenes" / "test_files_phase_4" / "test_4_3.xml")
    surfaces = RenderOptions(axes=False, curves=False)  # lines z-fight with the floor
    soft = render_frame(scene, 0.0, backend="soft", options=surfaces)
    gl = render_frame(scene, 0.0, backend="gl", options=surfaces)
    ids_soft, ids_gl = soft.read_ids(), gl.read_ids()
    assert (ids_soft == ids_gl).mean() > 0.99
    covered = (ids_soft > 0) & (ids_gl > 0)  # surfaces (lines write depth too, drawn apart)
    assert np.abs(soft.read_depth()[covered] - gl.read_depth()[covered]).max() < 1e-4


def test_gl_solid_colour_exact(tmp_path):
    from engine.io import write_3d
    from generator.registry import default_registry

    write_3d(tmp_path / "p.3d", default_registry().get("plane")(length=4, divisions=1))
    (tmp_path / "s.xml").write_text(
        "<world><window width='16' height='16'/><camera><position x='0' y='5' z='0.001'/>"
        "<lookAt x='0' y='0' z='0'/></camera><lights><light type='directional' dirX='0' "
        "dirY='1' dirZ='0'/></lights><group><models><model file='p.3d'><color>"
        "<diffuse R='100' G='0' B='0'/><ambient R='0' G='50' B='0'/><specular R='0' G='0' B='0'/>"
        "<emissive R='0' G='0' B='20'/></color></model></models></group></world>")
    from engine.core.frame import RenderOptions

    image = render(load_scene(tmp_path / "s.xml"), 0.0, backend="gl",
                   options=RenderOptions(axes=False, curves=False))
    assert tuple(image[8, 8]) == (100, 50, 20)


def test_gl_matches_soft_on_the_original_projects_scenes(shared):
    for xml in sorted((shared / "seed-project" / "scenes").glob("*.xml")):
        scene = load_scene(xml)
        soft = render(scene, 1.5, size=(512, 512), backend="soft")
        gl = render(scene, 1.5, size=(512, 512), backend="gl")
        diff = np.abs(soft.astype(int) - gl).max(axis=2)
        mae, over = metrics.mae(soft, gl), float((diff > 32).mean())
        print(f"{xml.stem}: gl vs soft MAE {mae:.3f}, {100 * over:.2f} % over 32")
        assert mae <= 1.0 and over <= 0.005, xml.stem


def test_a_size_over_the_gpus_limit_is_one_line_and_exit_2(tmp_path, capsys):
    from engine.cli import main
    from engine.io import write_3d
    from generator.registry import default_registry

    write_3d(tmp_path / "p.3d", default_registry().get("plane")(length=2, divisions=1))
    (tmp_path / "s.xml").write_text("<world><window width='8' height='8'/><camera><position x='0' y='3' z='3'/><lookAt x='0' "
                                    "y='0' z='0'/></camera><group><models><model file='p.3d'/>"
                                    "</models></group></world>")
    code = main(["render", str(tmp_path / "s.xml"), "-o", str(tmp_path / "o.png"),
                 "--size", "40000x100", "--backend", "gl"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "largest framebuffer side" in err[0], err
    assert not (tmp_path / "o.png").exists()


def test_bounding_spheres_one_instanced_draw_same_pixels_as_soft(tmp_path):
    """Bounding spheres: three red great circles per visible model, drawn by gl as one
    instanced draw of a single unit set, pixel for pixel where the soft backend draws them."""
    from engine.core.frame import RenderOptions
    from engine.io import write_3d
    from generator.registry import default_registry

    write_3d(tmp_path / "b.3d", default_registry().get("sphere")(radius=1, slices=12, stacks=6))
    groups = "".join(f"<group><transform><translate x='{x}' y='0' z='{z}'/></transform><models>"
                     "<model file='b.3d'/></models></group>"
                     for x, z in ((-2.5, 0), (0, -1), (2.5, 0.5)))
    (tmp_path / "s.xml").write_text(
        "<world><window width='160' height='120'/><camera><position x='1' y='3' z='8'/>"
        f"<lookAt x='0' y='0' z='0'/></camera>{groups}</world>")
    options = RenderOptions(bounds=True, axes=False)
    scene = load_scene(tmp_path / "s.xml")
    soft = render(scene, 0.0, options=options, backend="soft")
    gl = render(scene, 0.0, options=options, backend="gl")
    red = (soft[..., 0] == 255) & (soft[..., 1] == 0) & (soft[..., 2] == 0)
    assert red.sum() > 200                                  # three spheres' circles
    diff = np.abs(soft.astype(int) - gl).max(axis=2)
    assert (diff > 32).mean() <= 0.005 and metrics.mae(soft, gl) <= 1.0
    plain = render(scene, 0.0, options=RenderOptions(axes=False), backend="gl")
    assert not ((plain[..., 0] == 255) & (plain[..., 1] == 0) & (plain[..., 2] == 0)).any()


def test_a_released_context_is_not_left_current():
    """glcontext destroys an EGL context without unbinding it; a destroyed context left current
    is what made `engine run`'s GLX window black.  release_context unbinds its own context
    only: one made after it stays current."""
    from engine.backends.gl import context

    first = context.create_context()
    handle = first.extra["egl"]
    if handle is None:
        pytest.skip("this context is not an EGL one")
    assert context._current_egl_context() == handle
    context.release_context(first)
    assert context._current_egl_context() in (None, 0)
    second = context.create_context()
    other = context.create_context()
    context.release_context(second)  # not current: nothing else is touched
    assert context._current_egl_context() == other.extra["egl"]
    context.release_context(other)
    assert context._current_egl_context() in (None, 0)


def test_the_probes_context_is_the_first_backends_and_is_left_unbound(monkeypatch):
    """A headless render probes gl, then makes its backend: one EGL context, not two; the
    probe leaves nothing current (a GLX window opened next gets a clean thread)."""
    import moderngl

    from engine.backends.gl import backend as gl_backend
    from engine.backends.gl import context

    made = []
    original = moderngl.create_standalone_context
    monkeypatch.setattr(moderngl, "create_standalone_context",
                        lambda *a, **k: made.append(1) or original(*a, **k))
    monkeypatch.setattr(gl_backend, "_CONTEXT_ERROR", None)
    monkeypatch.setattr(context, "_probed", None)
    assert gl_backend.GLBackend.availability() == (True, "")
    assert len(made) == 1 and context._current_egl_context() in (None, 0)
    first = gl_backend.GLBackend(16, 8)
    second = gl_backend.GLBackend(16, 8)
    try:
        assert len(made) == 2  # the first backend took the probe's context
        for target in (first, second):
            frame_color = target.read_color()
            assert frame_color.shape == (8, 16, 3)
    finally:
        first.close()
        second.close()


def test_gl_draws_a_scene_with_empty_models_as_soft_does(tmp_path):
    """A valid OBJ with vertices and no faces, and an empty .3d, are models that validate
    accepts: gl skips them (GL refuses empty buffers) and draws the rest as soft does."""
    from generator.cli import main as generator_main

    (tmp_path / "no_faces.3d").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    (tmp_path / "empty.3d").write_text("")
    assert generator_main(["box", "1", "1", str(tmp_path / "box.3d")]) == 0
    (tmp_path / "s.xml").write_text(
        "<world><window width='64' height='48'/><camera><position x='2' y='2' z='3'/>"
        "<lookAt x='0' y='0' z='0'/></camera><lights><light type='point' posX='1' posY='2' "
        "posZ='3'/></lights><group><models><model file='no_faces.3d'/><model file='empty.3d'/>"
        "<model file='box.3d'/></models></group></world>")
    images = {}
    for backend in ("gl", "soft"):
        scene = load_scene(tmp_path / "s.xml")
        images[backend] = render(scene, 0.0, backend=backend)
        scene.close()
    assert images["gl"].max() > 100  # the box is there
    assert metrics.mae(images["gl"], images["soft"]) <= 0.5


@pytest.mark.parametrize("size", [(5, 3), (64, 32), (625, 11)])
def test_gl_textures_hold_the_soft_backends_mip_levels(size):
    """The gl backend uploads engine.core.mipmaps' levels (the soft backend samples the same)
    instead of the driver's glGenerateMipmap, whose filter is the implementation's on odd
    sizes and whose first calls cost llvmpipe a shader compile each."""
    import ctypes

    from engine.backends.gl import GLBackend
    from engine.backends.gl.system import GL_RGBA, GL_TEXTURE_2D, GL_UNSIGNED_BYTE, library
    from engine.core.mipmaps import mip_levels

    GL_PACK_ALIGNMENT = 0x0D05

    rng = np.random.default_rng(size[0])
    image = rng.integers(0, 256, (size[1], size[0], 4), dtype=np.uint8)
    backend = GLBackend(8, 8)
    try:
        backend.upload([], [image])
        tex = backend.textures[0]
        levels = mip_levels(image)
        assert len(levels) > 2
        gl = library()
        with backend.ctx:  # moderngl reads only the levels it made itself
            gl.glBindTexture(GL_TEXTURE_2D, tex.glo)
            gl.glPixelStorei(GL_PACK_ALIGNMENT, 1)
            for k, expected in enumerate(levels):
                h, w = expected.shape[:2]
                got = np.zeros((h, w, 4), np.uint8)
                gl.glGetTexImage(GL_TEXTURE_2D, k, GL_RGBA, GL_UNSIGNED_BYTE,
                                 got.ctypes.data_as(ctypes.c_void_p))
                assert np.array_equal(got[..., :3], expected), k
                assert k == 0 or (got[..., 3] == 255).all(), k  # uploaded as RGB: opaque
            gl.glBindTexture(GL_TEXTURE_2D, 0)
    finally:
        backend.close()


def test_gl_ids_are_the_last_frames_drawn_when_asked(examples):
    """Frames draw no id target; read_ids draws the last frame again with it: its ids are
    those of that frame (not of an earlier one), as soft's are, and its colour is unchanged."""
    from engine.core.frame import RenderOptions

    surfaces = RenderOptions(axes=False, curves=False)
    gl_scene = load_scene(examples / "animation.xml")
    soft_scene = load_scene(examples / "animation.xml")
    gl = render_frame(gl_scene, 0.0, (96, 72), surfaces, "gl")
    first_ids = gl.read_ids()
    for t in (1.3, 2.1):  # moved models: other ids under the same pixels
        gl = render_frame(gl_scene, t, (96, 72), surfaces, "gl")
        colour = gl.read_color()
        ids = gl.read_ids()
        soft = render_frame(soft_scene, t, (96, 72), surfaces, "soft")
        assert (ids == soft.read_ids()).mean() > 0.99, t
        assert np.array_equal(gl.read_color(), colour)  # drawing the ids changed no pixel
    assert (ids != first_ids).mean() > 0.01  # the frames differ where the ids are compared


def _fifo_misses(triangles: np.ndarray, size: int = 32) -> float:
    """Vertex shadings per triangle through a FIFO post-transform cache of ``size`` entries."""
    cache, misses = [], 0
    for v in triangles.ravel().tolist():
        if v not in cache:
            misses += 1
            cache.append(v)
            if len(cache) > size:
                cache.pop(0)
    return misses / len(triangles)


def test_draw_order_is_the_same_surface_and_what_a_vertex_cache_wants():
    """A mesh whose triangles come in random order (as a scanner writes them) is drawn with
    its triangles and vertices in Z-order: every triangle is still there with its corners in
    the same turn (so its facing), every vertex too (an unused one included), and a vertex
    cache shades far fewer vertices per triangle.  A mesh made in strips keeps its order."""
    from engine.core.mesh import MeshData, draw_order
    from generator.registry import default_registry

    sphere = default_registry().get("sphere")(radius=1, slices=48, stacks=24)
    assert draw_order(sphere) is None  # consecutive triangles share corners already
    shuffled = np.random.default_rng(5).permutation(sphere.indices)
    spare = np.array([[9.0, 9.0, 9.0]])  # a vertex no face uses
    mesh = MeshData(np.vstack([sphere.positions, spare]), shuffled,
                    np.vstack([sphere.normals, [[0.0, 0.0, 1.0]]]))
    order, triangles = draw_order(mesh)
    assert sorted(order.tolist()) == list(range(mesh.vertex_count))
    corners = mesh.positions[order][triangles]

    def turned(tri):  # a triangle's corners from its smallest one on, same turn
        k = min(range(3), key=lambda i: tuple(tri[i]))
        return tuple(map(tuple, np.roll(tri, -k, axis=0)))

    assert sorted(map(turned, corners)) == sorted(map(turned, mesh.positions[mesh.indices]))
    before, after = _fifo_misses(mesh.indices), _fifo_misses(triangles)
    assert before > 1.8 and after < 1.1, (before, after)
    single = MeshData(np.eye(3), np.array([[0, 1, 2]]))
    assert draw_order(single) is None


def test_shared_and_per_instance_materials_draw_the_same_colours(tmp_path):
    """Instances of one mesh with one material get it as uniforms, with several as
    per-instance attributes: both give each model its own colour, as the soft backend does."""
    from engine.core.frame import RenderOptions
    from engine.io import write_3d
    from generator.registry import default_registry

    write_3d(tmp_path / "p.3d", default_registry().get("plane")(length=1, divisions=1))

    def scene(colours):
        groups = "".join(f"<group><transform><translate x='{x}' y='0' z='0'/></transform>"
                         f"<models><model file='p.3d'><color><diffuse R='{r}' G='{g}' B='0'/>"
                         "<ambient R='0' G='0' B='0'/></color></model></models></group>"
                         for x, (r, g) in zip((-1, 1), colours))
        path = tmp_path / f"s{len(list(tmp_path.iterdir()))}.xml"
        path.write_text("<world><window width='32' height='16'/><camera><position x='0' y='4' "
                        "z='0.001'/><lookAt x='0' y='0' z='0'/></camera><lights><light "
                        "type='directional' dirX='0' dirY='1' dirZ='0'/></lights>"
                        f"{groups}</world>")
        return load_scene(path)

    flat = RenderOptions(axes=False, curves=False)
    for colours in (((200, 0), (200, 0)), ((200, 0), (0, 150))):
        target = render_frame(scene(colours), 0.0, backend="gl", options=flat)
        image = target.read_color()
        row = image[8]
        left, right = tuple(row[12]), tuple(row[20])  # x = -1 and 1, 3.5 pixels a unit
        assert left == (colours[0][0], colours[0][1], 0) and right == (colours[1][0],
                                                                       colours[1][1], 0)
        shared = {key[4] for key in target._programs if key[0] == "shaded"}
        assert shared == {colours[0] == colours[1]}
        soft = render(scene(colours), 0.0, backend="soft", options=flat)
        assert np.array_equal(image, soft)


def test_programs_fixed_for_light_kinds_and_shine_draw_what_soft_draws(tmp_path):
    """A shaded program is compiled for its lights' kinds and for whether any material of its
    batch shines; with a spot, a point and a directional light and a shiny and a matte batch
    the picture is still soft's (a kind read wrongly or a highlight left out shows)."""
    from engine.core.frame import RenderOptions
    from engine.io import write_3d
    from generator.registry import default_registry

    write_3d(tmp_path / "ball.3d", default_registry().get("sphere")(radius=1, slices=24,
                                                                     stacks=12))
    write_3d(tmp_path / "cube.3d", default_registry().get("box")(length=1.5, divisions=2))
    shiny = ("<specular R='255' G='255' B='255'/><shininess value='40'/>")
    (tmp_path / "s.xml").write_text(
        "<world><window width='96' height='64'/><camera><position x='0' y='1' z='6'/>"
        "<lookAt x='0' y='0' z='0'/></camera><lights>"
        "<light type='spot' posX='-2' posY='3' posZ='3' dirX='0.5' dirY='-0.7' dirZ='-0.6' "
        "cutoff='25'/><light type='point' posX='3' posY='2' posZ='2'/>"
        "<light type='directional' dirX='-1' dirY='0.5' dirZ='0.2'/></lights>"
        "<group><transform><translate x='-1.4' y='0' z='0'/></transform><models>"
        f"<model file='ball.3d'><color><diffuse R='90' G='120' B='200'/>{shiny}</color></model>"
        "</models></group><group><transform><translate x='1.4' y='0' z='0'/></transform>"
        "<models><model file='cube.3d'><color><diffuse R='200' G='120' B='60'/></color>"
        "</model></models></group></world>")
    scene = load_scene(tmp_path / "s.xml")
    flat = RenderOptions(axes=False, curves=False)
    target = render_frame(scene, 0.0, backend="gl", options=flat)
    gl = target.read_color()
    keys = {(key[1], key[6]) for key in target._programs if key[0] == "shaded"}
    assert keys == {((2, 1, 0), True), ((2, 1, 0), False)}
    soft = render(scene, 0.0, backend="soft", options=flat)
    assert metrics.mae(soft, gl) < 0.5
    assert (np.abs(soft.astype(int) - gl).max(axis=2) > 8).mean() < 0.002
    assert gl.max() == 255  # the highlight is there


def test_llvmpipe_draws_in_flushed_pieces_and_the_pixels_stay_the_same(tmp_path):
    """On llvmpipe a frame goes to the driver in pieces of about FLUSH_TRIANGLES triangles
    (gl/submit.py): a big mesh in index ranges, a batch in runs of whole instances.  The
    picture is the one a single draw per batch gives, the camera moving or still."""
    import moderngl

    from engine.backends.gl import submit
    from engine.backends.gl.submit import Submitter
    from engine.bench import _orbit
    from engine.core.frame import RenderOptions
    from engine.ecs.frame import build_frame
    from engine.io import write_3d
    from engine.render.offscreen import backend_for
    from generator.registry import default_registry

    sphere = default_registry().get("sphere")
    write_3d(tmp_path / "big.3d", sphere(radius=1.5, slices=120, stacks=60))  # 14 160 faces
    write_3d(tmp_path / "ball.3d", sphere(radius=0.4, slices=32, stacks=16))  # 960
    balls = "".join(f"<group><transform><translate x='{x}' y='{y}' z='2'/></transform><models>"
                    f"<model file='ball.3d'/></models></group>"
                    for x in (-3, -2, -1, 0, 1, 2, 3) for y in (-2, -1, 0, 1, 2))
    (tmp_path / "s.xml").write_text(
        "<world><window width='160' height='120'/><camera><position x='1' y='2' z='9'/>"
        "<lookAt x='0' y='0' z='0'/></camera><lights><light type='point' posX='3' posY='4' "
        "posZ='6'/></lights><group><models><model file='big.3d'/></models></group>"
        f"{balls}</world>")
    scene = load_scene(tmp_path / "s.xml")
    scene.aspect = 4 / 3
    options = RenderOptions(axes=False, lod=False)
    whole = backend_for(load_scene(tmp_path / "s.xml"), "gl", 160, 120)  # one per scene
    pieces = backend_for(scene, "gl", 160, 120)
    whole._submit = Submitter(None)
    assert pieces._submit.limit == submit.FLUSH_TRIANGLES  # Mesa's llvmpipe in CI
    calls = []
    render = moderngl.VertexArray.render

    def counted(vao, *args, **kwargs):
        calls.append(kwargs)
        return render(vao, *args, **kwargs)

    moderngl.VertexArray.render = counted
    try:
        for step in range(3):
            if step:
                _orbit(scene.camera, 20.0)
            frame = build_frame(scene, 160, 120, options)
            before = len(calls)
            whole.draw(frame)
            one = len(calls) - before
            pieces.draw(frame)
            assert one == 2  # the big mesh, then 35 balls in one instanced draw
            assert len(calls) - before - one == 2 + 5  # 14 160 faces in two, runs of 8 balls
            assert np.array_equal(whole.read_color(), pieces.read_color())
            assert np.array_equal(whole.read_depth(), pieces.read_depth())
            assert np.array_equal(whole.read_ids(), pieces.read_ids())
    finally:
        moderngl.VertexArray.render = render
        whole.close()
        pieces.close()


def test_gl_uploads_a_scanned_mesh_in_the_vertex_caches_order():
    """The gl backend hands the driver the draw order, not the file's: its index buffer for
    a mesh in random triangle order shades under 1.1 vertices a triangle through a FIFO
    cache, and the vertex buffer holds the same corners."""
    from engine.backends.gl.backend import GLBackend
    from engine.core.mesh import MeshData
    from generator.registry import default_registry

    sphere = default_registry().get("sphere")(radius=1, slices=40, stacks=20)
    mesh = MeshData(sphere.positions,
                    np.random.default_rng(2).permutation(sphere.indices), sphere.normals)
    backend = GLBackend(16, 16)
    try:
        backend.upload([mesh], [])
        vbo, ibo, count = backend.meshes[0]
        with backend.ctx:
            triangles = np.frombuffer(ibo.read(), np.uint32).reshape(-1, 3)
            vertices = np.frombuffer(vbo.read(), np.float32).reshape(-1, 8)
    finally:
        backend.close()
    assert count == mesh.triangle_count and _fifo_misses(mesh.indices) > 1.8
    assert _fifo_misses(triangles) < 1.1

    def rows(corners):  # each triangle's corners as one row, the rows in lexical order
        flat = corners.reshape(-1, 9)
        return flat[np.lexsort(flat.T[::-1])]

    uploaded = rows(vertices[triangles][:, :, :3])
    assert np.array_equal(uploaded, rows(mesh.positions[mesh.indices].astype(np.float32)))


def test_present_copies_the_last_frame_texel_for_texel(examples):
    """GLBackend.present (the window's copy onto its screen, a quad read at the pixels'
    centres) gives the frame's own pixels, into a bigger target only where the frame is, and
    the next frame draws the same as ever after it."""
    from engine.core.frame import RenderOptions

    scene = load_scene(examples / "textures.xml")
    target = render_frame(scene, 0.0, (97, 61), RenderOptions(), "gl")
    expected = target.read_color()
    ctx = target.ctx
    with ctx:
        screen = ctx.framebuffer([ctx.texture((120, 80), 4)])
        screen.use()
        screen.clear(0.25, 0.5, 0.75, 1.0)
    target.present(screen)
    with ctx:
        got = np.frombuffer(screen.read(components=3, alignment=1), np.uint8)
    got = got.reshape(80, 120, 3)[::-1]   # top row first, as read_color
    assert np.array_equal(got[80 - 61:, :97], expected)
    assert (got[:80 - 61] == (64, 128, 191)).all() and (got[:, 97:] == (64, 128, 191)).all()
    again = render_frame(scene, 0.0, (97, 61), RenderOptions(), "gl").read_color()
    assert np.array_equal(again, expected)
    with ctx:
        assert ctx.error == "GL_NO_ERROR"
        screen.release()
