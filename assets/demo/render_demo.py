#!/usr/bin/env python3
"""Render the caustics demo scene: a glazed vase on a wooden table.

Pure Python 3 + numpy, deterministic, no network. Writes next to this file:

  scene.png              opaque (glazed ceramic) vase, 8-bit sRGB, 1280x960
  scene-transparent.png  the same scene with the vase as thin clear glass (no caustic)
  mask.png               8-bit grey, anti-aliased coverage of the vase (0 elsewhere)
  quad.json              four image corners (TL, TR, BR, BL) of a table rectangle in the
                         shadow direction, where the caustic map should be projected

Run:  python3 assets/demo/render_demo.py      (about a minute or two on 2 cores)

Scene units are metres. y is up, the camera looks roughly along -z, the vase's axis is the
y axis, the table is the plane y = 0 and the back wall the plane z = ZW.
"""
import json
import os
import struct
import sys
import time
import zlib

import numpy as np

OUT_DIR = os.path.dirname(os.path.abspath(__file__))
_PREVIEW = float(os.environ.get('DEMO_PREVIEW_SCALE', '1'))   # for quick looks only
W, H = int(1280 * _PREVIEW), int(960 * _PREVIEW)
SS = int(os.environ.get('DEMO_SS', '3'))                     # SS x SS supersamples per pixel
TILE_ROWS = 48

# ----------------------------------------------------------------------------- scene

# vase profile: (height, radius) control points of the outer surface of revolution
PROFILE = np.array([
    [0.000, 0.050],
    [0.006, 0.056],
    [0.016, 0.058],
    [0.040, 0.070],
    [0.085, 0.101],
    [0.130, 0.117],
    [0.170, 0.113],
    [0.210, 0.089],
    [0.246, 0.056],
    [0.270, 0.039],
    [0.291, 0.035],
    [0.311, 0.039],
    [0.328, 0.050],
    [0.340, 0.057],
])
VH = 0.340                  # vase height
WALL_T = 0.0065             # wall thickness
Y_FLOOR = 0.028             # inside floor height
CX, CZ = 0.0, 0.0           # vase axis position on the table

ZW = -0.78                  # back wall plane z

CAM_POS = np.array([0.02, 0.50, 1.30])
CAM_TARGET = np.array([0.10, 0.12, -0.06])
VFOV = np.radians(29.0)

# key light: large soft box up-left-front (direction towards the light), angular radius
L_DIR = np.array([-0.64, 0.60, 0.48])
L_DIR = L_DIR / np.linalg.norm(L_DIR)
L_THETA = 0.065
E_KEY = 1.95                # irradiance normal to L
L_SPOT_C = np.array([-0.25, 0.25, -0.05])   # centre of the key's light pool
L_SPOT_S = 0.95

# fill: a weak soft reflector near the camera (unshadowed)
F_DIR = CAM_POS + np.array([0.35, 0.25, 0.0]) - np.array([CX, 0.15, CZ])
F_DIR = F_DIR / np.linalg.norm(F_DIR)
E_FILL = 0.42

SKY = np.array([0.36, 0.38, 0.42])       # ambient from the room above (cosine-weighted irradiance)
ROOM = np.array([0.11, 0.105, 0.10])     # radiance of the room behind the camera (reflections)

WALL_RAD = np.array([0.40, 0.39, 0.36])  # blurred environment radiances for the glaze
TABLE_RAD = np.array([0.30, 0.20, 0.11])
GLAZE = np.array([0.30, 0.375, 0.365])     # pale celadon glaze albedo (linear)
GLAZE_F0 = 0.045
GLAZE_ALPHA = 0.11                       # GGX roughness^2

EXPOSURE = 0.88

# ----------------------------------------------------------------------------- helpers


def normalize(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def dot(a, b):
    return np.einsum('...i,...i->...', a, b)


def smoothstep(e0, e1, x):
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def natural_spline(xk, yk, x):
    n = len(xk)
    h = np.diff(xk)
    A = np.zeros((n, n))
    b = np.zeros(n)
    A[0, 0] = A[-1, -1] = 1.0
    for i in range(1, n - 1):
        A[i, i - 1] = h[i - 1]
        A[i, i] = 2.0 * (h[i - 1] + h[i])
        A[i, i + 1] = h[i]
        b[i] = 3.0 * ((yk[i + 1] - yk[i]) / h[i] - (yk[i] - yk[i - 1]) / h[i - 1])
    c = np.linalg.solve(A, b)
    bb = (yk[1:] - yk[:-1]) / h - h * (2 * c[:-1] + c[1:]) / 3.0
    d = (c[1:] - c[:-1]) / (3.0 * h)
    i = np.clip(np.searchsorted(xk, x) - 1, 0, n - 2)
    dx = x - xk[i]
    return yk[i] + bb[i] * dx + c[i] * dx ** 2 + d[i] * dx ** 3


YT = np.linspace(0.0, VH, 6001)
RO = natural_spline(PROFILE[:, 0], PROFILE[:, 1], YT)
RI = RO - WALL_T
DRO = np.gradient(RO, YT)
RB = RO.max() + 2e-3        # bounding cylinder radius


def hash2(ix, iy, seed):
    h = (ix.astype(np.int64) * 374761393 + iy.astype(np.int64) * 668265263
         + seed * 1442695041) & 0xFFFFFFFF
    h = ((h ^ (h >> 13)) * 1274126177) & 0xFFFFFFFF
    h = h ^ (h >> 16)
    return h.astype(np.float64) / 4294967296.0


def hash1(i, seed):
    return hash2(i, np.zeros_like(i), seed)


def vnoise(x, y, seed):
    fx0 = np.floor(x)
    fy0 = np.floor(y)
    ix = fx0.astype(np.int64)
    iy = fy0.astype(np.int64)
    fx = x - fx0
    fy = y - fy0
    ux = fx * fx * (3.0 - 2.0 * fx)
    uy = fy * fy * (3.0 - 2.0 * fy)
    a = hash2(ix, iy, seed)
    b = hash2(ix + 1, iy, seed)
    c = hash2(ix, iy + 1, seed)
    d = hash2(ix + 1, iy + 1, seed)
    return (a + (b - a) * ux + (c - a) * uy + (a - b - c + d) * ux * uy) * 2.0 - 1.0


def fbm(x, y, octaves, seed):
    s = np.zeros_like(x)
    amp, f, norm = 1.0, 1.0, 0.0
    for o in range(octaves):
        s += amp * vnoise(x * f, y * f, seed + 17 * o)
        norm += amp
        amp *= 0.5
        f *= 2.03
    return s / norm


# ----------------------------------------------------------------------------- vase geometry


def field(px, py, pz):
    """<= 0 inside the ceramic/glass material (outer solid minus the open cavity)."""
    rho = np.sqrt((px - CX) ** 2 + (pz - CZ) ** 2)
    ro = np.interp(py, YT, RO)
    fo = np.maximum(np.maximum(rho - ro, -py), py - VH)
    ri = np.interp(py, YT, RI)
    fi = np.maximum(rho - ri, Y_FLOOR - py)
    return np.maximum(fo, -fi)


def field_parts(p):
    px, py, pz = p[:, 0], p[:, 1], p[:, 2]
    rho = np.sqrt((px - CX) ** 2 + (pz - CZ) ** 2)
    ro = np.interp(py, YT, RO)
    fo = np.maximum(np.maximum(rho - ro, -py), py - VH)
    ri = np.interp(py, YT, RI)
    fi = np.maximum(rho - ri, Y_FLOOR - py)
    return fo, -fi


def sdf_outer(px, py, pz):
    """Approximate signed distance to the outer solid (used for soft shadows)."""
    rho = np.sqrt((px - CX) ** 2 + (pz - CZ) ** 2)
    ro = np.interp(py, YT, RO)
    sl = np.interp(py, YT, DRO)
    d_side = (rho - ro) / np.sqrt(1.0 + sl * sl)
    d_in = np.maximum(d_side, py - VH)
    d_top = np.hypot(np.maximum(rho - RO[-1], 0.0), py - VH)
    return np.where(py > VH, d_top, d_in)


def cyl_interval(o, d, radius, ytop):
    """Parametric interval of each ray inside the cylinder rho<radius, 0<=y<=ytop."""
    ox = o[:, 0] - CX
    oz = o[:, 2] - CZ
    a = d[:, 0] ** 2 + d[:, 2] ** 2
    b = 2.0 * (ox * d[:, 0] + oz * d[:, 2])
    c = ox * ox + oz * oz - radius * radius
    disc = b * b - 4.0 * a * c
    ok = (disc > 0.0) & (a > 1e-14)
    sq = np.sqrt(np.maximum(disc, 0.0))
    a2 = np.where(ok, 2.0 * a, 1.0)
    t0 = (-b - sq) / a2
    t1 = (-b + sq) / a2
    dy = d[:, 1]
    with np.errstate(divide='ignore', invalid='ignore'):
        ty0 = np.where(np.abs(dy) > 1e-14, (0.0 - o[:, 1]) / dy, -np.inf)
        ty1 = np.where(np.abs(dy) > 1e-14, (ytop - o[:, 1]) / dy, np.inf)
    flat = np.abs(dy) <= 1e-14
    inside_slab = (o[:, 1] >= 0.0) & (o[:, 1] <= ytop)
    tlo = np.where(flat, np.where(inside_slab, -np.inf, np.inf), np.minimum(ty0, ty1))
    thi = np.where(flat, np.where(inside_slab, np.inf, -np.inf), np.maximum(ty0, ty1))
    t0 = np.maximum(t0, tlo)
    t1 = np.minimum(t1, thi)
    return t0, t1, ok


def intersect_vase(o, d, ns=128, tmin=0.0):
    n = len(o)
    thit = np.full(n, np.inf)
    t0, t1, ok = cyl_interval(o, d, RB, VH + 1e-3)
    t0 = np.maximum(t0, tmin)
    ok &= t1 > t0
    idx = np.nonzero(ok)[0]
    lin = np.linspace(0.0, 1.0, ns + 1)
    for s in range(0, len(idx), 20000):
        c = idx[s:s + 20000]
        oc, dc = o[c], d[c]
        ts = t0[c][:, None] + (t1[c] - t0[c])[:, None] * lin[None, :]
        f = field(oc[:, None, 0] + ts * dc[:, None, 0],
                  oc[:, None, 1] + ts * dc[:, None, 1],
                  oc[:, None, 2] + ts * dc[:, None, 2])
        neg = f <= 0.0
        has = neg.any(axis=1)
        if not has.any():
            continue
        c, oc, dc, ts, neg = c[has], oc[has], dc[has], ts[has], neg[has]
        k = neg.argmax(axis=1)
        ar = np.arange(len(c))
        hi = ts[ar, k]
        lo = ts[ar, np.maximum(k - 1, 0)]
        for _ in range(26):
            mid = 0.5 * (lo + hi)
            p = oc + mid[:, None] * dc
            inside = field(p[:, 0], p[:, 1], p[:, 2]) <= 0.0
            hi = np.where(inside, mid, hi)
            lo = np.where(inside, lo, mid)
        thit[c] = hi
    return thit


def vase_normal(p, d):
    e = 1.5e-4
    g = np.empty_like(p)
    for a in range(3):
        dp = np.zeros(3)
        dp[a] = e
        q1, q2 = p + dp, p - dp
        g[:, a] = field(q1[:, 0], q1[:, 1], q1[:, 2]) - field(q2[:, 0], q2[:, 1], q2[:, 2])
    n = normalize(g)
    # make it face the incoming ray
    flip = dot(n, d) > 0
    n[flip] *= -1
    return n


def soft_shadow(p, ns=56, t_start=0.0):
    """Visibility of the key (area) light from points p, from the vase only."""
    n = len(p)
    vis = np.ones(n)
    ld = np.broadcast_to(L_DIR, p.shape)
    t0, t1, ok = cyl_interval(p, ld, RB + 0.07, VH + 0.07)
    t0 = np.maximum(t0, t_start)
    ok &= t1 > t0
    idx = np.nonzero(ok)[0]
    lin = np.linspace(0.0, 1.0, ns + 1)
    for s in range(0, len(idx), 40000):
        c = idx[s:s + 40000]
        ts = np.maximum(t0[c][:, None] + (t1[c] - t0[c])[:, None] * lin[None, :], 1e-4)
        pc = p[c]
        dd = sdf_outer(pc[:, None, 0] + ts * L_DIR[0], pc[:, None, 1] + ts * L_DIR[1],
                       pc[:, None, 2] + ts * L_DIR[2])
        m = (dd / ts).min(axis=1)
        vis[c] = smoothstep(-L_THETA, L_THETA, m)
    return vis


# ----------------------------------------------------------------------------- materials


def key_pool(p):
    q = p - L_SPOT_C
    r2 = q[:, 0] ** 2 + (q[:, 1] * 1.2) ** 2 + q[:, 2] ** 2
    return 0.35 + 0.65 * np.exp(-r2 / (2.0 * L_SPOT_S ** 2))


def wood_albedo(x, z):
    bw = 0.152
    xb = x + 0.061
    bi = np.floor(xb / bw)
    u = xb - bi * bw
    bii = bi.astype(np.int64)
    tone = hash1(bii, 3)
    uc = hash1(bii, 5) * bw
    dc = 0.03 + 0.05 * hash1(bii, 7) + 0.025 * fbm(z * 0.9 + bi * 3.1, bi * 1.7, 2, 11)
    warp = 0.006 * fbm(u * 25.0, z * 1.6 + bi * 5.3, 3, 13)
    rr = np.sqrt((u - uc) ** 2 + dc ** 2) + warp
    ring = (rr * (48.0 + 14.0 * hash1(bii, 9)) + hash1(bii, 19)) % 1.0
    late = smoothstep(0.50, 0.90, ring) * (1.0 - smoothstep(0.90, 1.0, ring))
    fib = fbm(u * 420.0, z * 9.0 + bi * 2.0, 2, 23)
    blot = fbm(x * 3.0, z * 3.0, 3, 29)
    base = np.array([0.56, 0.36, 0.19])
    streak = fbm(u * 70.0, z * 1.3 + bi * 4.1, 3, 31)
    k = (1.0 - 0.19 * late + 0.06 * fib + 0.07 * streak + 0.06 * blot) * (0.86 + 0.22 * tone)
    col = base[None, :] * k[:, None]
    # a bit redder in the late wood
    col[:, 2] *= (1.0 - 0.12 * late)
    du = np.minimum(u, bw - u)
    seam = 1.0 - 0.6 * (1.0 - smoothstep(0.0005, 0.0020, du))
    return col * seam[:, None]


def wall_albedo(x, y):
    n = 0.025 * fbm(x * 14.0, y * 14.0, 4, 41) + 0.012 * fbm(x * 90.0, y * 90.0, 2, 43)
    base = np.array([0.60, 0.585, 0.55])
    return base[None, :] * (1.0 + n)[:, None]


def table_ao(p):
    """Ambient occlusion on the table from the vase (sphere proxies) and the wall corner."""
    ao = np.ones(len(p))
    for (yc, rad) in ((0.125, 0.112), (0.040, 0.065), (0.27, 0.045)):
        dv = np.array([CX, yc, CZ])[None, :] - p
        dist = np.linalg.norm(dv, axis=1)
        cos = np.clip(dv[:, 1] / dist, 0.0, 1.0)
        occ = cos * (rad / np.maximum(dist, rad)) ** 2
        ao *= 1.0 - 0.9 * occ
    s = np.hypot(p[:, 0] - CX, p[:, 2] - CZ)
    ao *= 1.0 - 0.45 * np.exp(-np.maximum(s - RO[0], 0.0) / 0.006)
    ao *= 1.0 - 0.30 * np.exp(-(p[:, 2] - ZW) / 0.06)
    return ao


def shade_bg(o, d):
    """Radiance of table / wall / room along rays. Returns (direct, ambient, vis)."""
    n = len(o)
    direct = np.zeros((n, 3))
    amb = np.zeros((n, 3))
    vis = np.ones(n)
    with np.errstate(divide='ignore', invalid='ignore'):
        tt = np.where(d[:, 1] < -1e-9, -o[:, 1] / d[:, 1], np.inf)
        tw = np.where(d[:, 2] < -1e-9, (ZW - o[:, 2]) / d[:, 2], np.inf)
    table = np.isfinite(tt) & (tt <= tw)
    wall = np.isfinite(tw) & (tw < tt)
    room = ~(table | wall)
    amb[room] = ROOM
    if table.any():
        p = o[table] + tt[table, None] * d[table]
        alb = wood_albedo(p[:, 0], p[:, 2])
        vis[table] = soft_shadow(p)
        direct[table] = alb * (E_KEY * L_DIR[1] * key_pool(p))[:, None]
        ao = table_ao(p)
        amb_t = alb * (SKY[None, :] * ao[:, None] + E_FILL * F_DIR[1] * ao[:, None] ** 0.5)
        # faint satin sheen reflecting the bright wall at grazing angles
        cosv = np.clip(-d[table, 1], 0.0, 1.0)
        fr = 0.035 + 0.965 * (1.0 - cosv) ** 5
        amb_t += (fr * 0.30)[:, None] * np.array([0.42, 0.41, 0.39])[None, :]
        amb[table] = amb_t
    if wall.any():
        p = o[wall] + tw[wall, None] * d[wall]
        alb = wall_albedo(p[:, 0], p[:, 1])
        vis[wall] = soft_shadow(p)
        direct[wall] = alb * (E_KEY * L_DIR[2] * key_pool(p))[:, None]
        ao = 1.0 - 0.35 * np.exp(-p[:, 1] / 0.07)
        amb[wall] = alb * (SKY[None, :] * 0.75 * ao[:, None] + E_FILL * F_DIR[2] * 0.6)
    return direct, amb, vis


def compose_bg(direct, amb, vis, shadow_strength):
    return direct * (1.0 - shadow_strength * (1.0 - vis))[:, None] + amb


def bg_radiance(o, d, shadow_strength=1.0):
    dr, am, vi = shade_bg(o, d)
    return compose_bg(dr, am, vi, shadow_strength)


def reflect(d, n):
    return d - 2.0 * dot(d, n)[:, None] * n


def schlick(f0, cos):
    return f0 + (1.0 - f0) * (1.0 - np.clip(cos, 0.0, 1.0)) ** 5


def inner_flag(p, d):
    fo, fi_neg = field_parts(p - d * 2e-4)
    return fi_neg > fo


def shade_opaque(p, n, d, inner):
    v = -d
    ndl = dot(n, L_DIR)
    ndv = np.clip(dot(n, v), 1e-4, 1.0)
    vis = soft_shadow(p + n * 1e-3, t_start=0.004)
    y = p[:, 1]
    # occlusion: cavity (deep = dark) and contact with the table
    depth = np.clip(VH - y, 0.0, None)
    ao = np.where(inner, 0.04 + 0.96 * np.exp(-depth / 0.018), 1.0 - 0.55 * np.exp(-y / 0.010))
    vis = np.where(inner, vis * np.exp(-depth / 0.01), vis)
    pool = key_pool(p)
    ny = n[:, 1]
    bounce = np.array([0.30, 0.20, 0.12]) * 0.55
    amb = SKY[None, :] * (0.55 + 0.45 * ny)[:, None] + bounce[None, :] * (0.5 - 0.5 * ny)[:, None]
    fill = E_FILL * np.clip(dot(n, F_DIR), 0.0, 1.0)
    e_dir = E_KEY * pool * np.clip(ndl, 0.0, 1.0) * vis
    fr = schlick(GLAZE_F0, ndv)
    diffuse = GLAZE[None, :] * (e_dir[:, None] + (fill[:, None] + amb) * ao[:, None])
    # GGX specular for the key (area light widens the lobe a little)
    hv = normalize(L_DIR[None, :] + v)
    ndh = np.clip(dot(n, hv), 0.0, 1.0)
    a2 = GLAZE_ALPHA ** 2
    D = a2 / (np.pi * (ndh * ndh * (a2 - 1.0) + 1.0) ** 2)
    k = GLAZE_ALPHA / 2.0
    nl = np.clip(ndl, 1e-4, 1.0)
    G = (nl / (nl * (1 - k) + k)) * (ndv / (ndv * (1 - k) + k))
    fh = schlick(GLAZE_F0, dot(hv, v))
    spec = D * G * fh / (4.0 * nl * ndv) * e_dir
    # environment reflection (table, wall, room)
    # glossy environment: a blurred stand-in for the room (warm table below the horizon,
    # bright wall behind the vase, dim room behind the camera)
    r = reflect(d, n)
    upper = ROOM[None, :] + (WALL_RAD - ROOM)[None, :] * smoothstep(-0.25, 0.35, -r[:, 2])[:, None]
    env = TABLE_RAD[None, :] + (upper - TABLE_RAD[None, :]) * smoothstep(-0.22, 0.18, r[:, 1])[:, None]
    col = diffuse * (1.0 - fr)[:, None] + (fr * ao)[:, None] * env + spec[:, None]
    return col


def shade_glass(p, n, d, inner):
    cosi = np.clip(-dot(d, n), 0.0, 1.0)
    eta = 1.0 / 1.05           # effective: a thin shell bends the view only slightly
    k = 1.0 - eta * eta * (1.0 - cosi * cosi)
    tdir = eta * d + (eta * cosi - np.sqrt(np.maximum(k, 0.0)))[:, None] * n
    tdir = normalize(tdir)
    bg = bg_radiance(p + tdir * 1e-3, tdir, shadow_strength=0.55)
    # absorption in the two walls crossed, longer at grazing incidence: green-grey edges
    cost = np.sqrt(np.maximum(k, 0.02))
    path = 2.0 * WALL_T / cost
    sigma = np.array([10.0, 4.5, 7.0])
    tint = np.exp(-sigma[None, :] * path[:, None])
    fr = schlick(0.05, cosi)
    fr = np.minimum(fr * 1.6, 1.0)   # two surfaces per wall, two walls (roughly)
    r = reflect(d, n)
    refl = bg_radiance(p + n * 1e-3, r)
    # sharp reflection of the soft box
    rl = dot(r, L_DIR)
    box = smoothstep(np.cos(L_THETA * 2.2), np.cos(L_THETA * 1.4), rl)
    radiance_box = E_KEY / (np.pi * (1.8 * L_THETA) ** 2)
    depth = np.clip(VH - p[:, 1], 0.0, None)
    box = np.where(inner, box * np.exp(-depth / 0.01), box)
    col = bg * tint * (1.0 - fr)[:, None] + fr[:, None] * refl + (fr * box * radiance_box)[:, None]
    return col


# ----------------------------------------------------------------------------- camera


def camera_basis():
    f = CAM_TARGET - CAM_POS
    f = f / np.linalg.norm(f)
    r = np.cross(f, np.array([0.0, 1.0, 0.0]))
    r = r / np.linalg.norm(r)
    u = np.cross(r, f)
    return f, r, u


CF, CR, CU = camera_basis()
TAN = np.tan(VFOV / 2.0)


def primary_dirs(px, py):
    x = (px - W / 2.0) / (H / 2.0) * TAN
    y = -(py - H / 2.0) / (H / 2.0) * TAN
    d = CF[None, :] + x[:, None] * CR[None, :] + y[:, None] * CU[None, :]
    return normalize(d)


def project(pw):
    v = np.asarray(pw, dtype=float) - CAM_POS
    zc = v @ CF
    x = (v @ CR) / zc / TAN * (H / 2.0) + W / 2.0
    y = -(v @ CU) / zc / TAN * (H / 2.0) + H / 2.0
    return x, y


# ----------------------------------------------------------------------------- output


def srgb_encode(lin):
    lin = np.clip(lin, 0.0, 1.0)
    return np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * np.power(lin, 1.0 / 2.4) - 0.055)


def tonemap(x):
    # identity below 0.72, smooth exponential shoulder above
    k = 0.72
    s = 1.0 - k
    return np.where(x < k, x, k + s * (1.0 - np.exp(-(x - k) / s)))


def write_png(path, arr):
    arr = np.ascontiguousarray(arr, dtype=np.uint8)
    h, w = arr.shape[:2]
    c = 1 if arr.ndim == 2 else arr.shape[2]
    a = arr.reshape(h, w * c).astype(np.int16)
    left = np.zeros_like(a)
    left[:, c:] = a[:, :-c]
    up = np.zeros_like(a)
    up[1:] = a[:-1]
    ul = np.zeros_like(a)
    ul[1:, c:] = a[:-1, :-c]
    p = left + up - ul
    pa, pb, pc = np.abs(p - left), np.abs(p - up), np.abs(p - ul)
    pred = np.where((pa <= pb) & (pa <= pc), left, np.where(pb <= pc, up, ul))
    filt = ((a - pred) % 256).astype(np.uint8)
    raw = np.hstack([np.full((h, 1), 4, np.uint8), filt]).tobytes()

    def chunk(tag, data):
        return (struct.pack('>I', len(data)) + tag + data
                + struct.pack('>I', zlib.crc32(tag + data) & 0xFFFFFFFF))
    ctype = 0 if c == 1 else 2
    png = b'\x89PNG\r\n\x1a\n'
    png += chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, ctype, 0, 0, 0))
    if c == 3:
        png += chunk(b'sRGB', b'\x00')
    png += chunk(b'IDAT', zlib.compress(raw, 9))
    png += chunk(b'IEND', b'')
    with open(path, 'wb') as fh:
        fh.write(png)


def finish(lin, rng):
    yy, xx = np.mgrid[0:H, 0:W]
    rx = (xx + 0.5 - W / 2.0) / (W / 2.0)
    ry = (yy + 0.5 - H / 2.0) / (H / 2.0)
    r2 = (rx * rx * (W / H) ** 2 + ry * ry) / (1.0 + (W / H) ** 2)   # 0 centre .. 1 corner
    vig = (1.0 - 0.30 * r2) ** 1.5
    img = tonemap(lin * EXPOSURE * vig[..., None])
    s = srgb_encode(img) * 255.0
    s += rng.normal(0.0, 0.45, size=s.shape)        # faint sensor grain, also dithers
    return np.clip(np.round(s), 0, 255).astype(np.uint8)


def gauss_blur(img, sigma):
    r = int(np.ceil(3.0 * sigma))
    k = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    k /= k.sum()
    out = img
    for axis in (0, 1):
        pad = [(0, 0)] * img.ndim
        pad[axis] = (r, r)
        src = np.pad(out, pad, mode='edge')
        acc = np.zeros_like(out)
        n = out.shape[axis]
        for i, w in enumerate(k):
            sl = [slice(None)] * img.ndim
            sl[axis] = slice(i, i + n)
            acc += w * src[tuple(sl)]
        out = acc
    return out


def depth_of_field(lin, cover, zbuf):
    """Mild lens defocus of the background (the vase is in focus and is left untouched)."""
    scale = H / 960.0
    zf = float(np.linalg.norm(CAM_TARGET - CAM_POS))
    coc = 10.0 * scale * np.abs(1.0 / zf - 1.0 / np.maximum(zbuf, 1e-3))   # blur sigma, px
    wgt = (cover <= 0.0).astype(np.float64)
    levels = [0.0, 0.75, 1.5, 2.5, 3.5]
    stack = [lin]
    for sg in levels[1:]:
        sg *= scale
        num = gauss_blur(lin * wgt[..., None], sg)
        den = gauss_blur(wgt, sg)
        stack.append(num / np.maximum(den, 1e-6)[..., None])
    coc = np.clip(coc, 0.0, levels[-1])
    out = np.zeros_like(lin)
    for a in range(len(levels) - 1):
        lo, hi = levels[a], levels[a + 1]
        f = np.clip((coc - lo) / (hi - lo), 0.0, 1.0)
        sel = (coc >= lo) & ((coc < hi) | (a == len(levels) - 2))
        mix = stack[a] * (1.0 - f)[..., None] + stack[a + 1] * f[..., None]
        out[sel] = mix[sel]
    bgonly = (cover <= 0.0)[..., None]
    return np.where(bgonly, out, lin)


# ----------------------------------------------------------------------------- main


def main():
    t_start = time.time()
    opaque = np.zeros((H, W, 3))
    glass = np.zeros((H, W, 3))
    cover = np.zeros((H, W))
    zbuf = np.zeros((H, W))
    sub = (np.arange(SS) + 0.5) / SS
    sx, sy = np.meshgrid(sub, sub)
    sx, sy = sx.ravel(), sy.ravel()
    nss = SS * SS
    for j0 in range(0, H, TILE_ROWS):
        j1 = min(H, j0 + TILE_ROWS)
        jj, ii = np.mgrid[j0:j1, 0:W]
        px = (ii.ravel()[:, None] + sx[None, :]).ravel()
        py = (jj.ravel()[:, None] + sy[None, :]).ravel()
        d = primary_dirs(px, py)
        o = np.broadcast_to(CAM_POS, d.shape).copy()
        dr, am, vi = shade_bg(o, d)
        col_o = compose_bg(dr, am, vi, 1.0)
        col_g = compose_bg(dr, am, vi, 0.55)
        th = intersect_vase(o, d)
        hit = np.isfinite(th)
        with np.errstate(divide='ignore', invalid='ignore'):
            tt = np.where(d[:, 1] < -1e-9, -o[:, 1] / d[:, 1], np.inf)
            tw = np.where(d[:, 2] < -1e-9, (ZW - o[:, 2]) / d[:, 2], np.inf)
        tb = np.minimum(np.minimum(tt, tw), 10.0) * dot(d, CF)     # camera-space depth
        if hit.any():
            dh = d[hit]
            p = o[hit] + th[hit, None] * dh
            n = vase_normal(p, dh)
            inner = inner_flag(p, dh)
            col_o[hit] = shade_opaque(p, n, dh, inner)
            col_g[hit] = shade_glass(p, n, dh, inner)
        shp = (j1 - j0, W, nss)
        opaque[j0:j1] = col_o.reshape(shp + (3,)).mean(axis=2)
        glass[j0:j1] = col_g.reshape(shp + (3,)).mean(axis=2)
        cover[j0:j1] = hit.reshape(shp).mean(axis=2)
        zbuf[j0:j1] = tb.reshape(shp).mean(axis=2)
        sys.stdout.write('\rrendering rows %d/%d  %.0fs' % (j1, H, time.time() - t_start))
        sys.stdout.flush()
    print()

    opaque = depth_of_field(opaque, cover, zbuf)
    glass = depth_of_field(glass, cover, zbuf)
    rng = np.random.default_rng(20080801)
    write_png(os.path.join(OUT_DIR, 'scene.png'), finish(opaque, rng))
    write_png(os.path.join(OUT_DIR, 'scene-transparent.png'), finish(glass, rng))
    mask = np.round(cover * 255.0).astype(np.uint8)
    write_png(os.path.join(OUT_DIR, 'mask.png'), mask)

    ys, xs = np.nonzero(mask)
    bbox = [int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())]
    print('object bbox (x0, y0, x1, y1), inclusive pixels:', bbox,
          ' size %dx%d' % (bbox[2] - bbox[0] + 1, bbox[3] - bbox[1] + 1))

    # caustic quad: a rectangle on the table, from the vase's axis along the shadow direction.
    s_dir = -np.array([L_DIR[0], L_DIR[2]])
    s_dir /= np.linalg.norm(s_dir)
    p_dir = np.array([-s_dir[1], s_dir[0]])       # perpendicular, towards image right / front
    if p_dir[0] < 0:
        p_dir = -p_dir
    obj_w = 2.0 * RO.max()
    width = 1.4 * obj_w
    length = VH * np.hypot(L_DIR[0], L_DIR[2]) / L_DIR[1] * 1.05   # shadow length of the top
    base = np.array([CX, CZ])
    far = base + length * s_dir
    corners_xz = [far - 0.5 * width * p_dir,      # top-left     (far end, left)
                  far + 0.5 * width * p_dir,      # top-right    (far end, right)
                  base + 0.5 * width * p_dir,     # bottom-right (at the vase, right)
                  base - 0.5 * width * p_dir]     # bottom-left  (at the vase, left)
    quad = []
    for cxz in corners_xz:
        x, y = project([cxz[0], 0.0, cxz[1]])
        assert 0 <= x < W and 0 <= y < H, (x, y)
        quad.append([round(float(x), 1), round(float(y), 1)])
    qj = {'quad': quad}
    with open(os.path.join(OUT_DIR, 'quad.json'), 'w') as fh:
        json.dump(qj, fh)
        fh.write('\n')
    print(json.dumps(qj))
    print('table rectangle: %.3f m along the shadow x %.3f m across (object width %.3f m)'
          % (length, width, obj_w))
    print('done in %.1fs' % (time.time() - t_start))


if __name__ == '__main__':
    main()
