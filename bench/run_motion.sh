#!/usr/bin/env bash
# run_motion: the transformation motion blur benchmark. Renders the two scenes of
# bench/motion.py, a swarm of fast-moving volumes before a static camera and a camera
# tracking a running character, with the octree built in world and in camera space and with
# its time spans on and off (render.octree.time_spans), at equal spp, and prints side by side:
# seconds (the whole haze process, and haze's render and build figures), density
# evaluations and segments per camera ray, octree nodes and megabytes, and the RMSE against
# a higher-spp reference (world space, spans on, another seed: all eight renders converge to
# the same image, so the RMSE only tells that none went wrong).
#
# usage: bench/run_motion.sh [BUILD_DIR]      (default: build; needs haze and bench/hall_tool)
# environment: MOTION_SPP (16), MOTION_REF_SPP (128), MOTION_SIZE (160x90),
#              MOTION_SWARM_N (400), MOTION_CHARACTER_N (60), MOTION_THREADS (0 = all cores),
#              MOTION_OUT (BUILD_DIR/motion)
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
build=${1:-build}
haze=$build/haze
tool=$build/bench/hall_tool
for f in "$haze" "$tool"; do
    [ -x "$f" ] || { echo "run_motion: $f not found; build first (cmake --build $build)" >&2; exit 2; }
done
out=${MOTION_OUT:-$build/motion}
spp=${MOTION_SPP:-16}
ref_spp=${MOTION_REF_SPP:-128}
size=${MOTION_SIZE:-160x90}
threads=${MOTION_THREADS:-0}
mkdir -p "$out"
rows=$out/rows.jsonl
: > "$rows"

for kind in swarm tracking; do
    case $kind in
    swarm) n=${MOTION_SWARM_N:-400} ;;
    tracking) n=${MOTION_CHARACTER_N:-60} ;;
    esac
    ref=$out/${kind}_ref
    python3 "$here/motion.py" "$kind" "$ref.json" --n "$n" --spp "$ref_spp" --size "$size"
    echo "motion $kind: reference at $ref_spp spp" >&2
    "$haze" render "$ref.json" -o "$ref.exr" -q --seed 1000003 --threads "$threads"
    for space in world camera; do
        for spans in on off; do
            base=$out/${kind}_${space}_${spans}
            python3 "$here/motion.py" "$kind" "$base.json" --n "$n" --space "$space" --spans "$spans" \
                --spp "$spp" --size "$size"
            echo "motion $kind: $space space, spans $spans" >&2
            t0=$(date +%s.%N)
            "$haze" render "$base.json" -o "$base.exr" -q --stats "$base.stats.json" --threads "$threads"
            t1=$(date +%s.%N)
            echo "{\"wall\": $(python3 -c "print($t1 - $t0)")}" > "$base.wall.json"
            "$haze" info --json "$base.json" > "$base.info.json"
            "$tool" rmse "$base.exr" "$ref.exr" > "$base.rmse.json"
            python3 - "$kind" "$n" "$space" "$spans" "$base" >> "$rows" <<'EOF'
import json, sys
kind, n, space, spans, base = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5]
st = json.load(open(base + ".stats.json"))
info = json.load(open(base + ".info.json"))
oct_ = info["aggregates"][0].get("octree", {})
cam = max(st["camera_rays"], 1)
print(json.dumps({
    "scene": kind, "n": n, "space": space, "spans": spans,
    "wall": json.load(open(base + ".wall.json"))["wall"], "seconds": st["render_seconds"],
    "build_seconds": st["build_seconds"],
    "evals_per_camera_ray": st["density_evaluations"] / cam, "segments_per_camera_ray": st["segments"] / cam,
    "nodes": oct_.get("nodes"), "bytes": oct_.get("bytes"),
    "rmse": json.load(open(base + ".rmse.json"))["rmse"]}))
EOF
        done
    done
done

python3 - "$rows" "$spp" "$ref_spp" "$size" <<'EOF'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
print("motion benchmark: %s, %s spp (reference: world space, spans on, %s spp, another seed)"
      % (sys.argv[4], sys.argv[2], sys.argv[3]))
print("evaluations and segments count every ray of a sample (camera, alpha, shadow, indirect) per camera ray")
print("wall s: the whole haze render process (load, build, render, write); render s, build s: haze's own figures")
hdr = ("scene", "N", "space", "spans", "wall s", "render s", "build s", "evals/ray", "segs/ray", "nodes", "MB", "RMSE")
fmt = "%-9s %5s %-7s %-5s %7s %9s %8s %10s %9s %9s %7s %9s"
print(fmt % hdr)
for r in rows:
    print(fmt % (r["scene"], r["n"], r["space"], r["spans"], "%.2f" % r["wall"], "%.3f" % r["seconds"],
                 "%.3f" % r["build_seconds"], "%.2f" % r["evals_per_camera_ray"],
                 "%.2f" % r["segments_per_camera_ray"], r["nodes"], "%.1f" % (r["bytes"] / 1e6), "%.5f" % r["rmse"]))
EOF
