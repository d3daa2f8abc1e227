#!/usr/bin/env python3
"""Env-map sampling against Mitsuba 3.9.1 at equal spp (issue 15).

The scene of benches/env_{sunset,forest}.toml (a diffuse and a rough gold sphere on a floor
under a shared env map) is built for Mitsuba as a dict and rendered by both renderers with
the independent sampler. Each renderer is measured against its own high-spp reference:
relMSE = mean over pixels and channels of (a − b)²/(b² + ε), ε = 1e-2, minus the reference's
own noise floor (estimated from two half-references). K seeds give the mean relMSE of each;
the ratio luz ÷ Mitsuba has a 95 % interval from the delta method on the log ratio. K is
raised (doubling) until the interval is within ±10 % of the point estimate, or --max-k
(default 64).

    /work/mi-venv/bin/python benches/mitsuba_envmap.py [LUZ] [--maps sunset,forest]
        [--spp 16] [--integrators path,direct] [--sampling importance] [--max-k 64]

Mitsuba runs in-process (scalar_rgb, 2 threads: with 1 its EXR I/O deadlocks), after a
warm-up render. Its max_depth is luz's + 1.
"""
import argparse
import math
import os
import subprocess
import sys
import tempfile

import mitsuba as mi
import numpy as np

mi.set_variant("scalar_rgb")

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(REPO, "..", "shared", "data", "envmaps")
W, H = 48, 30
EPS = 1e-2
LUZ_MAX_DEPTH = 8


def mitsuba_scene(envmap, integrator):
    depth = LUZ_MAX_DEPTH + 1 if integrator == "path" else 2
    t = mi.ScalarTransform4f
    return {
        "type": "scene",
        "integrator": {"type": integrator}
        if integrator == "direct"
        else {"type": "path", "max_depth": depth, "rr_depth": 4},
        "sensor": {
            "type": "perspective",
            "fov": 35.0,
            "fov_axis": "y",
            "to_world": t().look_at(origin=[0, 1.2, 5], target=[0, 0.7, 0], up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": W, "height": H, "rfilter": {"type": "box"}},
            "sampler": {"type": "independent", "sample_count": 4},
        },
        "env": {"type": "envmap", "filename": envmap},
        "floor": {
            "type": "rectangle",
            "to_world": t().rotate([1, 0, 0], -90).scale(20),
            "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.5}},
        },
        "white": {
            "type": "sphere",
            "center": [-0.75, 0.7, 0],
            "radius": 0.7,
            "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.8}},
        },
        "gold": {
            "type": "sphere",
            "center": [0.75, 0.7, 0],
            "radius": 0.7,
            "bsdf": {"type": "roughconductor", "material": "Au", "alpha": 0.1,
                     "distribution": "ggx"},
        },
    }


def mi_render(scene, spp, seed):
    img = mi.render(scene, spp=spp, seed=seed)
    return np.array(img, dtype=np.float64)[:, :, :3]


def luz_render(luz, toml, integrator, sampling, spp, seed, out):
    subprocess.run(
        [luz, "render", toml, "--spp", str(spp), "--seed", str(seed), "--threads", "2",
         "--sampler", "independent", "--integrator", integrator,
         "--light-sampling", f"envmap={sampling}",
         "--set", f"camera.resolution=[{W},{H}]", "-o", out],
        check=True, capture_output=True)
    return np.array(mi.Bitmap(out), dtype=np.float64)[:, :, :3]


def relmse(a, ref):
    return float(np.mean((a - ref) ** 2 / (ref ** 2 + EPS)))


def floor_of(half_a, half_b):
    """Noise floor of the mean of two half-references: relMSE(a, b)/4 (each half has twice
    the variance of the mean, and their difference four times)."""
    ref = 0.5 * (half_a + half_b)
    return float(np.mean((half_a - half_b) ** 2 / (ref ** 2 + EPS))) / 4.0


def ratio_ci(xs, ys):
    """Ratio of means mean(xs)/mean(ys) and its 95 % interval (delta method, log scale)."""
    mx, my = np.mean(xs), np.mean(ys)
    vx = np.var(xs, ddof=1) / len(xs) / mx ** 2
    vy = np.var(ys, ddof=1) / len(ys) / my ** 2
    r, se = mx / my, math.sqrt(vx + vy)
    return r, r * math.exp(-1.96 * se), r * math.exp(1.96 * se)


def measure(luz, name, integrator, sampling, spp, max_k, tmp):
    envmap = os.path.join(DATA, f"{name}.exr")
    toml = os.path.join(REPO, "benches", f"env_{name}.toml")
    scene = mi.load_dict(mitsuba_scene(envmap, integrator))
    mi_render(scene, 4, 0)  # warm-up
    ref_spp = spp * 256
    mh = [mi_render(scene, ref_spp // 2, 10_000 + k) for k in range(2)]
    mref, mfloor = 0.5 * (mh[0] + mh[1]), floor_of(*mh)
    lh = [luz_render(luz, toml, integrator, sampling, ref_spp // 2, 10_000 + k,
                     os.path.join(tmp, f"lref{k}.exr")) for k in range(2)]
    lref, lfloor = 0.5 * (lh[0] + lh[1]), floor_of(*lh)
    ml, mm, k = [], [], 0
    while True:
        target = max(8, 2 * k) if k else 8
        while k < target:
            ml.append(relmse(luz_render(luz, toml, integrator, sampling, spp, k,
                                        os.path.join(tmp, "l.exr")), lref) - lfloor)
            mm.append(relmse(mi_render(scene, spp, k), mref) - mfloor)
            k += 1
        r, lo, hi = ratio_ci(ml, mm)
        if (hi - lo) / 2 <= 0.1 * r or k >= max_k:
            break
    print(f"{name} {integrator} {spp} spp, luz {sampling}: relMSE luz {np.mean(ml):.3e}, "
          f"Mitsuba {np.mean(mm):.3e} (floors {lfloor:.1e}, {mfloor:.1e}); "
          f"luz ÷ Mitsuba {r:.3f} [{lo:.3f}, {hi:.3f}], K = {k}", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("luz", nargs="?", default=os.path.join(REPO, "target/release/luz"))
    ap.add_argument("--maps", default="sunset,forest")
    ap.add_argument("--integrators", default="path,direct")
    ap.add_argument("--sampling", default="importance")
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--max-k", type=int, default=64,
                    help="most seeds per renderer (heavy-tailed scenes need more for ±10 %%)")
    a = ap.parse_args()
    if not os.path.exists(os.path.join(DATA, "sunset.exr")):
        print("skipped: ../shared/data/envmaps absent")
        return
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.maps.split(","):
            for integ in a.integrators.split(","):
                for s in a.sampling.split(","):
                    measure(a.luz, name, integ, s, a.spp, a.max_k, tmp)


if __name__ == "__main__":
    sys.exit(main())
