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
`refs/<name>_ref_rgb_var.exr`. The same files go to `tests/mitsuba_cameras/refs/`, which is
committed (716 KB for the 28 scenes), with a MANIFEST of what each was rendered from: the
FNV-1a 64 digest of the scene's XML and of the support files (`fragments/`, `meshes/`,
`textures/`). The tests copy the scenes and these references into `target/mitsuba_cameras`
(see `tests/common/camera_refs.rs`) and fail on a scene whose digests no longer match, so a
changed scene needs its reference made again (`--only NAME` for one). Then `luz mitsuba-test
target/mitsuba_cameras` (or `cargo test --test mitsuba_cameras`) compares luz with them.
Rendering all 28 takes about 6 minutes on 2 cores.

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


SUPPORT = ("fragments", "meshes", "textures")
COMMITTED = os.path.join(HERE, "refs")


def fnv1a64(data, h=0xCBF29CE484222325):
    """FNV-1a, 64 bits (tests/common/camera_refs.rs computes the same)."""
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def support_digest():
    """One digest of every support file: its path below HERE, a NUL, its bytes, a NUL; in
    sorted path order."""
    h, files = 0xCBF29CE484222325, []
    for sub in SUPPORT:
        for d, _, fs in os.walk(os.path.join(HERE, sub)):
            files += [os.path.relpath(os.path.join(d, f), HERE).replace(os.sep, "/") for f in fs]
    for rel in sorted(files):
        with open(os.path.join(HERE, rel), "rb") as f:
            h = fnv1a64(rel.encode() + b"\0" + f.read() + b"\0", h)
    return h


def write_manifest(done):
    """MANIFEST lines `<scene.xml> <xml digest> <support digest>` (hex), kept for scenes not
    made this run."""
    path = os.path.join(COMMITTED, "MANIFEST")
    lines = {}
    if os.path.exists(path):
        for line in open(path):
            if line.strip() and not line.startswith("#"):
                lines[line.split()[0]] = line.strip()
    lines.update(done)
    with open(path, "w") as f:
        f.write("# Made by tests/mitsuba_cameras/make_refs.py (Mitsuba " + mi.__version__ + "):"
                " scene, FNV-1a 64 of its XML, of the support files.\n")
        for k in sorted(lines):
            f.write(lines[k] + "\n")


def copy_scenes(dest):
    os.makedirs(dest, exist_ok=True)
    for sub in SUPPORT:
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
    os.makedirs(COMMITTED, exist_ok=True)
    support, done = support_digest(), {}
    for name in copy_scenes(dest):
        if args.only not in name:
            continue
        t = time.time()
        mi.set_variant(args.filter_variant if "rfilter" in name else args.variant)
        scene = mi.load_file(os.path.join(dest, name), spp=args.pass_spp)
        img, var = render_moments(scene, args.spp, args.pass_spp)
        base = name[: -len(".xml")].rsplit("_", 1)[0]
        for d in (refs, COMMITTED):
            xyz_to_rgb_bmp(img).write(os.path.join(d, base + "_ref_rgb.exr"))
            xyz_to_rgb_bmp(var).write(os.path.join(d, base + "_ref_rgb_var.exr"))
        with open(os.path.join(HERE, name), "rb") as f:
            done[name] = f"{name} {fnv1a64(f.read()):016x} {support:016x}"
        write_manifest(done)
        print(f"{name}: {mi.variant()}, {args.spp} spp, {time.time() - t:.1f} s -> {refs}/{base}_ref_rgb*.exr")


if __name__ == "__main__":
    main()
