#!/usr/bin/env python3
"""perf_split: where a render's time goes, from a perf profile, by part: the accel walk,
tracking, density evaluation, lighting (light sampling, BSDFs, the path's own logic), and the
build (python3 stdlib only).

usage: perf record -o P.data haze render SCENE --threads 1 ...
       perf_split.py P.data            (runs perf report; self time per symbol, grouped)
Prints each part's share of the samples, and of the samples outside the build.
"""
import re
import subprocess
import sys

PARTS = [
    ("build", r"^(eval_node|oct_build|eval_level|run_chunks|grid_build|eval_cell|moving_range|edge_bin|"
              r"prepare_members|nvdb_grid_range|range_node|node_range|dens_range|fbm_range|octave_range|"
              r"vol_range_|vol_blur_reach|lp_intern|list_hash|tab_grow|reserve_nodes|realign|trim_nodes|"
              r"motion_sweep|motion_inverse|xf_inv_bound|xf_box|dens_prepare|pyramid|nvdb_dens_open|"
              r"nvdb_grid_open|check_stats|inflate|blosc|build_|explore|prune|emit_|oct_cost|cost_).*"),
    ("walk", r"^(oct_walk|walk_begin|walk_next|descend|next_piece|grid_walk|oct_seg|push_).*"),
    ("tracking", r"^(trk_|__logf|__expf|logf|expf|rng_|exp_depth).*"),
    ("density", r"^(nvdb_grid_sample|scalar_at|read_|pnanovdb|dens_eval|dens_fbm|value_noise|lattice|"
                r"noise_|dense_eval|cell|sphere_|vol_extinction|vol_to_local|xf_point|motion_to_local|"
                r"dens_advect|vec_at|fade).*"),
    ("lighting", r"^(integ_|direct_|shadow|light_|envmap|env_|bsdf|smp_|surf_|vl_|vds_|eq_|emission_|"
                 r"vol_emission|cam_ray|__sincosf|__cosf|__sinf|sincosf|__atan2f|__powf|__fmaxf|__fminf|"
                 r"rtc|embree).*"),
]


def main():
    if len(sys.argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    rep = subprocess.run(["perf", "report", "-i", sys.argv[1], "--no-children", "--stdio", "--sort", "symbol"],
                         capture_output=True, text=True).stdout
    share = {p: 0.0 for p, _ in PARTS}
    share["other"] = 0.0
    others = {}
    for line in rep.splitlines():
        m = re.match(r"\s*([0-9.]+)%\s+\[[.k]\]\s+(\S+)", line)
        if not m:
            continue
        pct, sym = float(m.group(1)), m.group(2)
        for p, rx in PARTS:
            if re.match(rx, sym):
                share[p] += pct
                break
        else:
            share["other"] += pct
            others[sym] = others.get(sym, 0) + pct
    total = sum(share.values())
    render = total - share["build"]
    print("part         % of samples   % of render (outside the build)")
    for p in [x for x, _ in PARTS] + ["other"]:
        print("%-10s %8.1f%%      %s" % (p, share[p], "" if p == "build" else "%8.1f%%" % (100 * share[p] / max(render, 1e-9))))
    top = sorted(others.items(), key=lambda kv: -kv[1])[:8]
    print("largest in other: " + ", ".join("%s %.1f%%" % kv for kv in top))
    return 0


if __name__ == "__main__":
    sys.exit(main())
