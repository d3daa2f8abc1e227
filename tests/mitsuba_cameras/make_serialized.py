#!/usr/bin/env python3
"""Writes meshes/shapes.serialized, the Mitsuba `.serialized` file of
test_shape_serialized_path.xml (committed; rerun only to change it).

Two meshes in Mitsuba's version-4 layout (`serialized.cpp`): mesh 0, a coarse UV sphere in
double precision with texture coordinates and vertex colours but no normals (Mitsuba then
computes them); mesh 1, a curved strip (a third of a tube) in single precision with normals
and texture coordinates. Then the end-of-file dictionary of offsets and the count.
"""

import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def sphere(nu=10, nv=6):
    """One vertex per pole (fans of triangles there, no degenerate faces: with them Mitsuba's
    FMA cross products give slivers of rounding noise, and its computed normals NaNs), rings
    with the seam vertex doubled for the texture."""
    pos, uv, col, faces = [(0.0, 1.0, 0.0)], [(0.5, 0.0)], [(0.5, 0.25, 0.125)], []
    for j in range(1, nv):
        theta = math.pi * j / nv
        for i in range(nu + 1):
            phi = 2 * math.pi * i / nu
            pos.append((math.sin(theta) * math.cos(phi), math.cos(theta), math.sin(theta) * math.sin(phi)))
            uv.append((i / nu, j / nv))
            col.append((0.5, 0.25, 0.125))
    pos.append((0.0, -1.0, 0.0))
    uv.append((0.5, 1.0))
    col.append((0.5, 0.25, 0.125))
    ring = lambda j, i: 1 + (j - 1) * (nu + 1) + i
    bottom = len(pos) - 1
    for i in range(nu):
        faces.append((0, ring(1, i + 1), ring(1, i)))
        faces.append((ring(nv - 1, i), ring(nv - 1, i + 1), bottom))
    for j in range(1, nv - 1):
        for i in range(nu):
            a, b = ring(j, i), ring(j, i + 1)
            c, d = ring(j + 1, i), ring(j + 1, i + 1)
            faces += [(a, b, d), (a, d, c)]
    return pos, None, uv, col, faces


def strip(n=6):
    pos, nor, uv, faces = [], [], [], []
    for i in range(n + 1):
        phi = -math.pi / 3 + (2 * math.pi / 3) * i / n
        for k in range(2):
            pos.append((math.sin(phi), k * 1.0 - 0.5, math.cos(phi)))
            nor.append((math.sin(phi), 0.0, math.cos(phi)))
            uv.append((i / n, float(k)))
    for i in range(n):
        a = 2 * i
        faces += [(a, a + 2, a + 3), (a, a + 3, a + 1)]
    return pos, nor, uv, None, faces


def mesh_bytes(name, mesh, double):
    pos, nor, uv, col, faces = mesh
    flags = (1 if nor else 0) | (2 if uv else 0) | (8 if col else 0) | (0x2000 if double else 0x1000)
    fmt = "<d" if double else "<f"
    body = struct.pack("<I", flags) + name.encode() + b"\0"
    body += struct.pack("<QQ", len(pos), len(faces))
    for arr in (pos, nor, uv, col):
        if arr:
            body += b"".join(struct.pack(fmt, c) for v in arr for c in v)
    body += b"".join(struct.pack("<I", i) for f in faces for i in f)
    return struct.pack("<HH", 0x041C, 4) + zlib.compress(body)


def main():
    out, offsets = b"", []
    for name, mesh, double in (("sphere", sphere(), True), ("strip", strip(), False)):
        offsets.append(len(out))
        out += mesh_bytes(name, mesh, double)
    out += b"".join(struct.pack("<Q", o) for o in offsets) + struct.pack("<I", len(offsets))
    path = os.path.join(HERE, "meshes", "shapes.serialized")
    with open(path, "wb") as f:
        f.write(out)
    print(f"wrote {path} ({len(out)} bytes)")


if __name__ == "__main__":
    main()
