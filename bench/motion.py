#!/usr/bin/env python3
"""motion: writes a transformation-motion-blur benchmark scene (python3 stdlib only).

Two scenes, both with a shutter of [0, 1]:
  swarm     N small volumes (noise clouds and soft spheres) flying fast in all directions,
            each crossing several times its own size while the shutter is open and turning
            as it goes, before a static camera; most of the frame's nodes are occupied for
            a short part of the shutter only, which the octree's time spans exploit.
  tracking  a camera tracking a character made of M blobs (a body, head and limbs) that
            runs across the set: character and camera translate together by 12 units over
            the shutter, the limbs swing about the body, and a few static clouds stand
            behind. In world space the character is a long streak; in camera space it stays
            about where it is in the frame.
The same seed gives the same scene.

usage: motion.py {swarm,tracking} OUT.json [--n N] [--space world|camera]
                 [--spans on|off] [--spp S] [--size WxH] [--seed K] [--threshold T]
"""
import argparse
import json
import math
import random


def r4(x):
    return round(x, 4)


def noise_cloud(rnd, r, i, scale):
    h = [r4(r * rnd.uniform(0.7, 1.3)) for _ in range(3)]
    return {"density": {"type": "noise", "bounds": [[-h[0], -h[1], -h[2]], h],
                        "frequency": r4(1.5 / r), "octaves": 3, "seed": i,
                        "coverage": r4(rnd.uniform(0.5, 0.8)), "sharpness": r4(rnd.uniform(2, 4))},
            "density_scale": r4(scale)}


def soft_sphere(r, scale):
    return {"density": {"type": "sphere", "value": 1.0, "radius": r4(r), "falloff": r4(0.6 * r)},
            "density_scale": r4(scale)}


def swarm(n, seed):
    rnd = random.Random(seed)
    base = 0.35 * (400.0 / n) ** (1.0 / 3.0)  # the summed volume stays about the same for every N
    vols = []
    for i in range(n):
        r = base * 2.0 ** rnd.uniform(-1, 1)
        v = noise_cloud(rnd, r, i, rnd.uniform(1, 3)) if rnd.random() < 0.5 else soft_sphere(r, rnd.uniform(1, 3))
        v["name"] = "s%05d" % i
        v["albedo"] = [0.85, 0.85, 0.85]
        c = [rnd.uniform(-8, 8), rnd.uniform(-4, 4), rnd.uniform(-6, 2)]
        # fast: 4 to 10 radii over the shutter, in a random direction, turning up to 120°
        phi, z = rnd.uniform(0, 2 * math.pi), rnd.uniform(-1, 1)
        d = [math.sqrt(1 - z * z) * math.cos(phi), math.sqrt(1 - z * z) * math.sin(phi), z]
        travel = r * rnd.uniform(4, 10)
        axis = [r4(rnd.uniform(-1, 1)), 1, r4(rnd.uniform(-1, 1))]
        a0 = rnd.uniform(0, 360)
        v["motion"] = [
            {"time": 0, "transform": [{"rotate": [r4(a0), *axis]},
                                      {"translate": [r4(c[k] - 0.5 * travel * d[k]) for k in range(3)]}]},
            {"time": 1, "transform": [{"rotate": [r4(a0 + rnd.uniform(-120, 120)), *axis]},
                                      {"translate": [r4(c[k] + 0.5 * travel * d[k]) for k in range(3)]}]}]
        vols.append(v)
    camera = {"fov": 50, "transform": [{"look_at": {"eye": [0, 0, 12], "target": [0, 0, -2]}}]}
    return camera, vols


def tracking(m, seed):
    rnd = random.Random(seed)
    run = 12.0  # units the character and camera cover over the shutter
    vols = []
    # the character's parts in its own frame: (centre, radius) of a body, a head, four limbs
    parts = [((0, 1.0, 0), 0.55), ((0, 1.9, 0), 0.35), ((0.35, 0.35, 0), 0.3), ((-0.35, 0.35, 0), 0.3),
             ((0.7, 1.2, 0), 0.25), ((-0.7, 1.2, 0), 0.25)]
    for i in range(m):
        k = i % len(parts)
        (px, py, pz), pr = parts[k]
        r = pr * rnd.uniform(0.4, 0.8)
        off = [px + rnd.gauss(0, pr * 0.5), py + rnd.gauss(0, pr * 0.5), pz + rnd.gauss(0, pr * 0.5)]
        v = noise_cloud(rnd, r, i, rnd.uniform(2, 5)) if rnd.random() < 0.6 else soft_sphere(r, rnd.uniform(2, 5))
        v["name"] = "c%04d" % i
        v["albedo"] = [0.9, 0.6, 0.3]
        # limbs (parts 2..5) swing by up to 40° about the body; the body bobs
        swing = 40.0 * (1 if k % 2 else -1) if k >= 2 else 0.0
        samples = []
        for j, t in enumerate((0.0, 0.5, 1.0)):
            ang = swing * (1 if j == 1 else -1) * 0.5
            x = -run / 2 + run * t
            bob = 0.15 * (1 if j == 1 else 0)
            samples.append({"time": t, "transform": [
                {"translate": [r4(o) for o in off]},
                {"rotate": [r4(ang), 0, 0, 1]},
                {"translate": [r4(x), r4(bob), 0]}]})
        v["motion"] = samples
        vols.append(v)
    for i in range(8):  # static clouds behind the run
        r = rnd.uniform(0.8, 1.6)
        v = noise_cloud(rnd, r, 1000 + i, rnd.uniform(0.3, 1.0))
        v["name"] = "b%d" % i
        v["transform"] = [{"translate": [r4(rnd.uniform(-9, 9)), r4(rnd.uniform(0, 3)), r4(rnd.uniform(-8, -4))]}]
        vols.append(v)
    camera = {"fov": 35, "motion": [
        {"time": 0, "transform": [{"look_at": {"eye": [-run / 2, 1.2, 6], "target": [-run / 2, 1.0, 0]}}]},
        {"time": 1, "transform": [{"look_at": {"eye": [run / 2, 1.2, 6], "target": [run / 2, 1.0, 0]}}]}]}
    return camera, vols


def main():
    ap = argparse.ArgumentParser(description="write a motion blur benchmark scene")
    ap.add_argument("kind", choices=["swarm", "tracking"])
    ap.add_argument("out")
    ap.add_argument("--n", type=int, default=0, help="volumes (swarm: 400, tracking: 60 in the character)")
    ap.add_argument("--space", default="world", choices=["world", "camera"])
    ap.add_argument("--spans", default="on", choices=["on", "off"])
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--size", default="160x90")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threshold", type=float, default=1.442)
    a = ap.parse_args()
    w, h = (int(x) for x in a.size.split("x"))
    if a.kind == "swarm":
        camera, vols = swarm(a.n or 400, a.seed)
    else:
        camera, vols = tracking(a.n or 60, a.seed)
    camera["shutter"] = [0, 1]
    scene = {
        "format": "haze-1",
        "render": {"width": w, "height": h, "spp": a.spp, "seed": 0, "max_depth": 8,
                   "octree": {"threshold": a.threshold, "space": a.space, "time_spans": a.spans == "on"}},
        "camera": camera,
        "lights": [{"type": "distant", "direction": [-0.4, -1, -0.5], "irradiance": [3, 3, 3]},
                   {"type": "environment", "radiance": [0.15, 0.18, 0.25]}],
        "volumes": vols,
    }
    with open(a.out, "w") as f:
        json.dump(scene, f, indent=1)


if __name__ == "__main__":
    main()
