#!/usr/bin/env python3
"""References for the camera scenes of tests/mitsuba_cameras, made by Mitsuba 3.9.1.

Usage (from the checkout's root):

    /work/mi-venv/bin/python tests/mitsuba_cameras/make_refs.py [--spp 32768] [--threads 2]

Copies the scenes (and their fragments and meshes) to
target/mitsuba_cameras/tests/scenes/cameras/ and renders each `test_*.xml` there with its
`moment` integrator, exactly as Mitsuba's `src/render/tests/test_renders.py` makes its
references (`render_ref_images`: `develop=False`, the film's bitmap, the moment AOVs as mean
and m2 − mean², written as RGB from XYZ), except that the samples are rendered in passes of
`--pass-spp` (seeds 0, 1, ...) whose moments are averaged in f64 (see `render_moments`), into `refs/<name>_ref_rgb.exr` and
`refs/<name>_ref_rgb_var.exr`. Then `luz mitsuba-test target/mitsuba_cameras` (or
`cargo test --test mitsuba_cameras`) compares luz with them. Nothing here is committed.

Use at least 2 threads: with 1, Mitsuba's EXR output deadlocks.
"""

import argparse
import os
import shutil
import sys
import time

import drjit as dr
import mitsuba as mi
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def bitmap_moments(bmp):
    """The moment integrator's first and second moments (XYZ), as test_renders.py's
    bitmap_extract reads them."""
    split = bmp.split()
    if len(split) == 1:
        raise RuntimeError("no moment AOVs: wrap the integrator in a `moment` integrator")
    return (np.array(split[1][1], dtype=np.float64), np.array(split[2][1], dtype=np.float64))


def render_moments(scene, spp, pass_spp):
    """Mean and variance over `spp` samples, rendered in passes of `pass_spp` (seeds 0, 1, ...)
    and averaged in f64. One render of 32768 spp sums each pixel in f32, whose rounding
    biases a bright constant pixel by up to ~3e-4 (a directly seen emitter of radiance 12:
    Z 9.0284 instead of 9.0258), far beyond the z-test's variance floor of 1e-4."""
    passes = max(1, spp // pass_spp)
    m1 = m2 = 0.0
    for seed in range(passes):
        scene.integrator().render(scene, seed=seed, spp=pass_spp, develop=False)
        a, b = bitmap_moments(scene.sensors()[0].film().bitmap(raw=False))
        m1, m2 = m1 + a / passes, m2 + b / passes
    return m1.astype(np.float32), (m2 - m1 * m1).astype(np.float32)


def xyz_to_rgb_bmp(arr):
    """test_renders.py's xyz_to_rgb_bmp."""
    xyz_bmp = mi.Bitmap(arr, mi.Bitmap.PixelFormat.XYZ)
    return xyz_bmp.convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32, False)


def copy_scenes(dest):
    os.makedirs(dest, exist_ok=True)
    for sub in ("fragments", "meshes", "textures"):
        shutil.copytree(os.path.join(HERE, sub), os.path.join(dest, sub), dirs_exist_ok=True)
    names = sorted(f for f in os.listdir(HERE) if f.startswith("test_") and f.endswith(".xml"))
    for f in names:
        shutil.copy(os.path.join(HERE, f), os.path.join(dest, f))
    return names


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spp", type=int, default=32768, help="samples per pixel (>= 32000)")
    ap.add_argument("--threads", type=int, default=2, help="threads (>= 2)")
    ap.add_argument("--pass-spp", type=int, default=256, help="samples per pass (f64 average)")
    ap.add_argument("--variant", default="scalar_rgb")
    ap.add_argument(
        "--filter-variant",
        default="llvm_ad_rgb",
        help="variant for the rfilter scenes: Mitsuba's scalar variants splat with a 31-step "
        "discretised filter, its JIT variants (and luz) with the filter itself; "
        "llvm_ad_rgb needs Debian's libllvm19 (LLVM 15 aborts on `path`)",
    )
    ap.add_argument("--out", default="target/mitsuba_cameras")
    ap.add_argument("--only", default="", help="only scenes whose file name contains this")
    args = ap.parse_args()
    if args.spp < 32000 or args.threads < 2:
        sys.exit("need --spp >= 32000 and --threads >= 2")
    dr.set_thread_count(args.threads)
    dest = os.path.join(args.out, "tests", "scenes", "cameras")
    refs = os.path.join(dest, "refs")
    os.makedirs(refs, exist_ok=True)
    for name in copy_scenes(dest):
        if args.only not in name:
            continue
        t = time.time()
        mi.set_variant(args.filter_variant if "rfilter" in name else args.variant)
        scene = mi.load_file(os.path.join(dest, name), spp=args.pass_spp)
        img, var = render_moments(scene, args.spp, args.pass_spp)
        base = name[: -len(".xml")].rsplit("_", 1)[0]
        xyz_to_rgb_bmp(img).write(os.path.join(refs, base + "_ref_rgb.exr"))
        xyz_to_rgb_bmp(var).write(os.path.join(refs, base + "_ref_rgb_var.exr"))
        print(f"{name}: {mi.variant()}, {args.spp} spp, {time.time() - t:.1f} s -> {refs}/{base}_ref_rgb*.exr")


if __name__ == "__main__":
    main()
