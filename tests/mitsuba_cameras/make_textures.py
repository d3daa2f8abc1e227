#!/usr/bin/env python3
"""Writes the 8-bit RGB PNGs of tests/mitsuba_cameras/textures that the normal-map and
bump-map camera scenes read (committed; rerun only to change them):

- bumps_height.png: h(u, v) = 0.5 + 0.25 sin(4πu) sin(4πv), grey;
- bumps_normal.png: the tangent-space normal of that relief, normalize(−a ∂h/∂u,
  −a ∂h/∂v, 1) with a = 0.15, encoded as (n + 1) / 2 (use it with raw = true).

Pixel (x, y) samples (u, v) = ((x + ½)/W, (y + ½)/H), row 0 first. Pure Python, no
dependencies: python3 tests/mitsuba_cameras/make_textures.py
"""

import math
import os
import struct
import zlib

W = H = 64
HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "textures")


def png(path, rows):
    """An 8-bit RGB PNG of `rows` (lists of (r, g, b) in [0, 1])."""
    def chunk(tag, data):
        c = struct.pack(">I", len(data)) + tag + data
        return c + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    raw = b"".join(
        b"\0" + bytes(min(255, max(0, round(v * 255))) for px in row for v in px)
        for row in rows
    )
    head = struct.pack(">IIBBBBB", len(rows[0]), len(rows), 8, 2, 0, 0, 0)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", head)
                + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def height(u, v):
    return 0.5 + 0.25 * math.sin(4 * math.pi * u) * math.sin(4 * math.pi * v)


def normal(u, v, a=0.15):
    du = 0.25 * 4 * math.pi * math.cos(4 * math.pi * u) * math.sin(4 * math.pi * v)
    dv = 0.25 * 4 * math.pi * math.sin(4 * math.pi * u) * math.cos(4 * math.pi * v)
    n = (-a * du, -a * dv, 1.0)
    k = 1.0 / math.sqrt(sum(c * c for c in n))
    return tuple((c * k + 1.0) / 2.0 for c in n)


def main():
    uv = [[((x + 0.5) / W, (y + 0.5) / H) for x in range(W)] for y in range(H)]
    png(os.path.join(HERE, "bumps_height.png"),
        [[(height(u, v),) * 3 for u, v in row] for row in uv])
    png(os.path.join(HERE, "bumps_normal.png"), [[normal(u, v) for u, v in row] for row in uv])


if __name__ == "__main__":
    main()
