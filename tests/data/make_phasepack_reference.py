#!/usr/bin/env python3
"""Reference numbers for tests/phasepack_reference.rs, from phasepack 1.5's `phasesym`.

Run from anywhere:  python3 tests/data/make_phasepack_reference.py
Needs numpy, scipy and phasepack 1.5 (`pip install phasepack==1.5`). CI does not run this:
the outputs are committed next to it, and the Rust test only reads them.

Writes, next to this script:
  phasepack_input_<W>x<H>.f32   the input depth frames, little-endian f32, row-major
  phasepack_<case>.f32          phasepack's phaseSym for each case, little-endian f32
  phasepack_reference.json      the manifest: parameters of each case and phasepack's T

The inputs are rounded to f32 *before* phasepack sees them, so both sides analyse exactly
the same numbers; phasepack computes in float64 and its S is rounded to f32 only when stored
(relative error 6e-8, far below the 1e-5 the test checks).
"""
import importlib.metadata
import json
import os
import sys
import warnings

import numpy as np

warnings.filterwarnings("ignore")  # phasepack warns that pyfftw is absent; scipy's FFT is used
import phasepack  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))


def scene_a(w=32, h=32):
    """A Gaussian blob, a bright ridge at 30 degrees, a dark disc and a little noise."""
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    img = 0.8 * np.exp(-((x - 10.0) ** 2 + (y - 11.0) ** 2) / (2 * 3.0 ** 2))
    # Ridge through (20, 20) along 30 degrees anticlockwise (y up on screen).
    c, s = np.cos(np.radians(30)), np.sin(np.radians(30))
    dist = -(x - 20.0) * s - (y - 20.0) * c
    img += 0.5 * np.exp(-dist ** 2 / (2 * 1.2 ** 2))
    img -= 0.4 * (((x - 24.0) ** 2 + (y - 8.0) ** 2) < 16.0)
    rng = np.random.default_rng(20081210)
    img += 0.02 * rng.standard_normal((h, w))
    return img


def scene_b(w=48, h=40):
    """An ellipsoid height field (axes 14 x 7 px, major axis at 20 degrees), a step and noise.
    Not square, so a transposed axis anywhere would show."""
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    c, s = np.cos(np.radians(20)), np.sin(np.radians(20))
    u = (x - 20.0) * c - (y - 18.0) * s
    v = (x - 20.0) * s + (y - 18.0) * c
    q = 1.0 - (u / 14.0) ** 2 - (v / 7.0) ** 2
    img = np.sqrt(np.clip(q, 0.0, None))
    img += 0.3 * (x > 38)
    rng = np.random.default_rng(1997)
    img += 0.01 * rng.standard_normal((h, w))
    return img


# name, scene, nscale, norient, k, noiseMethod (-1: median estimate; >= 0: fixed T), polarity
CASES = [
    ("a_s3_o1_k2", "a", 3, 1, 2.0, -1, 0),
    ("a_s4_o2_k2", "a", 4, 2, 2.0, -1, 0),
    ("a_s4_o6_k2", "a", 4, 6, 2.0, -1, 0),
    ("a_s3_o6_fixed", "a", 3, 6, 2.0, 0.02, 1),
    ("a_s4_o1_fixed", "a", 4, 1, 2.0, 0.01, -1),
    ("b_s4_o6_k2", "b", 4, 6, 2.0, -1, 0),
    ("b_s3_o2_fixed", "b", 3, 2, 2.0, 0.015, 0),
    ("b_s4_o1_k2_bright", "b", 4, 1, 2.0, -1, 1),
]
MIN_WAVELENGTH = 3.0
MULT = 2.1
SIGMA_ONF = 0.55


def write_f32(name, arr):
    arr = np.ascontiguousarray(arr, dtype="<f4")
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(arr.tobytes())


def main():
    version = importlib.metadata.version("phasepack")
    if version != "1.5":
        print(f"warning: expected phasepack 1.5, found {version}", file=sys.stderr)
    scenes = {}
    manifest = {
        "generator": "tests/data/make_phasepack_reference.py",
        "phasepack": version,
        "numpy": np.__version__,
        "epsilon": 1e-4,
        "min_wavelength": MIN_WAVELENGTH,
        "mult": MULT,
        "sigma_onf": SIGMA_ONF,
        "inputs": {},
        "cases": [],
    }
    for key, fn in (("a", scene_a), ("b", scene_b)):
        img = fn().astype(np.float32).astype(np.float64)  # exactly the f32 values Rust reads
        h, w = img.shape
        name = f"phasepack_input_{w}x{h}.f32"
        write_f32(name, img)
        scenes[key] = img
        manifest["inputs"][key] = {"file": name, "width": w, "height": h}
    for name, scene, nscale, norient, k, noise, polarity in CASES:
        img = scenes[scene]
        sym, _orient, _energy, T = phasepack.phasesym(
            img, nscale=nscale, norient=norient, minWaveLength=MIN_WAVELENGTH, mult=MULT,
            sigmaOnf=SIGMA_ONF, k=k, polarity=polarity, noiseMethod=noise)
        out = f"phasepack_{name}.f32"
        write_f32(out, sym)
        manifest["cases"].append({
            "name": name, "input": scene, "nscale": nscale, "norient": norient, "k": k,
            "noise_method": noise, "polarity": polarity,
            # phasepack returns the threshold of its last orientation only.
            "last_threshold": float(T), "output": out,
            "max_s": float(sym.max()), "mean_s": float(sym.mean()),
            "nonzero_fraction": float((sym > 0).mean()),
        })
        print(f"{name}: T={float(T):.6g} max S={sym.max():.4f} mean S={sym.mean():.4f} "
              f"nonzero={(sym > 0).mean():.2f}")
    with open(os.path.join(HERE, "phasepack_reference.json"), "w") as f:
        json.dump(manifest, f, indent=1, sort_keys=True)
        f.write("\n")


if __name__ == "__main__":
    main()
