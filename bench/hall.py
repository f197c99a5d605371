#!/usr/bin/env python3
"""hall: writes a "hall of everything" benchmark scene of N volumes (python3 stdlib only).

Noise clouds and spheres (hard and soft) of many sizes, clustered so that many overlap and
most of the frame stays empty or thin. Sizes shrink as N^(-1/3), so that the summed volume,
the optical depth a ray crosses and the screen coverage stay about the same for every N:
the renders of N = 10 and N = 10000 differ in structure, not in how much there is to see.
The same seed gives the same scene.

Two mixes: "hall" (the default: 8 clusters, half noise clouds and half spheres, sizes over a
factor 8) and "crowd" (a second generator with another mix: 4 tighter clusters, so that far
more volumes overlap; sizes over a factor 32; 70% noise clouds of 2 to 4 octaves, 20% soft
spheres, 10% constant boxes).

usage: hall.py N OUT.json [--mix hall|crowd] [--accel octree|grid|none] [--grid-resolution R]
                          [--spp S] [--size WxH] [--seed K] [--max-depth D] [--threshold T|auto]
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


def crowd(n, seed):
    rnd = random.Random(seed + 7919)
    clusters = [(rnd.uniform(-7, 7), rnd.uniform(2, 6), rnd.uniform(-22, -6)) for _ in range(4)]
    base = 2.4 * (10.0 / n) ** (1.0 / 3.0)
    out = []
    for i in range(n):
        if rnd.random() < 0.9:
            cx, cy, cz = rnd.choice(clusters)
            s = 1.6
            c = [rnd.gauss(cx, s), rnd.gauss(cy, s * 0.6), rnd.gauss(cz, s)]
        else:
            c = [rnd.uniform(-12, 12), rnd.uniform(0, 8), rnd.uniform(-30, 0)]
        r = base * 2.0 ** rnd.uniform(-2.5, 2.5)  # a factor 32 from smallest to largest
        v = {"name": "c%05d" % i, "albedo": [0.8, 0.82, 0.85],
             "anisotropy": round(rnd.uniform(-0.1, 0.7), 3)}
        kind = rnd.random()
        if kind < 0.7:
            h = [round(r * rnd.uniform(0.6, 1.4), 4) for _ in range(3)]
            v["density"] = {"type": "noise", "bounds": [[-h[0], -h[1], -h[2]], h],
                            "frequency": round(rnd.uniform(1.0, 2.5) / r, 4), "octaves": rnd.randint(2, 4),
                            "seed": 5000 + i, "coverage": round(rnd.uniform(0.4, 0.75), 3),
                            "sharpness": round(rnd.uniform(1.5, 6), 3)}
            v["density_scale"] = round(rnd.uniform(0.3, 2.5), 3)
        elif kind < 0.9:
            v["density"] = {"type": "sphere", "value": 1.0, "radius": round(r, 4),
                            "falloff": round(r * rnd.uniform(0.4, 1.0), 4)}
            v["density_scale"] = round(rnd.uniform(0.3, 1.5), 3)
        else:
            h = [round(r * rnd.uniform(0.4, 1.0), 4) for _ in range(3)]
            v["density"] = {"type": "constant", "value": 1.0, "bounds": [[-h[0], -h[1], -h[2]], h]}
            v["density_scale"] = round(rnd.uniform(0.1, 0.6), 3)
        v["transform"] = [{"rotate": [round(rnd.uniform(0, 360), 2), rnd.uniform(-1, 1), 1, rnd.uniform(-1, 1)]},
                          {"translate": [round(x, 4) for x in c]}]
        out.append(v)
    return out


def main():
    ap = argparse.ArgumentParser(description="write a hall benchmark scene")
    ap.add_argument("n", type=int)
    ap.add_argument("out")
    ap.add_argument("--mix", default="hall", choices=["hall", "crowd"])
    ap.add_argument("--accel", default="octree", choices=["octree", "grid", "none"])
    ap.add_argument("--grid-resolution", type=int, default=16)
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--size", default="160x90")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-depth", type=int, default=6)
    ap.add_argument("--threshold", default=None, help="render.octree.threshold: T or auto (default: the build's)")
    a = ap.parse_args()
    w, h = (int(x) for x in a.size.split("x"))
    scene = {
        "format": "haze-1",
        "render": {"width": w, "height": h, "spp": a.spp, "max_depth": a.max_depth, "seed": 0,
                   "accel": a.accel, "grid_resolution": a.grid_resolution, "alpha": True},
        "camera": {"type": "perspective", "fov": 55,
                   "transform": [{"look_at": {"eye": [0, 4, 10], "target": [0, 3.5, -15], "up": [0, 1, 0]}}]},
        "lights": [{"type": "distant", "name": "key", "direction": [0.3, -1, -0.4], "irradiance": [3, 2.9, 2.7]},
                   {"type": "environment", "name": "sky", "radiance": [0.08, 0.1, 0.14]}],
        "volumes": volumes(a.n, a.seed) if a.mix == "hall" else crowd(a.n, a.seed),
    }
    if a.threshold is not None:
        scene["render"]["octree"] = {"threshold": a.threshold if a.threshold == "auto" else float(a.threshold)}
    with open(a.out, "w") as f:
        json.dump(scene, f, indent=None, separators=(",", ":"))
        f.write("\n")


if __name__ == "__main__":
    main()
