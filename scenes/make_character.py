#!/usr/bin/env python3
"""make_character: writes scenes/data/character.obj, the glass body of the water character.

A closed surface of revolution (python3 stdlib only): a rounded base, a pear-shaped body, a
narrow neck and a round head, with smooth vertex normals. Counter-clockwise winding seen
from outside, so the normals point out. About 5k triangles: small enough to commit.

usage: make_character.py [OUT.obj]
"""
import math
import sys

# profile: (height y, radius r) from the bottom pole to the top pole: the widest of an
# ellipsoidal body, a short neck and a round head, so the silhouette reads as a figure
def radius(y):
    def ellipse(yc, ry, rr):
        u = (y - yc) / ry
        return rr * math.sqrt(1 - u * u) if abs(u) < 1 else 0.0
    body = ellipse(0.62, 0.62, 0.6)
    neck = 0.2 if 1.05 < y < 1.4 else 0.0
    head = ellipse(1.56, 0.34, 0.34)
    return max(body, neck, head)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "scenes/data/character.obj"
    y0, y1, rings, seg = 0.0, 1.90, 96, 56
    # rings spaced as 1 - cos, denser at the poles where the radius changes fastest
    prof = []
    for i in range(rings + 1):
        t = 0.5 - 0.5 * math.cos(math.pi * i / rings)
        y = y0 + (y1 - y0) * t
        prof.append((y, radius(y) if 0 < i < rings else 0.0))
    verts, norms = [], []
    for i, (y, r) in enumerate(prof):
        # the profile's normal: perpendicular to its tangent (dr, dy), pointing outward
        ya, ra = prof[max(i - 1, 0)]
        yb, rb = prof[min(i + 1, rings)]
        ty, tr = yb - ya, rb - ra
        ln = math.hypot(ty, tr) or 1.0
        ny, nr = -tr / ln, ty / ln
        if i == 0:
            ny, nr = -1.0, 0.0
        if i == rings:
            ny, nr = 1.0, 0.0
        for j in range(seg):
            a = 2 * math.pi * j / seg
            verts.append((r * math.cos(a), y, -r * math.sin(a)))
            norms.append((nr * math.cos(a), ny, -nr * math.sin(a)))
    faces = []
    for i in range(rings):
        for j in range(seg):
            a = i * seg + j
            b = i * seg + (j + 1) % seg
            c = (i + 1) * seg + (j + 1) % seg
            d = (i + 1) * seg + j
            faces.append((a, b, c))
            faces.append((a, c, d))
    with open(out, "w") as f:
        f.write("# water character body, made by scenes/make_character.py (CC0)\n")
        for v in verts:
            f.write("v %.5f %.5f %.5f\n" % v)
        for n in norms:
            f.write("vn %.5f %.5f %.5f\n" % n)
        for a, b, c in faces:
            if len({verts[a], verts[b], verts[c]}) < 3:
                continue  # the collapsed triangles at the poles
            f.write("f %d//%d %d//%d %d//%d\n" % (a + 1, a + 1, b + 1, b + 1, c + 1, c + 1))


if __name__ == "__main__":
    main()
