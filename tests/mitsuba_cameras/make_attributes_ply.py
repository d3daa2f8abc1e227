#!/usr/bin/env python3
"""Writes meshes/attributes.ply, the mesh of test_texture_mesh_attribute_path.xml (committed;
rerun only to change it).

An icosahedron subdivided once (80 triangles, 42 vertices on the unit sphere, with normals),
as ASCII PLY with vertex and face attributes in each of the forms Mitsuba 3.9.1's PLY loader
groups (`find_other_fields`, src/shapes/ply.h):

* vertex `red green blue` as uchar -> `vertex_color` (3 channels; Mitsuba keeps the integers
  0..255 as they are, so the scene scales them);
* vertex `w_x` -> `vertex_w` (1 channel);
* face `r g b` as float -> `face_color`;
* face `w_1` -> `face_w`.

Every attribute exists in both kinds, so the planted defect (vertex_ and face_ swapped in
every mesh_attribute name) still loads. The values are random (fixed seed).
"""

import math
import os
import random

HERE = os.path.dirname(os.path.abspath(__file__))


def icosphere():
    t = (1 + math.sqrt(5)) / 2
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
             (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
             (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    norm = lambda v: tuple(c / math.sqrt(sum(x * x for x in v)) for c in v)
    verts = [norm(v) for v in verts]
    mid = {}

    def middle(a, b):
        key = (min(a, b), max(a, b))
        if key not in mid:
            verts.append(norm(tuple((verts[a][k] + verts[b][k]) / 2 for k in range(3))))
            mid[key] = len(verts) - 1
        return mid[key]

    out = []
    for a, b, c in faces:
        ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
        out += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
    return verts, out


def main():
    rng = random.Random(17)
    verts, faces = icosphere()
    lines = [
        "ply", "format ascii 1.0",
        "comment written by tests/mitsuba_cameras/make_attributes_ply.py",
        f"element vertex {len(verts)}",
        *[f"property float {n}" for n in ("x", "y", "z", "nx", "ny", "nz")],
        *[f"property uchar {n}" for n in ("red", "green", "blue")],
        "property float w_x",
        f"element face {len(faces)}",
        "property list uchar int vertex_indices",
        *[f"property float {n}" for n in ("r", "g", "b")],
        "property float w_1",
        "end_header",
    ]
    for v in verts:
        rgb = [rng.randrange(256) for _ in range(3)]
        w = round(rng.uniform(0.2, 0.8), 4)
        lines.append(" ".join(f"{c:.6f}" for c in v + v) + " " + " ".join(map(str, rgb)) + f" {w}")
    for f in faces:
        rgb = [round(rng.uniform(0.05, 0.95), 4) for _ in range(3)]
        w = round(rng.uniform(0.05, 0.95), 4)
        lines.append(f"3 {f[0]} {f[1]} {f[2]} " + " ".join(map(str, rgb)) + f" {w}")
    path = os.path.join(HERE, "meshes", "attributes.ply")
    with open(path, "w") as out:
        out.write("\n".join(lines) + "\n")
    print(f"{path}: {len(verts)} vertices, {len(faces)} faces")


if __name__ == "__main__":
    main()
