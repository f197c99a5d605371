/* transmittance: measures the shadow-ray estimators on a scene's global aggregate — plain
   ratio tracking, residual ratio tracking with the segment minorant as control variate, and
   the unbiased ray-marching estimator (trk_transmittance_march) at its default and at the
   other settings of its parameters tried — printing mean, the estimator's variance per ray
   (8 estimates of each ray), density evaluations per ray and efficiency (1 / (variance ·
   evaluations)), all machine-independent.

   usage: transmittance SCENE.json [RAYS] [all | PPD:Q_FIRST:Q_MIN:RATIO_BELOW ...]
   ("all": the sweep of docs/performance.md; each PPD:... one more march variant) */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "accel.h"
#include "rng.h"
#include "track.h"

typedef struct variant {
    const char *name;
    int kind; /* 0 ratio, 1 residual ratio, 2 march */
    trk_march_params mp;
} variant;

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: transmittance SCENE.json [RAYS] [all | PPD:Q_FIRST:Q_MIN:RATIO_BELOW ...]\n");
        return 2;
    }
    long nrays = argc > 2 ? atol(argv[2]) : 5000;
    int all = argc > 3 && !strcmp(argv[3], "all");
    static char given[16][64];
    enum { K = 8 };
    hz_overrides ov;
    hz_overrides_init(&ov);
    hz_scene *s;
    hz_error err;
    if (hz_scene_load(argv[1], &ov, &s, &err) != HZ_OK) {
        fprintf(stderr, "transmittance: %s\n", err.message);
        return 2;
    }
    trk_march_params d = trk_march_default();
    variant vs[16];
    int nv = 0;
    vs[nv++] = (variant){"ratio", 0, d};
    vs[nv++] = (variant){"residual ratio (rule)", 1, d};
    vs[nv++] = (variant){"march (default)", 2, d};
    /* the sweep of docs/performance.md, PPD:Q_FIRST:Q_MIN:RATIO_BELOW */
    static const char *const sweep[] = {"1:1:0.05:0", "2:1:0.05:0", "4:1:0.05:0", "8:1:0.05:0",
                                        "3:0.25:0.05:0", "3:0.5:0.05:0", "3:1:0.01:0", "3:1:0.2:0",
                                        "3:1:0.05:0.5", "3:1:0.05:2", "3:1:0.05:4"};
    const char *specs[13];
    int nspec = 0;
    if (all)
        for (int i = 0; i < 11; ++i) specs[nspec++] = sweep[i];
    else
        for (int i = 3; i < argc && nspec < 13; ++i) specs[nspec++] = argv[i];
    for (int i = 0; i < nspec; ++i) {
        variant v = {given[i], 2, d};
        if (sscanf(specs[i], "%f:%f:%f:%f", &v.mp.points_per_depth, &v.mp.q_first, &v.mp.q_min, &v.mp.ratio_below) !=
            4) {
            fprintf(stderr, "transmittance: expected PPD:Q_FIRST:Q_MIN:RATIO_BELOW, got %s\n", specs[i]);
            return 2;
        }
        snprintf(given[i], sizeof given[i], "march %s", specs[i]);
        vs[nv++] = v;
    }
    const aggregate *a = &s->aggregates[0];
    printf("%s: %ld shadow rays from random points of the aggregate bounds, random directions\n", argv[1], nrays);
    printf("%-24s %10s %12s %12s %12s %10s\n", "estimator", "mean T", "var per ray", "evals/ray", "efficiency",
           "vs rrt");
    double eff_rrt = 0;
    for (int m = 0; m < nv; ++m) {
        trk_counters c = {0};
        double sum = 0, sum2 = 0;
        for (long i = 0; i < nrays; ++i) {
            rng h;
            rng_seed(&h, 99, (uint64_t)i, 0, 7); /* the same rays for every estimator */
            vec3 sz = box_size(a->bounds);
            ray3 r;
            r.o = v3(a->bounds.lo.x + sz.x * rng_f(&h), a->bounds.lo.y + sz.y * rng_f(&h),
                     a->bounds.lo.z + sz.z * rng_f(&h));
            float z = 1 - 2 * rng_f(&h), phi = 6.2831853f * rng_f(&h), rr = sqrtf(fmaxf(0, 1 - z * z));
            r.d = v3(rr * cosf(phi), rr * sinf(phi), z);
            r.time = 0;
            /* the variance that matters is the estimator's, per ray: K estimates of each */
            double rs = 0, rs2 = 0;
            for (int k = 0; k < K; ++k) {
                rng g;
                rng_seed(&g, 5, (uint64_t)i, (uint64_t)k, 8 + (uint64_t)m);
                float T = vs[m].kind == 2
                              ? trk_transmittance_march(s, a, &r, INFINITY, RAY_SHADOW, -1, &vs[m].mp, &g, &c)
                              : trk_transmittance_with(s, a, &r, INFINITY, RAY_SHADOW, -1, vs[m].kind, &g, &c);
                rs += T;
                rs2 += (double)T * T;
            }
            sum += rs / K;
            sum2 += (rs2 - rs * rs / K) / (K - 1);
        }
        double mean = sum / nrays, var = sum2 / nrays;
        double evals = (double)c.density_evals / ((double)nrays * K);
        double eff = 1.0 / (var * (evals + 1e-9));
        if (m == 1) eff_rrt = eff;
        printf("%-24s %10.5f %12.6f %12.3f %12.4g %9.2fx\n", vs[m].name, mean, var, evals, eff,
               m >= 1 ? eff / eff_rrt : 0.0);
    }
    hz_scene_free(s);
    return 0;
}
