#!/usr/bin/env python3
"""compare: renders the same cases with several haze builds, side by side (python3 stdlib only).

Every round renders every case with every build, one after the other (interleaved, so that
load from other work on a shared machine falls on all of them alike); a case's seconds are
the best of the rounds. Counts (rays, density evaluations, segments, collisions; per ray
class where the build writes them) come from `haze render --stats`, which are the same in
every round for a build (the image is a pure function of scene and seed); tree facts from
`haze info --json`. With a reference image per case, RMSE against it.

usage: compare.py CASES.json --bin NAME=HAZE [--bin NAME=HAZE ...] [--rounds 3]
                  [--threads 1] [--memory-limit 4G] [--out DIR] [--table OUT.md] [--json OUT.jsonl]

CASES.json is a list of cases:
  {"name": "hall1000/grid16",           a label
   "scene": "path/to/scene.json",       relative "file" and "map" paths in it are resolved
   "set": {"render.accel": "grid"},     JSON paths set in a copy of the scene (optional)
   "args": ["--spp", "8"],              more haze render arguments (optional)
   "ref": "ref.exr",                    a reference image for RMSE (optional)
   "env": {"NAME": "value"},            environment of the render (optional)
   "bins": ["new"]}                     only these builds (optional; default: all)
The first build named is the one the others' seconds are compared with ("x first": the
first build's seconds over this build's, > 1 when this build is faster).
"""
import argparse
import json
import os
import subprocess
import sys
import time

CLASSES = ("camera", "alpha", "shadow", "indirect")


def resolve_paths(node, folder):
    if isinstance(node, dict):
        for k, v in node.items():
            if k in ("file", "map") and isinstance(v, str) and not os.path.isabs(v):
                node[k] = os.path.normpath(os.path.join(folder, v))
            else:
                resolve_paths(v, folder)
    elif isinstance(node, list):
        for v in node:
            resolve_paths(v, folder)


def set_path(doc, path, value):
    keys = path.split(".")
    for k in keys[:-1]:
        if isinstance(doc, list):
            doc = doc[int(k)]
        else:
            doc = doc.setdefault(k, {})
    if isinstance(doc, list):
        doc[int(keys[-1])] = value
    else:
        doc[keys[-1]] = value


def scene_copy(case, out):
    with open(case["scene"]) as f:
        doc = json.load(f)
    resolve_paths(doc, os.path.dirname(os.path.abspath(case["scene"])))
    for k, v in case.get("set", {}).items():
        set_path(doc, k, v)
    path = os.path.join(out, safe(case["name"]) + ".json")
    with open(path, "w") as f:
        json.dump(doc, f)
    return path


def safe(name):
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def rmse(tool, img, ref):
    if not tool or not os.path.exists(img) or not os.path.exists(ref):
        return None
    r = subprocess.run([tool, "rmse", img, ref], capture_output=True, text=True)
    if r.returncode != 0:
        return None
    return json.loads(r.stdout)["rmse"]


def main():
    ap = argparse.ArgumentParser(description="side-by-side renders of several haze builds")
    ap.add_argument("cases")
    ap.add_argument("--bin", action="append", required=True, help="NAME=PATH of a haze binary")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--memory-limit", default="4G")
    ap.add_argument("--out", default="compare.out")
    ap.add_argument("--tool", default=None, help="hall_tool, for RMSE (default: beside the first build)")
    ap.add_argument("--table", default=None, help="also write the table here")
    ap.add_argument("--json", default=None, help="also write one JSON line per case and build here")
    a = ap.parse_args()
    bins = [b.split("=", 1) for b in a.bin]
    os.makedirs(a.out, exist_ok=True)
    tool = a.tool or os.path.join(os.path.dirname(bins[0][1]), "bench", "hall_tool")
    if not os.path.exists(tool):
        tool = None
    with open(a.cases) as f:
        cases = json.load(f)
    scenes = {c["name"]: scene_copy(c, a.out) for c in cases}
    res = {}  # (case, bin) -> dict
    for rnd in range(a.rounds):
        for c in cases:
            for name, exe in bins:
                if c.get("bins") and name not in c["bins"]:
                    continue
                key = (c["name"], name)
                r = res.setdefault(key, {"seconds": [], "error": None})
                if r["error"]:
                    continue
                base = os.path.join(a.out, safe(c["name"]) + "." + safe(name))
                cmd = [exe, "render", scenes[c["name"]], "-o", base + ".exr", "-q", "--stats", base + ".stats.json",
                       "--threads", str(a.threads), "--memory-limit", a.memory_limit] + c.get("args", [])
                t0 = time.time()
                env = dict(os.environ, **c.get("env", {}))
                p = subprocess.run(cmd, capture_output=True, text=True, env=env)
                wall = time.time() - t0
                print("round %d %-28s %-6s %s" % (rnd + 1, c["name"], name,
                                                 "%.3f s" % wall if p.returncode == 0 else "failed"), file=sys.stderr)
                if p.returncode != 0:
                    r["error"] = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else "exit %d" % p.returncode
                    continue
                with open(base + ".stats.json") as f:
                    st = json.load(f)
                r["seconds"].append(st["render_seconds"])
                r.setdefault("cpu", []).append(st.get("render_cpu_seconds", st["render_seconds"]))
                r["stats"] = st
                if rnd == 0:
                    info = subprocess.run([exe, "info", "--json", scenes[c["name"]]], capture_output=True, text=True)
                    r["info"] = json.loads(info.stdout) if info.returncode == 0 else {}
                    if c.get("ref"):
                        r["rmse"] = rmse(tool, base + ".exr", c["ref"])
    rows = []
    for c in cases:
        first = res.get((c["name"], bins[0][0]))
        for name, _ in bins:
            r = res.get((c["name"], name))
            if not r:
                continue
            row = {"case": c["name"], "bin": name}
            if r["error"]:
                row["error"] = r["error"]
                rows.append(row)
                continue
            st = r["stats"]
            cam = max(st["camera_rays"], 1)
            agg = (r.get("info", {}).get("aggregates") or [{}])[0]
            acc = agg.get("octree") or agg.get("grid") or {}
            row.update({"seconds": min(r["seconds"]), "all_seconds": r["seconds"], "cpu": min(r["cpu"]),
                        "build_seconds": st["build_seconds"], "camera_rays": st["camera_rays"],
                        "evals_per_camera_ray": st["density_evaluations"] / cam,
                        "segments_per_camera_ray": st["segments"] / cam,
                        "nodes": acc.get("nodes", acc.get("cells")), "bytes": acc.get("bytes"),
                        "rmse": r.get("rmse"), "classes": st.get("classes")})
            if first and not first["error"] and first["seconds"]:
                row["speedup"] = min(first["seconds"]) / row["seconds"]
                row["cpu_speedup"] = min(first["cpu"]) / row["cpu"]
            rows.append(row)
    lines = ["| case | build | render s (best of %d) | x %s | CPU s | x %s | build s | evals / cam ray | segs / cam ray | nodes | MB | RMSE |"
             % (a.rounds, bins[0][0], bins[0][0]), "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        if "error" in row:
            lines.append("| %s | %s | %s | | | | | | | | | |" % (row["case"], row["bin"], row["error"]))
            continue
        lines.append("| %s | %s | %.3f | %s | %.3f | %s | %.3f | %.2f | %.2f | %s | %s | %s |" % (
            row["case"], row["bin"], row["seconds"], "%.2f" % row["speedup"] if "speedup" in row else "",
            row["cpu"], "%.2f" % row["cpu_speedup"] if "cpu_speedup" in row else "",
            row["build_seconds"], row["evals_per_camera_ray"], row["segments_per_camera_ray"],
            row["nodes"] if row["nodes"] is not None else "",
            "%.1f" % (row["bytes"] / 1e6) if row["bytes"] is not None else "",
            "%.5f" % row["rmse"] if row.get("rmse") is not None else ""))
    cls_lines = []
    for row in rows:
        cl = row.get("classes")
        if not cl:
            continue
        for k in CLASSES:
            v = cl.get(k)
            if not v or not v.get("rays"):
                continue
            rays = v["rays"]
            cls_lines.append("| %s | %s | %s | %d | %.2f | %.2f | %.2f | %.2f | %.2f | %s |" % (
                row["case"], row["bin"], k, rays, v["segments"] / rays, v["density_evaluations"] / rays,
                v["real_collisions"] / rays, v["null_collisions"] / rays, v["ratio_tracking_steps"] / rays,
                "%.3f" % v["tracking_efficiency"] if v.get("tracking_efficiency") is not None else ""))
    if cls_lines:
        lines += ["", "| case | build | class | rays | segs / ray | evals / ray | real / ray | null / ray | "
                  "ratio steps / ray | efficiency |", "|---|---|---|---|---|---|---|---|---|---|"] + cls_lines
    text = "\n".join(lines)
    print(text)
    if a.table:
        with open(a.table, "w") as f:
            f.write(text + "\n")
    if a.json:
        with open(a.json, "w") as f:
            for row in rows:
                f.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
