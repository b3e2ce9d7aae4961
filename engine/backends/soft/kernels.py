"""The soft rasterizer's hot stages compiled with numba: fill, shade and lines (cached on disk).

The numpy pipeline (``raster.rasterize`` + ``SoftBackend._depth_test`` for fill,
``shading.shade`` + ``texture.sample`` for shade, ``clip.clip_segments`` +
``raster.rasterize_lines`` for lines) stays the reference; these kernels compute the same
numbers in the same order, one fragment or pixel at a time (tests/test_soft_kernels.py
renders every teacher scene both ways and draws random meshes and segments).  numpy alone
spends its time building per-fragment temporaries -- candidates, edge values, winners -- and
gathering them back; a loop that keeps one fragment in registers needs none of them (issue 16,
part 4: test_4_6 at 512x512 from ~135 ms to the figures in benchmarks/bench_render.py).

* ``fill`` walks each triangle's rows exactly as ``raster.rasterize`` does (the canonical edge
  functions, their closed-form row spans with a pixel of margin, the top-left rule) and depth
  tests each covered sample as it goes (reversed Z, GEQUAL, float32 depth: of equal depths
  the later fragment wins, as ``_depth_test``), writing the winner's varyings, mip level,
  material row, texture and entity id into the visibility buffer.
* ``shade`` lights every covered pixel once (SEED_FEATURES 4.6, as ``shading.light_terms``)
  and samples its texture as ``texture.sample`` does: the same float32 footprint arithmetic on
  the same padded atlas, the trilinear blend folded into the bilinear weights.
* ``lines`` clips each segment to the view volume as ``clip.clip_segments`` does, takes it to
  the screen and steps it as ``raster.rasterize_lines`` does, with the same depth test (the
  solar system's 514 000 path segments: 235 ms of a 445 ms numpy frame).

Results: the buffers are the numpy path's bit for bit on every teacher scene and example.

Threads: fragments must meet the depth buffer in draw order for ties to resolve as GL's, so
``fill`` is split by bands of rows, not by triangles, and ``shade`` by pixels; the backend
runs the parts in its own Python threads (the kernels release the GIL).  numba's parallel
loops are not used: its default thread pool aborts the process when two Python threads call
into it at once.  ``lines`` runs on one thread.  Kernels return nothing (see
engine/io/obj_kernels.py for why): every output is an array the caller allocated.
"""

import math

import numpy as np
from numba import njit

from engine.core.tolerances import EPS_NORMAL2

#: Texture modes of ``shade`` (RenderOptions.texture_filter).
TRILINEAR, BILINEAR, NEAREST = 0, 1, 2
_EDGES = ((1, 2), (2, 0), (0, 1))  # edge i: opposite corner i
#: Rows per band of ``fill``: bands alternate between threads, which balances any scene.
BAND_ROWS = 8


@njit(cache=True, nogil=True, error_model="numpy")
def fill(xy, z, inv_w, attrs, inst, grads, tex_w, tex_h, width, height,
         depth, g_attr, g_lod, g_material, g_texture, ids, covered,
         material_base, texture, batch_ids, band, bands):
    """Rasterize triangles (T, 3, 2) screen xy (front-facing order), z and 1/w (T, 3) and
    varyings (T, 3, 8) into the visibility buffer.  ``grads`` (T, 6) are the texcoords' screen
    gradients (backend._uv_gradients) when a mip level is needed, else an empty (0, 6).

    Only rows y with (y // BAND_ROWS) % bands == band: threads given different bands touch
    different pixels, each in draw order, so any number of them gives the same buffers."""
    with_lod = grads.shape[0] > 0
    e = np.empty((3, 5))  # ux, uy, dx, dy, sign per canonical edge (raster.edge_canonical)
    tl = np.empty(3, np.bool_)
    ef = np.empty(3)
    for t in range(xy.shape[0]):
        ax, ay = xy[t, 0, 0], xy[t, 0, 1]
        area2 = ((xy[t, 1, 0] - ax) * (xy[t, 2, 1] - ay)
                 - (xy[t, 2, 0] - ax) * (xy[t, 1, 1] - ay))
        if not (area2 < 0.0 and math.isfinite(area2)):
            continue
        area = -area2
        xmin = min(xy[t, 0, 0], xy[t, 1, 0], xy[t, 2, 0])
        xmax = max(xy[t, 0, 0], xy[t, 1, 0], xy[t, 2, 0])
        ymin = min(xy[t, 0, 1], xy[t, 1, 1], xy[t, 2, 1])
        ymax = max(xy[t, 0, 1], xy[t, 1, 1], xy[t, 2, 1])
        # np.ceil / np.floor stay floats: a huge coordinate is clamped before it is an int
        left = int(min(max(np.ceil(xmin - 0.5), 0.0), float(width)))
        top = int(min(max(np.ceil(ymin - 0.5), 0.0), float(height)))
        right = int(min(max(np.floor(xmax - 0.5), -1.0), float(width - 1)))
        bottom = int(min(max(np.floor(ymax - 0.5), -1.0), float(height - 1)))
        if right < left:
            continue
        for i in range(3):
            j, k = _EDGES[i]
            pax, pay, pbx, pby = xy[t, j, 0], xy[t, j, 1], xy[t, k, 0], xy[t, k, 1]
            a_first = pay < pby or (pay == pby and pax <= pbx)
            if a_first:
                e[i, 0], e[i, 1], e[i, 2], e[i, 3], e[i, 4] = pax, pay, pbx - pax, pby - pay, -1.0
            else:
                e[i, 0], e[i, 1], e[i, 2], e[i, 3], e[i, 4] = pbx, pby, pax - pbx, pay - pby, 1.0
            rdx, rdy = -e[i, 4] * e[i, 2], -e[i, 4] * e[i, 3]
            tl[i] = rdy > 0 or (rdy == 0 and rdx < 0)
        for y in range(top, bottom + 1):
            if (y // BAND_ROWS) % bands != band:
                continue
            yc = y + 0.5
            lower, upper, empty = -np.inf, np.inf, False
            for i in range(3):  # raster._row_spans
                ty = yc - e[i, 1]
                slope = -e[i, 4] * e[i, 3]
                if slope > 0:
                    lower = max(lower, e[i, 0] + e[i, 2] * ty / e[i, 3])
                elif slope < 0:
                    upper = min(upper, e[i, 0] + e[i, 2] * ty / e[i, 3])
                elif e[i, 4] * e[i, 2] * ty < 0:
                    empty = True
            if empty:
                continue
            if math.isnan(lower):
                continue
            if math.isnan(upper):
                continue
            x0f = max(np.ceil(max(lower, -1e18) - 0.5) - 1, float(left))
            x1f = min(np.floor(min(upper, 1e18) - 0.5) + 1, float(right))
            if x1f < x0f:
                continue
            for x in range(int(x0f), int(x1f) + 1):
                xc = x + 0.5
                inside = True
                for i in range(3):
                    ef[i] = (e[i, 4] * e[i, 2] * (yc - e[i, 1])
                             - e[i, 4] * e[i, 3] * (xc - e[i, 0]))
                    if not (ef[i] > 0 or (ef[i] == 0 and tl[i])):
                        inside = False
                        break
                if not inside:
                    continue
                l0, l1, l2 = ef[0] / area, ef[1] / area, ef[2] / area
                d = l0 * z[t, 0] + l1 * z[t, 1] + l2 * z[t, 2]
                if not (d >= 0.0 and d <= 1.0):  # beyond the far plane: dropped
                    continue
                d32 = np.float32(d)
                p = y * width + x
                if not d32 >= depth[p]:
                    continue
                depth[p] = d32
                w0, w1, w2 = l0 * inv_w[t, 0], l1 * inv_w[t, 1], l2 * inv_w[t, 2]
                q = w0 + w1 + w2
                b0, b1, b2 = w0 / q, w1 / q, w2 / q
                for c in range(8):
                    g_attr[p, c] = b0 * attrs[t, 0, c] + b1 * attrs[t, 1, c] + b2 * attrs[t, 2, c]
                if with_lod:
                    u = b0 * attrs[t, 0, 6] + b1 * attrs[t, 1, 6] + b2 * attrs[t, 2, 6]
                    v = b0 * attrs[t, 0, 7] + b1 * attrs[t, 1, 7] + b2 * attrs[t, 2, 7]
                    g_lod[p] = _lod((grads[t, 0] - u * grads[t, 2]) / q,
                                    (grads[t, 1] - v * grads[t, 2]) / q,
                                    (grads[t, 3] - u * grads[t, 5]) / q,
                                    (grads[t, 4] - v * grads[t, 5]) / q, tex_w, tex_h)
                g_material[p] = material_base + inst[t]
                g_texture[p] = texture
                ids[p] = batch_ids[inst[t]]
                covered[p] = True


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _lod(dudx, dvdx, dudy, dvdy, width, height):
    """texture.lod_from_derivatives for one fragment (float32)."""
    rx, ry = math.hypot(dudx * width, dvdx * height), math.hypot(dudy * width, dvdy * height)
    if math.isnan(rx) or math.isnan(ry):
        return np.float32(0.0)
    lam = math.log2(max(rx, ry, 2.0 ** -1000))
    return np.float32(min(max(lam, -1000.0), 1000.0))


@njit(cache=True, nogil=True, error_model="numpy")
def shade(pixels, g_attr, g_material, g_texture, g_lod, materials, gouraud,
          light_kind, light_pos, light_dir, light_cos, mode, atlas, level_table, tex_levels,
          color):
    """Shade the covered ``pixels`` into ``color`` (n, 3) uint8.

    ``level_table`` (L, 4): atlas offset, width, height, pitch of every level of every texture;
    ``tex_levels`` (textures, 2): a texture's first row in it and its level count."""
    rgb = np.empty(3)
    tex = np.empty(3, np.float32)
    for p in pixels:
        handle = g_texture[p]
        if handle >= 0:
            first, count = tex_levels[handle, 0], tex_levels[handle, 1]
            u, v = _finite(g_attr[p, 6]), _finite(g_attr[p, 7])
            if mode == NEAREST:
                _nearest(atlas, level_table, first, u, v, tex)
            else:
                lam = np.float32(0.0)
                if mode == TRILINEAR:
                    lam = np.float32(min(max(_finite(g_lod[p]), 0.0), float(count - 1)))
                _trilinear(atlas, level_table, first, count, u, v, lam, tex)
        else:
            tex[0] = tex[1] = tex[2] = 1.0
        if gouraud:
            for c in range(3):
                rgb[c] = np.float64(g_attr[p, c]) * tex[c] + g_attr[p, 3 + c]
        else:
            _light(g_attr[p], materials[g_material[p]], light_kind, light_pos, light_dir,
                   light_cos, tex, rgb)
        for c in range(3):
            value = rgb[c]
            if math.isnan(value):
                value = 0.0
            color[p, c] = np.uint8(np.rint(min(max(value, 0.0), 1.0) * 255.0))


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _finite(x):
    return np.float64(x) if math.isfinite(x) else 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def _unit(x, y, z):
    """normals.normalize of one vector, with a zero fallback."""
    length2 = x * x + y * y + z * z
    if not (math.isfinite(length2) and length2 > EPS_NORMAL2):
        return 0.0, 0.0, 0.0
    s = math.sqrt(length2)
    return x / s, y / s, z / s


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _light(attr, m, light_kind, light_pos, light_dir, light_cos, tex, rgb):
    """rgb = tex (Ka + Ke + Kd sum max(N.L, 0)) + Ks sum max(V.R, 0)^shininess, with the
    camera at the origin (shading.light_terms).  Written without ``continue`` and with one
    test deciding whether a light counts: numba's code for the loop with two ``continue``s and
    the normals behind an ``if`` took 2-3 times as long (test_4_6's shade: 26 -> 9 ms on one
    thread), for the same numbers."""
    px, py, pz = np.float64(attr[0]), np.float64(attr[1]), np.float64(attr[2])
    lambert = 0.0
    sr = sg = sb = 0.0
    if light_kind.shape[0] == 0:  # no lights: no lighting work
        rgb[0] = (m[3] + m[9] + m[0] * lambert) * tex[0] + sr
        rgb[1] = (m[4] + m[10] + m[1] * lambert) * tex[1] + sg
        rgb[2] = (m[5] + m[11] + m[2] * lambert) * tex[2] + sb
        return
    nx, ny, nz = _unit(np.float64(attr[3]), np.float64(attr[4]), np.float64(attr[5]))
    vx, vy, vz = _unit(-px, -py, -pz)
    for k in range(light_kind.shape[0]):
        if light_kind[k] == 0:
            lx, ly, lz = light_dir[k, 0], light_dir[k, 1], light_dir[k, 2]
        else:
            lx, ly, lz = _unit(light_pos[k, 0] - px, light_pos[k, 1] - py,
                               light_pos[k, 2] - pz)
        ndl = nx * lx + ny * ly + nz * lz
        counts = ndl > 0  # NaN counts not
        if counts and light_kind[k] == 2:  # a spot: inside its cone
            counts = -(lx * light_dir[k, 0] + ly * light_dir[k, 1]
                       + lz * light_dir[k, 2]) > light_cos[k]
        if counts:
            lambert += ndl
            if m[12] > 0:
                rx, ry, rz = 2 * ndl * nx - lx, 2 * ndl * ny - ly, 2 * ndl * nz - lz
                power = max(vx * rx + vy * ry + vz * rz, 0.0) ** m[12]
                sr += m[6] * power
                sg += m[7] * power
                sb += m[8] * power
    rgb[0] = (m[3] + m[9] + m[0] * lambert) * tex[0] + sr
    rgb[1] = (m[4] + m[10] + m[1] * lambert) * tex[1] + sg
    rgb[2] = (m[5] + m[11] + m[2] * lambert) * tex[2] + sb


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _wrap(u):
    """GL_REPEAT: frac(u) as float32 (texture._wrap_coord)."""
    return np.float32(u - np.floor(u))


@njit(cache=True, nogil=True, error_model="numpy")
def _bilinear(atlas, level_table, level, fu, fv, scale, out, accumulate):
    """texture._bilinear at one sample: the four texels of the padded level around (fu, fv),
    weighted in float32 with ``scale`` folded into the row weights, into (or onto) ``out``."""
    off, pitch = level_table[level, 0], level_table[level, 3]
    x = fu * np.float32(level_table[level, 1]) + np.float32(0.5)
    y = fv * np.float32(level_table[level, 2]) + np.float32(0.5)
    xf, yf = np.float32(np.floor(x)), np.float32(np.floor(y))
    a, b = np.float32(x - xf), np.float32(y - yf)
    a1, b1 = np.float32(1.0) - a, np.float32(1.0) - b
    b, b1 = b * scale, b1 * scale
    k = np.float32(1.0 / 255.0)
    base = int(yf) * pitch + int(xf) + off
    w0, w1, w2, w3 = a1 * b1 * k, a * b1 * k, a1 * b * k, a * b * k
    for c in range(3):
        s = np.float32(atlas[base, c]) * w0
        if accumulate:
            s = out[c] + s
        s = s + np.float32(atlas[base + 1, c]) * w1
        s = s + np.float32(atlas[base + pitch, c]) * w2
        out[c] = s + np.float32(atlas[base + pitch + 1, c]) * w3


@njit(cache=True, nogil=True, error_model="numpy")
def _trilinear(atlas, level_table, first, count, u, v, lam, out):
    """texture.sample at one sample: level 0 when lam <= 0, else floor(lam) and the next level
    blended by frac(lam) (lam already clamped to [0, last level])."""
    fu, fv = _wrap(u), _wrap(v)
    if count == 1 or not lam > 0:
        _bilinear(atlas, level_table, first, fu, fv, np.float32(1.0), out, False)
        return
    d1 = int(lam)
    f = lam - np.float32(d1)
    d2 = min(d1 + 1, count - 1)
    _bilinear(atlas, level_table, first + d1, fu, fv, np.float32(1.0) - f, out, False)
    _bilinear(atlas, level_table, first + d2, fu, fv, f, out, True)


@njit(cache=True, nogil=True, error_model="numpy")
def _nearest(atlas, level_table, first, u, v, out):
    """texture.sample_nearest at one sample: GL_NEAREST on level 0."""
    off, w, h, pitch = (level_table[first, 0], level_table[first, 1], level_table[first, 2],
                        level_table[first, 3])
    fu, fv = np.float64(_wrap(u)), np.float64(_wrap(v))
    col = min(int(fu * w), w - 1) + 1
    row = min(int(fv * h), h - 1) + 1
    base = row * pitch + col + off
    for c in range(3):
        out[c] = np.float32(atlas[base, c]) * np.float32(1 / 255)


@njit(cache=True, nogil=True, error_model="numpy")
def lines(p0, p1, rgb, seg_ids, with_ids, width, height, depth, color, ids):
    """Draw clip-space segments p0 -> p1 (K, 4) with colours rgb (K, 3) uint8 (and entity ids)
    and the depth test: each clipped to the view volume (clip.clip_segments), taken to the
    screen (backend._viewport) and stepped as raster.rasterize_lines does, one segment after
    another (of equal depths the later wins, as SoftBackend._depth_test)."""
    for s in range(p0.shape[0]):
        t0, t1 = 0.0, 1.0
        for axis in range(3):  # Liang-Barsky; inside: w +- x, w +- y, z and w - z >= 0
            for sign in (1.0, -1.0):
                with_w = axis < 2 or sign < 0
                f0 = (p0[s, 3] if with_w else 0.0) + sign * p0[s, axis]
                df = ((p1[s, 3] - p0[s, 3]) if with_w else 0.0) + sign * (p1[s, axis]
                                                                          - p0[s, axis])
                if df > 0:
                    t0 = max(t0, -f0 / df)
                elif df < 0:
                    t1 = min(t1, -f0 / df)
                elif f0 < 0:
                    t1 = -1.0  # parallel and outside
        if not t0 <= t1:
            continue
        ax, ay, za = _to_screen(p0, p1, s, t0, width, height)
        bx, by, zb = _to_screen(p0, p1, s, t1, width, height)
        _segment(ax, ay, za, bx, by, zb, rgb[s], seg_ids[s] if with_ids else 0, with_ids,
                 width, height, depth, color, ids)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _to_screen(p0, p1, s, t, width, height):
    """The point p0 + t (p1 - p0) of segment s on the screen: x, y (y down) and z / w."""
    q = np.empty(4)
    for c in range(4):
        q[c] = p0[s, c] + t * (p1[s, c] - p0[s, c])
    inv_w = 1.0 / max(q[3], 1e-300)
    return ((q[0] * inv_w + 1) * 0.5 * width, (1 - q[1] * inv_w) * 0.5 * height, q[2] * inv_w)


@njit(cache=True, nogil=True, error_model="numpy")
def _segment(ax, ay, za, bx, by, zb, rgb, entity, with_id, width, height, depth, color, ids):
    """One screen segment's pixels (raster.rasterize_lines), depth tested and written."""
    dx, dy = bx - ax, by - ay
    x_major = abs(dx) >= abs(dy)
    if x_major:
        am, bm, an, span, dn, limit = ax, bx, ay, dx, dy, width
    else:
        am, bm, an, span, dn, limit = ay, by, ax, dy, dx, height
    first = np.ceil(min(am, bm) - 0.5)          # centres k + 0.5 in [start, end)
    last = np.ceil(max(am, bm) - 0.5) - 1
    first, last = max(first, 0.0), min(last, float(limit - 1))  # the rest is off screen
    if not last >= first:
        return
    divisor = span if span != 0 else 1.0
    for k in range(int(first), int(last) + 1):
        t = min(max((k + 0.5 - am) / divisor, 0.0), 1.0)
        minor = an + t * dn
        if x_major:
            px, py = k, int(np.floor(minor))
        else:
            px, py = int(np.ceil(minor)) - 1, k
        d = za + (zb - za) * t
        if not (0 <= px < width and 0 <= py < height and d >= 0.0 and d <= 1.0):
            continue
        d32 = np.float32(d)
        p = py * width + px
        if not d32 >= depth[p]:
            continue
        depth[p] = d32
        color[p, 0], color[p, 1], color[p, 2] = rgb[0], rgb[1], rgb[2]
        if with_id:
            ids[p] = entity
