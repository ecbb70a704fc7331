"""Physical references for the caustics editor: one object on a floor under a point light,
rendered four ways with Mitsuba 3 (PyPI package `mitsuba`), plus the masks and a quad.

  TAG_opaque.exr   diffuse object, path traced: the photo an artist starts from
  TAG_glass.exr    glass object (IOR 1.5), path traced: transparent, but NO caustic (a path
                   tracer cannot find light -> glass -> floor paths from a point light); the
                   "transparent image without caustics" of the paper's second experiment
  TAG_caustic.exr  glass object, particle traced: the floor caustic, the ground truth
  TAG_direct.exr   diffuse object, direct light only, no ambient: where the shadow is
  TAG_mask.png     the object's pixels (white)
  TAG_shadow.png   the floor pixels in the object's shadow, visible from the camera
  TAG_quad.txt     "x,y x,y x,y x,y" (TL TR BR BL): the bounding box of the visible shadow
                   near the object's base, as an artist would click it

This copy (assets/references/render_reference.py) differs from the project's original in
what it keeps: the three EXRs are rewritten as half float and TAG_direct.exr is deleted once the
shadow mask is made, so the committed set stays small; and in the shadow it takes: the largest
dark floor region that reaches the object's base, not the largest anywhere (the far floor,
dimmed by the light's distance, won for lights on the camera's side, and the quad lay along
the horizon); with none, it stops with a message. The sixteen committed scenes' shadows all
reach their bases, so the rule picks the same region for them. `render_all.sh` renders every scene of
`scenes.txt`.

Usage: python render_reference.py SHAPE AZIMUTH ELEVATION [--size 512x384] [--spp 64]
                                  [--floor plain|checker] [--out DIR]
                                  [--yaw DEG] [--box X,Y,Z]   (cube only: its turn, 30
                                  by default, and half sides, 0.7 each: a cube)
SHAPE: sphere, egg, tumbler, bowl, bottle, cube, torus.  AZIMUTH: degrees of the light
around the object from the camera's side (0 = behind the camera, 90 = to the right).
ELEVATION: degrees above the floor.  One scene takes a few minutes on 2 cores at 512x384.
"""
import argparse, os, tempfile
import numpy as np
import mitsuba as mi
from PIL import Image
from scipy import ndimage as ndi

mi.set_variant("scalar_rgb")


def revolve(profile, n_t=96, n_a=96):
    """A closed solid of revolution around +y from a radius profile r(t), height h(t), t in [0, 1]."""
    t = np.linspace(0, 1, n_t)
    r, h = profile(t)
    a = np.linspace(0, 2 * np.pi, n_a, endpoint=False)
    V = [[r[i] * np.cos(a[j]), h[i], r[i] * np.sin(a[j])] for i in range(n_t) for j in range(n_a)]
    F = []
    for i in range(n_t - 1):
        for j in range(n_a):
            p, q = i * n_a + j, i * n_a + (j + 1) % n_a
            F += [[p, p + n_a, q], [q, p + n_a, q + n_a]]
    b = len(V); V.append([0, h[0], 0]); top = len(V); V.append([0, h[-1], 0])
    k = (n_t - 1) * n_a
    for j in range(n_a):
        F.append([b, j, (j + 1) % n_a])
        F.append([top, k + (j + 1) % n_a, k + j])
    return np.array(V, float), np.array(F)


def shape_mesh(name):
    if name == "egg":
        return revolve(lambda t: (0.75 * np.sin(np.pi * t) * (1 - 0.18 * t), 2.1 * (1 - np.cos(np.pi * t)) / 2))
    if name == "tumbler":  # a solid cylinder with rounded rims
        def p(t):
            r = 0.7 * np.minimum(1, np.minimum(t, 1 - t) / 0.04) ** 0.35
            return np.maximum(r, 1e-3), 1.6 * t
        return revolve(p)
    if name == "bowl":  # a solid hemispherical bowl shape (no cavity), wide and low
        return revolve(lambda t: (0.35 + 0.75 * np.sin(np.pi * t / 2) ** 0.8 * (1 - t ** 8), 1.0 * t))
    if name == "bottle":
        def p(t):
            body = 0.55 * np.minimum(1, t / 0.03) ** 0.3
            neck = 0.55 - 0.38 / (1 + np.exp(-(t - 0.68) * 30))
            return np.where(t < 0.6, body, neck), 2.6 * t
        return revolve(p)
    if name == "torus":
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 128, endpoint=False), np.linspace(0, 2 * np.pi, 48, endpoint=False), indexing="ij")
        R, r = 0.8, 0.32
        V = np.stack([(R + r * np.cos(v)) * np.cos(u), r * np.sin(v) + r, (R + r * np.cos(v)) * np.sin(u)], -1).reshape(-1, 3)
        F = []
        nu, nv = u.shape
        for i in range(nu):
            for j in range(nv):
                a0, a1 = i * nv + j, i * nv + (j + 1) % nv
                b0, b1 = ((i + 1) % nu) * nv + j, ((i + 1) % nu) * nv + (j + 1) % nv
                F += [[a0, a1, b0], [a1, b1, b0]]
        return V, np.array(F)
    return None  # sphere and cube are built-in shapes below


def write_ply(path, V, F):
    with open(path, "w") as f:
        f.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n" % len(V))
        f.write("element face %d\nproperty list uchar int vertex_indices\nend_header\n" % len(F))
        for v in V:
            f.write("%f %f %f\n" % tuple(v))
        for t in F:
            f.write("3 %d %d %d\n" % tuple(t))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("shape"); ap.add_argument("azimuth", type=float); ap.add_argument("elevation", type=float)
    ap.add_argument("--size", default="512x384"); ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--floor", default="plain", choices=["plain", "checker"]); ap.add_argument("--out", default=".")
    ap.add_argument("--yaw", type=float, default=30.0, help="cube: its turn about the vertical, degrees")
    ap.add_argument("--box", default="0.7,0.7,0.7", help="cube: half its width, height and depth")
    a = ap.parse_args()
    W, H = map(int, a.size.split("x"))
    tag = os.path.join(a.out, f"{a.shape}_az{int(a.azimuth)}_el{int(a.elevation)}_{a.floor}")
    os.makedirs(a.out, exist_ok=True)

    mesh = shape_mesh(a.shape)
    if mesh is not None:
        ply = os.path.join(tempfile.mkdtemp(), f"{a.shape}.ply"); write_ply(ply, *mesh)
        obj = lambda bsdf: {"type": "ply", "filename": ply, "bsdf": bsdf, "face_normals": False}
    elif a.shape == "sphere":
        obj = lambda bsdf: {"type": "sphere", "center": [0, 0.9, 0], "radius": 0.9, "bsdf": bsdf}
    elif a.shape == "cube":  # sharp-edged, turned --yaw degrees (30 for the committed scenes)
        bx, by, bz = map(float, a.box.split(","))
        obj = lambda bsdf: {"type": "cube", "to_world": mi.ScalarTransform4f().translate([0, by, 0]).rotate([0, 1, 0], a.yaw).scale([bx, by, bz]), "bsdf": bsdf}
    else:
        raise SystemExit(f"unknown shape {a.shape}")

    az, el = np.deg2rad(a.azimuth), np.deg2rad(a.elevation)
    dist = 5.0
    light = [dist * np.cos(el) * np.sin(az), dist * np.sin(el), dist * np.cos(el) * np.cos(az)]
    if a.floor == "checker":
        floor_refl = {"type": "checkerboard", "color0": {"type": "rgb", "value": [0.55, 0.42, 0.3]},
                      "color1": {"type": "rgb", "value": [0.75, 0.66, 0.52]},
                      "to_uv": mi.ScalarTransform4f().scale([12, 12, 1])}
    else:
        floor_refl = {"type": "rgb", "value": [0.62, 0.57, 0.5]}

    def scene(bsdf, integrator, ambient=True):
        d = {"type": "scene", "integrator": integrator,
             "sensor": {"type": "perspective", "fov": 38,
                        "to_world": mi.ScalarTransform4f().look_at(origin=[0, 3.4, 7.6], target=[0, 0.7, 0], up=[0, 1, 0]),
                        "film": {"type": "hdrfilm", "width": W, "height": H, "rfilter": {"type": "gaussian"}},
                        "sampler": {"type": "independent", "sample_count": a.spp}},
             "floor": {"type": "rectangle", "to_world": mi.ScalarTransform4f().rotate([1, 0, 0], -90).scale(10),
                       "bsdf": {"type": "diffuse", "reflectance": floor_refl}},
             "obj": obj(bsdf),
             "light": {"type": "point", "position": light, "intensity": {"type": "rgb", "value": [80, 78, 74]}}}
        if ambient:
            d["ambient"] = {"type": "constant", "radiance": {"type": "rgb", "value": [0.06, 0.06, 0.07]}}
        return mi.load_dict(d)

    diffuse = {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.8, 0.8, 0.8]}}
    glass = {"type": "dielectric", "int_ior": 1.5}
    mi.Bitmap(mi.render(scene(diffuse, {"type": "path", "max_depth": 6}))).write(f"{tag}_opaque.exr")
    mi.Bitmap(mi.render(scene(diffuse, {"type": "direct"}, ambient=False), spp=16)).write(f"{tag}_direct.exr")
    mi.Bitmap(mi.render(scene(glass, {"type": "path", "max_depth": 12}), spp=a.spp * 2)).write(f"{tag}_glass.exr")
    mi.Bitmap(mi.render(scene(glass, {"type": "ptracer", "max_depth": 10}), spp=a.spp * 24)).write(f"{tag}_caustic.exr")

    # Masks and the quad. The object is where the particle tracer sees nothing (a camera cannot
    # see the glass object's own surface from a point light); the shadow is where direct light is absent.
    rgb = lambda p: np.array(mi.Bitmap(p), dtype=np.float64)[..., :3] @ np.array([0.2126, 0.7152, 0.0722])
    caustic, direct = rgb(f"{tag}_caustic.exr"), rgb(f"{tag}_direct.exr")

    def largest(m):
        lab, n = ndi.label(m)
        if n == 0:
            return m
        return lab == (1 + int(np.argmax(ndi.sum(m, lab, range(1, n + 1)))))

    objm = largest(ndi.binary_opening(caustic < 1e-6, iterations=2))
    holes, n = ndi.label(ndi.binary_fill_holes(objm) & ~objm)
    for i in range(1, n + 1):
        if (holes == i).sum() < 200:
            objm |= holes == i
    ys, xs = np.nonzero(objm)
    # The floor's own pixels: a distance AOV of the floor alone (misses give 0).
    floor_only = mi.load_dict({"type": "scene", "integrator": {"type": "aov", "aovs": "dd:depth"},
                               "sensor": scene(diffuse, {"type": "direct"}).sensors()[0],
                               "floor": {"type": "rectangle", "to_world": mi.ScalarTransform4f().rotate([1, 0, 0], -90).scale(10)}})
    floor = np.array(mi.render(floor_only, spp=4))[..., -1] > 0
    sh = (direct < 0.02 * direct.max()) & floor & ~ndi.binary_dilation(objm, iterations=2)
    sh = ndi.binary_opening(sh, iterations=2)
    yy, xx = np.mgrid[0:H, 0:W]
    near = np.hypot(xx - xs.mean(), (yy - ys.max()) * 1.5) < (ys.max() - ys.min())
    # The cast shadow: the largest dark region of floor that reaches the object's base. The
    # far floor, dimmed by the light's 1/r^2, can be a larger dark region, and a light from
    # the camera's side hides the shadow behind the object; either way no quad is made.
    lab, n = ndi.label(sh)
    ids = np.unique(lab[sh & near])
    ids = ids[ids > 0]
    if ids.size == 0:
        raise SystemExit(f"{tag}: no shadow visible next to the object's base; try another azimuth or elevation")
    sh = lab == ids[int(np.argmax(ndi.sum(sh, lab, ids)))]
    qy, qx = np.nonzero(sh & near)
    Image.fromarray((objm * 255).astype(np.uint8)).save(f"{tag}_mask.png")
    Image.fromarray((sh * 255).astype(np.uint8)).save(f"{tag}_shadow.png")
    with open(f"{tag}_quad.txt", "w") as f:
        f.write(f"{qx.min()},{qy.min()} {qx.max()},{qy.min()} {qx.max()},{qy.max()} {qx.min()},{qy.max()}\n")
    # Keep the set small: half float, and the direct-light image only served the shadow mask.
    for k in ["opaque", "glass", "caustic"]:
        px = np.array(mi.Bitmap(f"{tag}_{k}.exr"))[..., :3].astype(np.float16)
        mi.Bitmap(px, pixel_format=mi.Bitmap.PixelFormat.RGB).write(f"{tag}_{k}.exr")
    os.remove(f"{tag}_direct.exr")
    print("wrote", tag + "_*")


if __name__ == "__main__":
    main()
