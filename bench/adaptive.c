/* adaptive: adaptive sampling (render.noise_target) against uniform sampling at equal time,
   on one scene, against a reference of two independent uniform halves (whose own variance,
   (r1 − r2)²/4 per value, is taken out of every MSE).

   usage: adaptive SCENE.json [TARGET] [CAP] [REF_SPP] [WxH] [MIN_SPP] [ALPHA_RULE]
   The adaptive render (noise target TARGET, default 0.02, min_spp MIN_SPP, default 16, cap
   CAP spp, default 1024; ALPHA_RULE 0 drops alpha from the target's test, to measure what it
   costs) is timed; a uniform render at 16 spp calibrates the uniform cost per sample, and a
   uniform render at the spp that costs the same CPU time follows. CPU time (clock(): every
   thread of the process) is the time measured, which load from other processes disturbs
   less than wall time. Printed per render: mean spp, CPU seconds, RMSE and relative RMSE
   over R, G, B and A (each value's error over max(its reference, 1% of the image's mean);
   the target holds A too), and the efficiency
   1 / (MSE · seconds); the last line gives the ratios, adaptive over uniform. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "film.h"
#include "scene.h"

typedef struct shot {
    double cpu;       /* CPU seconds of the render */
    double mean_spp;  /* samples per pixel, averaged over the image */
    double at_min, at_cap; /* shares of the pixels with min_spp samples or fewer, and with spp */
    double *img;      /* RGBA means, w·h·4 (A is 0 in a scene without alpha) */
} shot;

static int min_spp = 16, alpha_rule = 1;

static int render(const char *path, int w, int h, int spp, uint64_t seed, double target, shot *out) {
    hz_overrides ov;
    hz_overrides_init(&ov);
    ov.width = w;
    ov.height = h;
    ov.spp = spp;
    ov.seed = (int64_t)seed;
    hz_scene *s = NULL;
    hz_error err;
    if (hz_scene_load(path, &ov, &s, &err) != HZ_OK) {
        fprintf(stderr, "adaptive: %s\n", err.message);
        return -1;
    }
    s->render.noise_target = target;
    s->render.min_spp = min_spp;
    /* the noise target's alpha test follows the film's alpha flag; the alpha pass still runs */
    int alpha = s->film->alpha;
    if (!alpha_rule) s->film->alpha = 0;
    hz_stats st;
    clock_t c0 = clock();
    hz_status rs = hz_render(s, NULL, NULL, &st, &err);
    clock_t c1 = clock();
    if (rs != HZ_OK) {
        fprintf(stderr, "adaptive: %s\n", err.message);
        hz_scene_free(s);
        return -1;
    }
    film *f = s->film;
    f->alpha = alpha;
    size_t n = (size_t)w * h;
    out->cpu = (double)(c1 - c0) / CLOCKS_PER_SEC;
    out->img = malloc(sizeof *out->img * n * 4);
    double total = 0;
    out->at_min = out->at_cap = 0;
    for (size_t p = 0; p < n; ++p) {
        total += f->count[p];
        out->at_min += f->count[p] <= (uint32_t)min_spp ? 1.0 / (double)n : 0;
        out->at_cap += f->count[p] >= (uint32_t)spp ? 1.0 / (double)n : 0;
        for (int c = 0; c < 4; ++c) out->img[p * 4 + c] = film_value(f, p, c);
    }
    out->mean_spp = total / (double)n;
    hz_scene_free(s);
    return 0;
}

/* MSE and relative MSE of x against the reference (r1 + r2)/2, less the reference's own
   variance, over the channels in mask (bit c: channel c of RGBA). */
static void errors(const double *x, const double *r1, const double *r2, size_t n, unsigned mask, double *mse,
                   double *rel) {
    double mean = 0;
    size_t k = 0;
    for (size_t i = 0; i < n; ++i)
        if (mask >> (i % 4) & 1) mean += 0.5 * (r1[i] + r2[i]), ++k;
    mean /= (double)k;
    double floor = 0.01 * mean, se = 0, vr = 0, rse = 0, rvr = 0;
    for (size_t i = 0; i < n; ++i) {
        if (!(mask >> (i % 4) & 1)) continue;
        double r = 0.5 * (r1[i] + r2[i]), d = r1[i] - r2[i], s = fmax(fabs(r), floor);
        se += (x[i] - r) * (x[i] - r);
        vr += 0.25 * d * d;
        rse += (x[i] - r) * (x[i] - r) / (s * s);
        rvr += 0.25 * d * d / (s * s);
    }
    *mse = fmax(se - vr, 0) / (double)k;
    *rel = fmax(rse - rvr, 0) / (double)k;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: adaptive SCENE.json [TARGET] [CAP] [REF_SPP] [WxH]\n");
        return 2;
    }
    const char *path = argv[1];
    double target = argc > 2 ? atof(argv[2]) : 0.02;
    int cap = argc > 3 ? atoi(argv[3]) : 1024, ref_spp = argc > 4 ? atoi(argv[4]) : 2048;
    int w = 96, h = 54;
    if (argc > 5 && sscanf(argv[5], "%dx%d", &w, &h) != 2) return 2;
    if (argc > 6) min_spp = atoi(argv[6]);
    if (argc > 7) alpha_rule = atoi(argv[7]); /* 0: the noise target ignores alpha (a measurement) */
    size_t n = (size_t)w * h * 4;
    shot r1, r2, a, cal, u;
    if (render(path, w, h, ref_spp, 1001, 0, &r1) || render(path, w, h, ref_spp, 2002, 0, &r2)) return 1;
    if (render(path, w, h, cap, 7, target, &a) || render(path, w, h, 16, 7, 0, &cal)) return 1;
    int uspp = (int)lround(a.cpu / (cal.cpu / 16));
    if (uspp < 1) uspp = 1;
    if (render(path, w, h, uspp, 7, 0, &u)) return 1;
    double ma, ra, mu, ru, mca, rca, mcu, rcu, maa, raa, mau, rau;
    errors(a.img, r1.img, r2.img, n, 15, &ma, &ra);
    errors(u.img, r1.img, r2.img, n, 15, &mu, &ru);
    errors(a.img, r1.img, r2.img, n, 7, &mca, &rca);
    errors(u.img, r1.img, r2.img, n, 7, &mcu, &rcu);
    errors(a.img, r1.img, r2.img, n, 8, &maa, &raa);
    errors(u.img, r1.img, r2.img, n, 8, &mau, &rau);
    printf("%s %dx%d, reference 2 x %d spp (%.1f s CPU), adaptive target %g cap %d min_spp %d%s\n", path, w, h,
           ref_spp, r1.cpu + r2.cpu, target, cap, min_spp, alpha_rule ? "" : " (colour only)");
    printf("  %-8s %8s %8s %10s %10s %12s\n", "", "mean spp", "CPU s", "RMSE", "rel RMSE", "efficiency");
    printf("  %-8s %8.1f %8.2f %10.4g %10.4g %12.4g\n", "adaptive", a.mean_spp, a.cpu, sqrt(ma), sqrt(ra),
           1 / (ma * a.cpu));
    printf("  %-8s %8.1f %8.2f %10.4g %10.4g %12.4g\n", "uniform", u.mean_spp, u.cpu, sqrt(mu), sqrt(ru),
           1 / (mu * u.cpu));
    printf("  adaptive / uniform: RMSE %.3f, relative RMSE %.3f, efficiency %.2f (relative %.2f)\n", sqrt(ma / mu),
           sqrt(ra / ru), (mu * u.cpu) / (ma * a.cpu), (ru * u.cpu) / (ra * a.cpu));
    printf("  adaptive: %.0f%% of the pixels stopped at min_spp, %.0f%% took the cap\n", 100 * a.at_min, 100 * a.at_cap);
    printf("  RGB alone: RMSE %.3f, relative %.3f; A alone: RMSE %.3f, relative %.3f (adaptive / uniform)\n",
           sqrt(mca / mcu), sqrt(rca / rcu), sqrt(maa / mau), sqrt(raa / rau));
    free(r1.img);
    free(r2.img);
    free(a.img);
    free(cal.img);
    free(u.img);
    return 0;
}
