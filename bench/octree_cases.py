#!/usr/bin/env python3
"""octree_cases: writes the scenes and the case lists (for bench/compare.py) of the octree
benchmarks of issue 14 (python3 stdlib only).

Suites:
  hall      bench/hall.py's hall at N = 10, 100, 1000, 10000: octree, grid 16^3, grid 64^3
  crowd     the same with hall.py's second mix (--mix crowd)
  dense     a dense real volume: the Houdini smoke (a NanoVDB grid in world units, voxel
            0.476) at density_scale 16, 64, 256, and scenes/smoke.json's smoke1 at 100 and
            400: octree, grid 16^3, grid 64^3
  persample smoke1 in its own index space, thin (density_scale 0.5), white environment,
            max_depth 64, no alpha: seconds per sample and RMSE against a reference
  regress   demo, smoke, fire, water_character and lamp_fog at a reduced size (with --ref-bin,
            references for RMSE: the same size, --ref-spp)

usage: octree_cases.py SUITE OUT_DIR [--data DIR] [--ref-bin HAZE] [--ref-spp N] [--n "10 100 1000 10000"]
                      [--new-only "new"]
  --data    folder with houdini.nvdb (the Houdini smoke converted with nanovdb_convert) and
            smoke1_zip.nvdb, for the dense and persample suites
  --ref-bin with it, renders the reference images the RMSE columns need (at --ref-spp, seed 1000003)
Writes OUT_DIR/SUITE.cases.json.
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
ACCELS = [("octree", {"render.accel": "octree"}),
          ("grid16", {"render.accel": "grid", "render.grid_resolution": 16}),
          ("grid64", {"render.accel": "grid", "render.grid_resolution": 64})]


def write(path, doc):
    with open(path, "w") as f:
        json.dump(doc, f, indent=1)
    return path


def hall(out, mix, ns):
    cases = []
    for n in ns:
        scene = os.path.join(out, "%s_%d.json" % (mix, n))
        subprocess.check_call([sys.executable, os.path.join(HERE, "hall.py"), str(n), scene, "--mix", mix,
                               "--spp", "8", "--size", "160x90"])
        for name, st in ACCELS:
            cases.append({"name": "%s%d/%s" % (mix, n, name), "scene": scene, "set": st,
                          "ref": os.path.join(out, "%s_%d.ref.exr" % (mix, n)), "refscene": scene})
    return cases


def houdini(path, scale):
    # the plume is 53 x 106 x 53 units, its index box from (-34, -13.1, -26.4)
    return {"format": "haze-1",
            "render": {"width": 96, "height": 160, "spp": 4, "max_depth": 16},
            "camera": {"type": "perspective", "fov": 40,
                       "transform": [{"look_at": {"eye": [-7.6, 39.8, 180], "target": [-7.6, 39.8, 0.25],
                                                  "up": [0, 1, 0]}}]},
            "lights": [{"name": "sun", "type": "distant", "direction": [-0.85, -0.4, -0.35],
                        "irradiance": [7.0, 6.4, 5.6], "angle": 0.53},
                       {"name": "sky", "type": "environment", "radiance": [0.12, 0.19, 0.34]}],
            "volumes": [{"name": "smoke", "density": {"type": "nanovdb", "file": path},
                         "density_scale": scale, "albedo": [0.85, 0.85, 0.85], "anisotropy": 0.3}]}


def dense(out, data, new_only):
    """new_only: the builds that alone render the octree cases (the previous build runs out of
    memory on them, or takes minutes to build: its figures are in the baseline section)"""
    cases = []
    for scale in (16, 64, 256):
        scene = write(os.path.join(out, "houdini_%d.json" % scale),
                      houdini(os.path.join(data, "houdini.nvdb"), scale))
        for name, st in ACCELS:
            c = {"name": "houdini%d/%s" % (scale, name), "scene": scene, "set": st}
            if name == "octree" and new_only:
                c["bins"] = new_only
            cases.append(c)
    for scale in (100, 400):
        for name, st in ACCELS:
            s = dict(st)
            s["volumes.0.density_scale"] = scale
            c = {"name": "smoke%d/%s" % (scale, name), "scene": os.path.join(ROOT, "scenes", "smoke.json"),
                 "set": s, "args": ["--resolution", "160x90", "--spp", "4"]}
            if name == "octree" and new_only:
                c["bins"] = new_only
            cases.append(c)
    return cases


def persample(out, data):
    doc = {"format": "haze-1",
           "render": {"width": 96, "height": 192, "spp": 8, "max_depth": 64, "alpha": False},
           "camera": {"type": "perspective", "fov": 40,
                      "transform": [{"look_at": {"eye": [56.5, 113, 437], "target": [56.5, 113, 57],
                                                 "up": [0, 1, 0]}}]},
           "lights": [{"name": "sky", "type": "environment", "radiance": [1, 1, 1]}],
           "volumes": [{"name": "smoke1", "density": {"type": "nanovdb", "file": os.path.join(data, "smoke1_zip.nvdb")},
                        "density_scale": 0.5, "albedo": [0.9, 0.9, 0.9], "anisotropy": 0.3}]}
    scene = write(os.path.join(out, "smoke1_thin.json"), doc)
    ref = os.path.join(out, "smoke1_thin.ref.exr")
    return [{"name": "smoke1/%s" % name, "scene": scene, "set": st, "ref": ref, "refscene": scene}
            for name, st in ACCELS]


def regress(out):
    sizes = {"demo": ("160x90", 8), "smoke": ("160x90", 8), "fire": ("160x120", 8),
             "water_character": ("160x90", 8), "lamp_fog": ("160x90", 16)}
    return [{"name": name, "scene": os.path.join(ROOT, "scenes", name + ".json"),
             "args": ["--resolution", size, "--spp", str(spp)], "ref": os.path.join(out, name + ".ref.exr"),
             "refscene": os.path.join(ROOT, "scenes", name + ".json"), "refargs": ["--resolution", size]}
            for name, (size, spp) in sizes.items()]


def main():
    ap = argparse.ArgumentParser(description="write the octree benchmark cases")
    ap.add_argument("suite", choices=["hall", "crowd", "dense", "persample", "regress"])
    ap.add_argument("out")
    ap.add_argument("--data", default=None)
    ap.add_argument("--ref-bin", default=None)
    ap.add_argument("--ref-spp", type=int, default=256)
    ap.add_argument("--n", default="10 100 1000 10000")
    ap.add_argument("--new-only", default=None, help="dense suite: the build names that alone render its octree cases")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    out = os.path.abspath(a.out)
    if a.suite in ("dense", "persample") and not a.data:
        ap.error("the %s suite needs --data" % a.suite)
    ns = [int(x) for x in a.n.split()]
    if a.suite in ("hall", "crowd"):
        cases = hall(out, a.suite if a.suite == "crowd" else "hall", ns)
    elif a.suite == "dense":
        cases = dense(out, os.path.abspath(a.data), a.new_only.split() if a.new_only else None)
    elif a.suite == "persample":
        cases = persample(out, os.path.abspath(a.data))
    else:
        cases = regress(out)
    if a.ref_bin:
        done = set()
        for c in cases:
            if "ref" in c and c["ref"] not in done:
                done.add(c["ref"])
                if not os.path.exists(c["ref"]):
                    print("reference %s at %d spp" % (c["ref"], a.ref_spp), file=sys.stderr)
                    if subprocess.call([a.ref_bin, "render", c["refscene"], "-o", c["ref"], "-q", "--seed", "1000003",
                                        "--spp", str(a.ref_spp), "--threads", "0", "--memory-limit", "4G"] +
                                       c.get("refargs", [])) != 0:
                        print("octree_cases: no reference %s (its render failed)" % c["ref"], file=sys.stderr)
    write(os.path.join(out, a.suite + ".cases.json"), cases)
    print(os.path.join(out, a.suite + ".cases.json"))


if __name__ == "__main__":
    main()
