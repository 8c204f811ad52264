#!/usr/bin/env python3
"""Writes the five faces of the open box of in.settle as ASCII STL meshes (metres).

The box is [-L/2, L/2]^2 x [0, H]; each face is two triangles with the normal pointing into the box.
usage: make_walls.py   (writes wall_*.stl next to this script)
"""
import os

L, H = 0.125, 0.6
h = L / 2
here = os.path.dirname(os.path.abspath(__file__))

faces = {
    "bottom": [(-h, -h, 0), (h, -h, 0), (h, h, 0), (-h, h, 0)],
    "xlo": [(-h, -h, 0), (-h, h, 0), (-h, h, H), (-h, -h, H)],
    "xhi": [(h, -h, 0), (h, -h, H), (h, h, H), (h, h, 0)],
    "ylo": [(-h, -h, 0), (-h, -h, H), (h, -h, H), (h, -h, 0)],
    "yhi": [(-h, h, 0), (h, h, 0), (h, h, H), (-h, h, H)],
}


def normal(a, b, c):
    u = [b[k] - a[k] for k in range(3)]
    v = [c[k] - a[k] for k in range(3)]
    n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    m = sum(x * x for x in n) ** 0.5
    return [x / m for x in n]


for name, (a, b, c, d) in faces.items():
    with open(os.path.join(here, f"wall_{name}.stl"), "w") as f:
        f.write(f"solid {name}\n")
        for tri in ((a, b, c), (a, c, d)):
            f.write("facet normal %.6f %.6f %.6f\n outer loop\n" % tuple(normal(*tri)))
            for p in tri:
                f.write("  vertex %.9f %.9f %.9f\n" % p)
            f.write(" endloop\nendfacet\n")
        f.write(f"endsolid {name}\n")
