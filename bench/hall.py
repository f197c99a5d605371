#!/usr/bin/env python3
"""hall: writes a "hall of everything" benchmark scene of N volumes (python3 stdlib only).

Noise clouds and spheres (hard and soft) of many sizes, clustered so that many overlap and
most of the frame stays empty or thin. Sizes shrink as N^(-1/3), so that the summed volume,
the optical depth a ray crosses and the screen coverage stay about the same for every N:
the renders of N = 10 and N = 10000 differ in structure, not in how much there is to see.
The same seed gives the same scene.

usage: hall.py N OUT.json [--accel octree|grid|none] [--grid-resolution R] [--spp S]
                          [--size WxH] [--seed K] [--max-depth D] [--threshold T]
"""
import argparse
import json
import math
import random


def volumes(n, seed):
    rnd = random.Random(seed)
    # the hall: x in [-12, 12], y in [0, 8], z in [-30, 0], looked into from z = +10
    clusters = [(rnd.uniform(-9, 9), rnd.uniform(1.5, 6.5), rnd.uniform(-26, -4)) for _ in range(8)]
    base = 3.0 * (10.0 / n) ** (1.0 / 3.0)  # N * r^3 stays constant
    out = []
    for i in range(n):
        if rnd.random() < 0.8:
            cx, cy, cz = rnd.choice(clusters)
            s = 2.5
            c = [rnd.gauss(cx, s), rnd.gauss(cy, s * 0.5), rnd.gauss(cz, s)]
        else:
            c = [rnd.uniform(-12, 12), rnd.uniform(0, 8), rnd.uniform(-30, 0)]
        r = base * 2.0 ** rnd.uniform(-1.5, 1.5)  # many sizes: a factor 8 from smallest to largest
        v = {"name": "v%05d" % i, "albedo": [0.85, 0.85, 0.85],
             "anisotropy": round(rnd.uniform(-0.2, 0.6), 3)}
        kind = rnd.random()
        if kind < 0.5:
            h = [round(r * rnd.uniform(0.7, 1.3), 4) for _ in range(3)]
            v["density"] = {"type": "noise", "bounds": [[-h[0], -h[1], -h[2]], h],
                            "frequency": round(1.5 / r, 4), "octaves": 3, "seed": i,
                            "coverage": round(rnd.uniform(0.45, 0.8), 3),
                            "sharpness": round(rnd.uniform(2, 5), 3)}
            v["density_scale"] = round(rnd.uniform(0.5, 3.0), 3)
        else:
            falloff = 0 if kind < 0.7 else round(r * rnd.uniform(0.3, 1.0), 4)
            v["density"] = {"type": "sphere", "value": 1.0, "radius": round(r, 4), "falloff": falloff}
            v["density_scale"] = round(rnd.uniform(0.3, 2.0), 3)
        v["transform"] = [{"rotate": [round(rnd.uniform(0, 360), 2), rnd.uniform(-1, 1), 1, rnd.uniform(-1, 1)]},
                          {"translate": [round(x, 4) for x in c]}]
        out.append(v)
    return out


def main():
    ap = argparse.ArgumentParser(description="write a hall benchmark scene")
    ap.add_argument("n", type=int)
    ap.add_argument("out")
    ap.add_argument("--accel", default="octree", choices=["octree", "grid", "none"])
    ap.add_argument("--grid-resolution", type=int, default=16)
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--size", default="160x90")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-depth", type=int, default=6)
    ap.add_argument("--threshold", type=float, default=1.442, help="render.octree.threshold T")
    a = ap.parse_args()
    w, h = (int(x) for x in a.size.split("x"))
    scene = {
        "format": "haze-1",
        "render": {"width": w, "height": h, "spp": a.spp, "max_depth": a.max_depth, "seed": 0,
                   "accel": a.accel, "grid_resolution": a.grid_resolution, "alpha": True,
                   "octree": {"threshold": a.threshold}},
        "camera": {"type": "perspective", "fov": 55,
                   "transform": [{"look_at": {"eye": [0, 4, 10], "target": [0, 3.5, -15], "up": [0, 1, 0]}}]},
        "lights": [{"type": "distant", "name": "key", "direction": [0.3, -1, -0.4], "irradiance": [3, 2.9, 2.7]},
                   {"type": "environment", "name": "sky", "radiance": [0.08, 0.1, 0.14]}],
        "volumes": volumes(a.n, a.seed),
    }
    with open(a.out, "w") as f:
        json.dump(scene, f, indent=None, separators=(",", ":"))
        f.write("\n")


if __name__ == "__main__":
    main()
