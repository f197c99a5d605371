#!/usr/bin/env bash
# run_hall: the hall benchmark. Renders hall scenes of N volumes (bench/hall.py) with accel
# octree, grid 16, grid 64 and none at equal spp, and prints side by side: seconds (of the
# whole process, and haze's render figure), density evaluations and segments per camera
# ray, evaluations per non-empty segment, RMSE against a high-spp octree reference
# (rendered with another seed, so its noise is independent), build seconds and bytes.
#
# usage: bench/run_hall.sh [BUILD_DIR]      (default: build; needs haze and bench/hall_tool)
# environment: HALL_N ("10 100 1000 10000"), HALL_SPP (16), HALL_REF_SPP (256),
#              HALL_SIZE (160x90), HALL_NONE_MAX (100: above this N, accel none runs at
#              HALL_NONE_SPP (1) spp, since it queries every volume at every collision; its
#              per-ray counts do not depend on spp, and its seconds are scaled to HALL_SPP),
#              HALL_NONE_SIZE (40x22: the image size of those reduced runs; a uniform subsample
#              of the frame's rays, so per-ray counts stay comparable; no RMSE for them),
#              HALL_NONE_SKIP (1000: above this N accel none is not run at all),
#              HALL_APPEND (set to 1 to add rows to an earlier run's table instead of starting anew),
#              HALL_T ("0.5 1.442 4": octree thresholds swept at HALL_T_N (1000)),
#              HALL_OUT (BUILD_DIR/hall), HALL_THREADS (0 = all cores)
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
build=${1:-build}
haze=$build/haze
tool=$build/bench/hall_tool
for f in "$haze" "$tool"; do
    [ -x "$f" ] || { echo "run_hall: $f not found; build first (cmake --build $build)" >&2; exit 2; }
done
out=${HALL_OUT:-$build/hall}
ns=${HALL_N:-"10 100 1000 10000"}
spp=${HALL_SPP:-16}
ref_spp=${HALL_REF_SPP:-256}
size=${HALL_SIZE:-160x90}
none_max=${HALL_NONE_MAX:-100}
none_spp=${HALL_NONE_SPP:-1}
none_skip=${HALL_NONE_SKIP:-1000}
none_size=${HALL_NONE_SIZE:-40x22}
tsweep=${HALL_T:-"0.5 1.442 4"}
t_n=${HALL_T_N:-1000}
threads=${HALL_THREADS:-0}
mkdir -p "$out"
rows=$out/rows.jsonl
[ "${HALL_APPEND:-0}" = 1 ] || : > "$rows"

for n in $ns; do
    ref=$out/ref_$n
    python3 "$here/hall.py" "$n" "$ref.json" --accel octree --spp "$ref_spp" --size "$size"
    echo "hall N=$n: reference, octree at $ref_spp spp" >&2
    "$haze" render "$ref.json" -o "$ref.exr" -q --seed 1000003 --threads "$threads"
    cfgs="octree grid16 grid64 none"
    if [ "$n" = "$t_n" ]; then
        for t in $tsweep; do cfgs="$cfgs octreeT$t"; done
    fi
    for cfg in $cfgs; do
        run_spp=$spp
        run_size=$size
        case $cfg in
        octreeT*) args=(--accel octree --threshold "${cfg#octreeT}") ;;
        octree) args=(--accel octree) ;;
        grid16) args=(--accel grid --grid-resolution 16) ;;
        grid64) args=(--accel grid --grid-resolution 64) ;;
        none)
            if [ "$n" -gt "$none_skip" ]; then
                echo "{\"n\":$n,\"accel\":\"none\",\"skipped\":true}" >> "$rows"
                continue
            fi
            args=(--accel none)
            if [ "$n" -gt "$none_max" ]; then
                run_spp=$none_spp
                run_size=$none_size
            fi ;;
        esac
        base=$out/${cfg}_$n
        python3 "$here/hall.py" "$n" "$base.json" "${args[@]}" --spp "$run_spp" --size "$run_size"
        echo "hall N=$n: $cfg at $run_spp spp" >&2
        t0=$(date +%s.%N)
        "$haze" render "$base.json" -o "$base.exr" -q --stats "$base.stats.json" --threads "$threads"
        t1=$(date +%s.%N)
        echo "{\"wall\": $(python3 -c "print($t1 - $t0)")}" > "$base.wall.json"
        "$haze" info --json "$base.json" > "$base.info.json"
        "$tool" accel "$base.json" > "$base.accel.json"
        if [ "$run_size" = "$size" ]; then
            "$tool" rmse "$base.exr" "$ref.exr" > "$base.rmse.json"
        else
            echo '{"rmse": null}' > "$base.rmse.json"
        fi
        python3 - "$n" "$cfg" "$base" "$run_spp" "$spp" "$size" "$run_size" >> "$rows" <<'EOF'
import json, sys
n, cfg, base = int(sys.argv[1]), sys.argv[2], sys.argv[3]
scale = float(sys.argv[5]) / float(sys.argv[4])  # seconds at HALL_SPP when run at fewer spp
w, h = (int(x) for x in sys.argv[7].split("x")); W, H = (int(x) for x in sys.argv[6].split("x"))
scale *= (W * H) / (w * h)                       # and at the full size when run smaller
st = json.load(open(base + ".stats.json"))
info = json.load(open(base + ".info.json"))
acc = json.loads(open(base + ".accel.json").readline())
rm = json.load(open(base + ".rmse.json"))
wall = json.load(open(base + ".wall.json"))["wall"]
agg = info["aggregates"][0]
# bytes: haze info's own figure where it has one, else hall_tool's
key = "octree" if cfg.startswith("octree") else ("grid" if cfg.startswith("grid") else None)
nbytes = agg.get(key, {}).get("bytes") if key and isinstance(agg.get(key), dict) else None
cam = max(st["camera_rays"], 1)
print(json.dumps({
    "n": n, "accel": cfg if scale == 1 else cfg + "*", "seconds": st["render_seconds"] * scale, "wall": wall * scale,
    "load_seconds": info.get("load_seconds", 0),
    "evals_per_camera_ray": st["density_evaluations"] / cam,
    "segments_per_camera_ray": st["segments"] / cam,
    "evals_per_segment": st["density_evaluations"] / max(st["segments"], 1),
    "rmse": rm["rmse"], **({"coverage": rm["coverage"]} if "coverage" in rm else {}),
    "build_seconds": agg.get("build_seconds", st["build_seconds"]),
    "bytes": nbytes if nbytes is not None else acc.get("bytes"),
    "nodes": acc.get("nodes", acc.get("cells")), "max_depth": acc.get("max_depth")}))
EOF
    done
done

python3 - "$rows" "$spp" "$ref_spp" "$size" <<'EOF'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
print("hall benchmark: %s, %s spp (reference: octree, %s spp, another seed)" % (sys.argv[4], sys.argv[2], sys.argv[3]))
print("evaluations and segments count every ray of a sample (camera, alpha, shadow, indirect) per camera ray")
print("wall s: the whole haze render process (load, build, render, write); render s: haze's own figure")
print("accel*: rendered at fewer spp (and a smaller image); its seconds are scaled to the others' spp and size")
print("octreeT<T>: the octree with render.octree.threshold T")
hdr = ("N", "accel", "wall s", "render s", "evals/ray", "segs/ray", "evals/seg", "RMSE", "build s", "MB",
       "nodes|cells")
fmt = "%6s %-12s %7s %9s %10s %9s %9s %9s %8s %8s %12s"
print(fmt % hdr)
for r in rows:
    if r.get("skipped"):
        print(fmt % (r["n"], r["accel"], "skipped", "", "", "", "", "", "", "", ""))
        continue
    print(fmt % (r["n"], r["accel"], "%.2f" % r["wall"], "%.3f" % r["seconds"], "%.2f" % r["evals_per_camera_ray"],
                 "%.2f" % r["segments_per_camera_ray"], "%.3f" % r["evals_per_segment"], "%.5f" % r["rmse"] if r["rmse"] is not None else "-",
                 "%.3f" % r["build_seconds"], "%.2f" % (r["bytes"] / 1e6) if r["bytes"] is not None else "?",
                 r["nodes"] if r["nodes"] is not None else ""))
cov = {}
for r in rows:
    if "coverage" in r:
        cov[r["n"]] = r["coverage"]
print("screen coverage (alpha > 0.01 in the reference): " + ", ".join("N=%d %.2f" % (k, v) for k, v in sorted(cov.items())))
EOF
