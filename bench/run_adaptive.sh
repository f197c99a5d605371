#!/usr/bin/env bash
# run_adaptive: bench/adaptive (adaptive against uniform sampling, at equal samples and at
# equal CPU time, RMSE against a two-half uniform reference) on demo, smoke, lamp_fog and
# fire, one after the other; the tables go to stdout (docs/performance.md records them).
#
# usage: bench/run_adaptive.sh [BUILD_DIR]      (default: build; needs build/bench/adaptive)
# environment: ADAPTIVE_SIZE (128x72), ADAPTIVE_TARGET (0.05), ADAPTIVE_CAP (256),
#              ADAPTIVE_MIN_SPP (16), ADAPTIVE_REF_SPP (512: each half of the reference),
#              ADAPTIVE_SCENES ("demo smoke lamp_fog fire")
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
build=${1:-build}
tool=$build/bench/adaptive
[ -x "$tool" ] || { echo "run_adaptive: $tool not found; build first (cmake --build $build)" >&2; exit 2; }
size=${ADAPTIVE_SIZE:-128x72}
target=${ADAPTIVE_TARGET:-0.05}
cap=${ADAPTIVE_CAP:-256}
min_spp=${ADAPTIVE_MIN_SPP:-16}
ref_spp=${ADAPTIVE_REF_SPP:-512}
for scene in ${ADAPTIVE_SCENES:-demo smoke lamp_fog fire}; do
    "$tool" "$here/../scenes/$scene.json" "$target" "$cap" "$ref_spp" "$size" "$min_spp"
done
