/* fire: equal-time RMSE of the three estimators of volume emission (render.
   volume_light_sampling: collision, nee, visibility) on an emissive scene, against a
   high-spp reference, with the reference's own variance subtracted from each MSE; "lit" is
   the image less the emission AOV (what scattered), where the estimators differ.

   usage: fire SCENE.json [SECONDS] [REF_SPP] [WxH]
   Each estimator is timed at a few spp, then rendered for about SECONDS (default 20) of
   render time; the reference (default 512 spp, "visibility") is rendered once. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "film.h"
#include "scene.h"
#include "vlight.h"

static const char *const NAMES[3] = {"collision", "nee", "visibility"};

/* Renders s with mode m at spp and the given seed; returns the render seconds (< 0 on error)
   and, when img is not NULL, per pixel the RGB means and (lit) the RGB means less the
   emission AOV: the light that scattered, which is what the estimators differ in. */
static double render(hz_scene *s, int m, int spp, uint64_t seed, double *img, double *lit, double *table_s) {
    hz_error err;
    s->render.volume_light_sampling = m;
    s->render.spp = spp;
    s->render.seed = seed;
    struct timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    if (vl_prepare(s, &err) != HZ_OK) return -1;
    clock_gettime(CLOCK_MONOTONIC, &b);
    if (table_s) *table_s = (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec);
    hz_stats st;
    if (hz_render(s, NULL, NULL, &st, &err) != HZ_OK) {
        fprintf(stderr, "fire: %s\n", err.message);
        return -1;
    }
    if (img) {
        const film *f = s->film;
        int e = film_channel(f, "emission.R");
        for (int y = 0; y < f->height; ++y)
            for (int x = 0; x < f->width; ++x)
                for (int c = 0; c < 3; ++c) {
                    size_t i = ((size_t)y * f->width + x) * 3 + c;
                    img[i] = film_mean(f, x, y, c);
                    lit[i] = img[i] - (e >= 0 ? film_mean(f, x, y, e + c) : 0.0);
                }
    }
    return st.render_seconds;
}

/* MSE of x against the reference (r1 + r2)/2, less the reference's own variance, estimated
   from the two independent halves: E[(x − r)²] = MSE(x) + Var(r), Var(r) ≈ (r1 − r2)²/4. */
static double mse(const double *x, const double *r1, const double *r2, size_t n) {
    double se = 0, vr = 0;
    for (size_t i = 0; i < n; ++i) {
        double r = 0.5 * (r1[i] + r2[i]), d = r1[i] - r2[i];
        se += (x[i] - r) * (x[i] - r);
        vr += 0.25 * d * d;
    }
    return fmax((se - vr) / (double)n, 1e-30);
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: fire SCENE.json [SECONDS] [REF_SPP] [WxH]\n");
        return 2;
    }
    double budget = argc > 2 ? atof(argv[2]) : 20.0;
    int ref_spp = argc > 3 ? atoi(argv[3]) : 512;
    hz_overrides ov;
    hz_overrides_init(&ov);
    if (argc > 4 && sscanf(argv[4], "%dx%d", &ov.width, &ov.height) != 2) {
        fprintf(stderr, "fire: bad size %s\n", argv[4]);
        return 2;
    }
    hz_scene *s;
    hz_error err;
    if (hz_scene_load(argv[1], &ov, &s, &err) != HZ_OK) {
        fprintf(stderr, "fire: %s\n", err.message);
        return 2;
    }
    if (film_channel(s->film, "emission.R") < 0)
        fprintf(stderr, "fire: the scene has no emission AOV: \"lit\" is the whole image\n");
    int w = hz_film_width(s), h = hz_film_height(s);
    size_t n = (size_t)w * h * 3;
    double *buf = malloc(sizeof *buf * n * 6), tab;
    if (!buf) return 2;
    double *r1 = buf, *l1 = buf + n, *r2 = buf + 2 * n, *l2 = buf + 3 * n, *img = buf + 4 * n, *lit = buf + 5 * n;
    uint64_t seed = s->render.seed;
    /* the reference: two halves with other seeds, by the estimator the test shows unbiased */
    double tref = render(s, VLIGHTS_VISIBILITY, ref_spp / 2, seed + 1000, r1, l1, NULL);
    tref += render(s, VLIGHTS_VISIBILITY, ref_spp / 2, seed + 2000, r2, l2, NULL);
    if (tref < 0) return 2;
    printf("%s, %dx%d: reference %d spp (visibility, two halves) in %.1f s; %.1f s of render time per estimator\n",
           argv[1], w, h, ref_spp, tref, budget);
    printf("%-11s %6s %9s %9s %12s %12s %12s\n", "estimator", "spp", "seconds", "table s", "RMSE all",
           "RMSE lit", "efficiency");
    double eff0 = 0;
    for (int m = 0; m < 3; ++m) {
        double t4 = render(s, m, 4, seed, NULL, NULL, NULL);
        if (t4 <= 0) return 2;
        int spp = (int)(budget / (t4 / 4) + 0.5);
        if (spp < 1) spp = 1;
        double t = render(s, m, spp, seed, img, lit, &tab);
        if (t < 0) return 2;
        double ma = mse(img, r1, r2, n), ml = mse(lit, l1, l2, n);
        double eff = 1.0 / (ml * t); /* of the lit part, per second */
        if (m == 0) eff0 = eff;
        printf("%-11s %6d %9.2f %9.3f %12.5f %12.5f %11.2fx\n", NAMES[m], spp, t, tab, sqrt(ma), sqrt(ml),
               eff / eff0);
    }
    free(buf);
    hz_scene_free(s);
    return 0;
}
