"""The project against panda3d on the same content, with an orbiting camera, on this machine's GL.

    python benchmarks/bench_panda3d.py [--frames 200] [--size 512x512] [--grids 100,1000,4000]
                                       [--panda-python PATH] [--rounds N]

Scenes: the original project's Stanford bunny (``../shared/seed-project/scenes/bunny.xml``,
skipped without ``../shared``) and grids of N spheres (``generator sphere 1 32 16``, 960
triangles each, one directional light).  Each scene is loaded by this project, and what it draws
(every model's mesh, world matrix and colours, the camera, the light) is handed to panda3d as
arrays, so both draw the same triangles from the same camera.  Both turn the camera 0.5 degrees
a frame about its lookAt point and read every frame back to memory (the project's
``engine bench --orbit 0.5``; panda3d an offscreen buffer with ``RTMCopyRam``), per-pixel lit
(``setShaderAuto``), at the same size.  The table gives the median frame time after 10 frames
of warm-up (with ``--rounds N``: the two run N times in turn, and each one's median of those).  The project draws with its default levels of detail; panda3d has none, so it draws
every sphere whole (the table gives both triangle counts).  One node per model, as each model
is one entity here.

panda3d runs in its own environment (it is no dependency of the project): ``--panda-python``,
or a virtual environment made on first use under ``~/.cache/cg-scene-engine/panda3d``
(``pip install panda3d numpy``; panda3d's ``p3headlessgl`` draws through EGL, no display).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
ORBIT_DEG = 0.5
WARM_UP = 10

#: What runs in panda3d's interpreter: argv = arrays.npz frames width height; prints JSON.
PANDA_SIDE = r'''
import json, sys, time
import numpy as np
from panda3d.core import loadPrcFileData
w, h = int(sys.argv[3]), int(sys.argv[4])
loadPrcFileData("", f"""load-display p3headlessgl
window-type offscreen
win-size {w} {h}
audio-library-name null
sync-video false
framebuffer-multisample 0
coordinate-system yup-right
notify-level error
""")
from direct.showbase.ShowBase import ShowBase
from panda3d.core import (AmbientLight, DirectionalLight, Geom, GeomNode, GeomTriangles,
                          GeomVertexData, GeomVertexFormat, GraphicsOutput, LMatrix4f,
                          Material, PerspectiveLens, Texture, Vec3, Vec4)

data = np.load(sys.argv[1])
frames = int(sys.argv[2])
base = ShowBase()
base.disableMouse()
base.setBackgroundColor(0, 0, 0, 1)
geoms = []
for k in range(int(data["meshes"])):
    pos, nrm, idx = data[f"p{k}"], data[f"n{k}"], data[f"i{k}"]
    vdata = GeomVertexData("m", GeomVertexFormat.getV3n3(), Geom.UHStatic)
    vdata.uncleanSetNumRows(len(pos))
    vdata.modifyArray(0).modifyHandle().copyDataFrom(
        np.ascontiguousarray(np.hstack([pos, nrm]).astype(np.float32)))
    prim = GeomTriangles(Geom.UHStatic)
    prim.setIndexType(Geom.NTUint32)
    prim.modifyVertices().modifyHandle().copyDataFrom(
        np.ascontiguousarray(idx.astype(np.uint32).ravel()))
    geom = Geom(vdata)
    geom.addPrimitive(prim)
    geoms.append(geom)
for j, (mesh, model, colours) in enumerate(zip(data["mesh_of"], data["models"],
                                              data["colours"])):
    node = GeomNode(f"model{j}")
    node.addGeom(geoms[int(mesh)])
    path = base.render.attachNewNode(node)
    path.setMat(LMatrix4f(*model.T.ravel().tolist()))  # panda3d's rows are our columns
    material = Material()
    material.setDiffuse(Vec4(*colours[0:3], 1))
    material.setAmbient(Vec4(*colours[3:6], 1))
    path.setMaterial(material)
light = DirectionalLight("sun")
light.setDirection(Vec3(*(-data["light"]).tolist()))
base.render.setLight(base.render.attachNewNode(light))
ambient = AmbientLight("ambient")
ambient.setColor(Vec4(0.2, 0.2, 0.2, 1))
base.render.setLight(base.render.attachNewNode(ambient))
base.render.setShaderAuto()
eye, target, up = data["eye"], data["target"], data["up"]
fov, near, far = (float(x) for x in data["lens"])
lens = PerspectiveLens()
lens.setFov(float(np.degrees(2 * np.arctan(np.tan(np.radians(fov) / 2) * w / h))), fov)
lens.setNearFar(near, far)
base.cam.node().setLens(lens)
texture = Texture()
base.win.addRenderTexture(texture, GraphicsOutput.RTMCopyRam)
base.camera.setPos(*eye.tolist())
base.camera.lookAt(Vec3(*target.tolist()), Vec3(*up.tolist()))
if len(sys.argv) > 5:  # the picture before the camera turns, to look at
    base.graphicsEngine.renderFrame()
    first = np.frombuffer(bytes(texture.getRamImageAs("RGB")), np.uint8).reshape(h, w, 3)
    from PIL import Image
    Image.fromarray(first[::-1]).save(sys.argv[5])
axis = up / np.linalg.norm(up)
a = np.radians(float(data["orbit"]))
times = []
for i in range(frames + int(data["warm"])):
    start = time.perf_counter()
    r = eye - target
    eye = target + r * np.cos(a) + np.cross(axis, r) * np.sin(a) + axis * (axis @ r) * (1 - np.cos(a))
    base.camera.setPos(*eye.tolist())
    base.camera.lookAt(Vec3(*target.tolist()), Vec3(*up.tolist()))
    base.graphicsEngine.renderFrame()
    texture.getRamImage()
    times.append(time.perf_counter() - start)
print(json.dumps({"frame_ms_median": 1000 * float(np.median(times[int(data["warm"]):])),
                  "renderer": base.win.getGsg().getDriverRenderer()}))
'''


def _panda_python(given: str | None) -> str:
    if given:
        return given
    home = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    venv = home / "cg-scene-engine" / "panda3d"
    python = venv / "bin" / "python"
    if not python.exists():
        print(f"making {venv} (pip install panda3d numpy pillow) ...", file=sys.stderr)
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "-q", "panda3d", "numpy",
                        "pillow"], check=True)
    return str(python)


def _grid_scene(folder: Path, count: int) -> Path:
    """``count`` unit spheres on a square grid 3 apart, framed from above at an angle."""
    from generator.cli import main as generator

    sphere = folder / "sphere.3d"
    if not sphere.exists():
        generator(["sphere", "1", "32", "16", str(sphere)])
    side = int(np.ceil(np.sqrt(count)))
    models = []
    for k in range(count):
        x, z = (k % side - (side - 1) / 2) * 3, (k // side - (side - 1) / 2) * 3
        models.append(f"<group><transform><translate x='{x}' y='0' z='{z}'/></transform>"
                      f"<models><model file='sphere.3d'><color><diffuse R='200' G='120' "
                      f"B='60'/></color></model></models></group>")
    reach = side * 1.6 + 4
    path = folder / f"grid_{count}.xml"
    path.write_text(
        f"<world><window width='512' height='512'/><camera><position x='{reach}' "
        f"y='{reach}' z='{reach}'/><lookAt x='0' y='0' z='0'/><up x='0' y='1' z='0'/>"
        f"<projection fov='45' near='0.5' far='{reach * 6}'/></camera><lights><light "
        f"type='directional' dirX='1' dirY='2' dirZ='1.5'/></lights><group>{''.join(models)}"
        f"</group></world>")
    return path


def _export(scene_path: Path, size: tuple[int, int], out: Path) -> int:
    """What the project draws of ``scene_path`` at its start, as arrays for panda3d; returns
    how many triangles that is (the models in view there, each whole)."""
    from engine.core.frame import RenderOptions
    from engine.ecs.frame import build_frame
    from engine.ecs.scene import load_scene

    scene = load_scene(scene_path)
    scene.aspect = size[0] / size[1]
    scene.update(scene.desc.start_time)
    frame = build_frame(scene, *size, RenderOptions(lod=False, axes=False, curves=False))
    arrays, handles = {}, {}
    mesh_of, models, colours = [], [], []
    for batch in frame.batches:
        if batch.mesh not in handles:
            mesh = scene.meshes.meshes[batch.mesh]
            k = handles[batch.mesh] = len(handles)
            arrays[f"p{k}"], arrays[f"n{k}"], arrays[f"i{k}"] = (mesh.positions, mesh.normals,
                                                                  mesh.indices)
        mesh_of += [handles[batch.mesh]] * len(batch.models)
        models.append(batch.models)
        colours.append(batch.materials[:, 0:6])
    cam = scene.camera
    (light,) = [l for l in scene.lights() if l.kind == "directional"]
    total = sum(scene.meshes.meshes[b.mesh].triangle_count * len(b.models) for b in frame.batches)
    np.savez(out, meshes=len(handles), mesh_of=np.array(mesh_of), models=np.concatenate(models),
             colours=np.concatenate(colours), eye=np.asarray(cam.position, float),
             target=np.asarray(cam.look_at, float), up=np.asarray(cam.up, float),
             lens=np.array([cam.fov_deg, cam.near, cam.far]), orbit=ORBIT_DEG, warm=WARM_UP,
             light=np.asarray(light.direction, float), **arrays)
    return total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--size", default="512x512")
    parser.add_argument("--grids", default="100,1000,4000")
    parser.add_argument("--panda-python", default=None)
    parser.add_argument("--rounds", type=int, default=1, metavar="N",
                        help="run the two N times in turn per scene and give each one's median "
                             "(a VM's speed drifts between runs)")
    parser.add_argument("--look", type=Path, default=None, metavar="DIR",
                        help="also write each scene's first frame from both, to compare by eye")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.lower().split("x"))
    python = _panda_python(args.panda_python)
    from engine.bench import bench

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        scenes = []
        bunny = SHARED / "seed-project" / "scenes" / "bunny.xml"
        if bunny.is_file():
            scenes.append(("Stanford bunny", bunny))
        scenes += [(f"{n} spheres", _grid_scene(tmp, int(n))) for n in args.grids.split(",")]
        side = tmp / "panda_side.py"
        side.write_text(PANDA_SIDE)
        for label, path in scenes:
            arrays = tmp / "scene.npz"
            whole = _export(path, size, arrays)
            look = []
            if args.look is not None:
                from engine.ecs.scene import load_scene
                from engine.render.offscreen import render, save_image

                args.look.mkdir(parents=True, exist_ok=True)
                stem = label.replace(" ", "_")
                save_image(render(load_scene(path), 0.0, size, backend="gl"),
                           args.look / f"{stem}.project.png")
                look = [str(args.look / f"{stem}.panda3d.png")]
            mine, theirs, drawn = [], [], []
            for _ in range(max(1, args.rounds)):
                ours = bench(path, "gl", args.frames + WARM_UP, size, orbit_deg=ORBIT_DEG,
                             readback=True)
                done = subprocess.run([python, str(side), str(arrays), str(args.frames),
                                       str(size[0]), str(size[1]), *look], check=True,
                                      capture_output=True, text=True)
                panda = json.loads(done.stdout.strip().splitlines()[-1])
                mine.append(ours["frame_ms_median"])
                drawn.append(ours["triangles"])
                theirs.append(panda["frame_ms_median"])
            rows.append((label, float(np.median(mine)), float(np.median(theirs)), drawn[-1],
                         whole))
            print(f"  {label:16s} project {' '.join(f'{v:.2f}' for v in mine)} ms   panda3d "
                  f"{' '.join(f'{v:.2f}' for v in theirs)} ms", file=sys.stderr)
    print(f"\nmedian frame time, camera turning {ORBIT_DEG} deg a frame, {size[0]}x{size[1]}, "
          f"every frame read back, {panda['renderer']}; median of {max(1, args.rounds)} "
          f"round{'s' * (args.rounds > 1)} in turn\n")
    print("| scene | project (gl) | panda3d | project / panda3d | triangles: the project's last "
          "frame / the models in view at the start whole (panda3d's) |")
    print("|---|---|---|---|---|")
    for label, mine, theirs, drawn, whole in rows:
        print(f"| {label} | {mine:.2f} ms | {theirs:.2f} ms | {mine / theirs:.2f} | {drawn} / "
              f"{whole} |")


if __name__ == "__main__":
    main()
