/* sampling: independent samples against the Sobol sampler (render.sampler), with residual
   ratio tracking or the ray-marching transmittance (render.transmittance), on a scene at
   small resolution: per setting and spp, the RMSE against a reference (an independent
   render of another seed at REF spp, its own noise subtracted), σ per sample √N·RMSE, the
   RMSE over the image's smooth pixels, render seconds and density evaluations per sample
   (side by side in one run, one thread; the reference on two; the ratios are what to read).

   usage: sampling SCENE.json WIDTH HEIGHT [REF_SPP] [SPP...]   (default 1024; 4 16 64 256) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "haze/haze.h"
#include "sampler.h"
#include "scene.h"

static hz_scene *render(const char *path, int w, int h, int spp, int64_t seed, int sampler, int trans, int threads,
                        hz_stats *st) {
    hz_overrides ov;
    hz_overrides_init(&ov);
    ov.width = w;
    ov.height = h;
    ov.spp = spp;
    ov.seed = seed;
    ov.threads = threads;
    hz_scene *s;
    hz_error err;
    if (hz_scene_load(path, &ov, &s, &err) != HZ_OK) {
        fprintf(stderr, "sampling: %s\n", err.message);
        exit(2);
    }
    s->render.sampler = sampler;
    s->render.transmittance = trans;
    if (hz_render(s, NULL, NULL, st, &err) != HZ_OK) {
        fprintf(stderr, "sampling: %s\n", err.message);
        exit(2);
    }
    return s;
}

int main(int argc, char **argv) {
    if (argc < 4) {
        fprintf(stderr, "usage: sampling SCENE.json WIDTH HEIGHT [REF_SPP] [SPP...]\n");
        return 2;
    }
    const char *path = argv[1];
    int w = atoi(argv[2]), h = atoi(argv[3]), ref_spp = argc > 4 ? atoi(argv[4]) : 1024;
    int spps[16] = {4, 16, 64, 256}, nspp = 4;
    if (argc > 5) {
        nspp = 0;
        for (int i = 5; i < argc && nspp < 16; ++i) spps[nspp++] = atoi(argv[i]);
    }
    size_t n = (size_t)w * h;
    double *ref = malloc(n * 3 * sizeof *ref), *refv = malloc(n * 3 * sizeof *refv);
    int *smooth = malloc(n * sizeof *smooth);
    hz_stats st;
    hz_scene *r = render(path, w, h, ref_spp, 1000003, SAMPLER_INDEPENDENT, TRANS_RATIO, 2, &st);
    for (size_t p = 0; p < n; ++p) {
        double m[4], v[4];
        hz_film_pixel(r, (int)(p % w), (int)(p / w), m, v);
        for (int c = 0; c < 3; ++c) {
            ref[p * 3 + c] = m[c];
            refv[p * 3 + c] = v[c];
        }
    }
    hz_scene_free(r);
    /* smooth: the reference's luminance within 10% of its 4 neighbours' mean, and lit */
    double img = 0;
    for (size_t p = 0; p < n; ++p) img += (ref[p * 3] + ref[p * 3 + 1] + ref[p * 3 + 2]) / (3.0 * n);
    int nsmooth = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            size_t p = (size_t)y * w + x;
            smooth[p] = 0;
            if (x == 0 || y == 0 || x == w - 1 || y == h - 1) continue;
            double l = ref[p * 3] + ref[p * 3 + 1] + ref[p * 3 + 2], nb = 0;
            const size_t q[4] = {p - 1, p + 1, p - w, p + w};
            for (int k = 0; k < 4; ++k) nb += (ref[q[k] * 3] + ref[q[k] * 3 + 1] + ref[q[k] * 3 + 2]) / 4;
            smooth[p] = l > 0.3 * img && fabs(l - nb) < 0.1 * l;
            nsmooth += smooth[p];
        }
    printf("%s at %dx%d: reference %d spp (independent, seed 1000003); %d of %zu pixels smooth\n", path, w, h,
           ref_spp, nsmooth, n);
    printf("%-20s %5s %10s %10s %10s %12s %12s\n", "setting", "spp", "RMSE", "sigma/spl", "RMSE smooth", "us/sample",
           "evals/spl");
    const char *names[4] = {"independent+ratio", "sobol+ratio", "independent+march", "sobol+march"};
    const int smp[4] = {SAMPLER_INDEPENDENT, SAMPLER_SOBOL, SAMPLER_INDEPENDENT, SAMPLER_SOBOL};
    const int trn[4] = {TRANS_RATIO, TRANS_RATIO, TRANS_MARCH, TRANS_MARCH};
    for (int k = 0; k < nspp; ++k)
        for (int m = 0; m < 4; ++m) {
            hz_scene *s = render(path, w, h, spps[k], 7, smp[m], trn[m], 1, &st);
            double se = 0, sv = 0, ss = 0, ssv = 0;
            for (size_t p = 0; p < n; ++p) {
                double mm[4], v[4];
                hz_film_pixel(s, (int)(p % w), (int)(p / w), mm, v);
                for (int c = 0; c < 3; ++c) {
                    double d = mm[c] - ref[p * 3 + c];
                    se += d * d;
                    sv += refv[p * 3 + c];
                    if (smooth[p]) {
                        ss += d * d;
                        ssv += refv[p * 3 + c];
                    }
                }
            }
            double mse = fmax(0.0, (se - sv) / (3.0 * n)), mss = nsmooth ? fmax(0.0, (ss - ssv) / (3.0 * nsmooth)) : 0;
            double spl = (double)n * spps[k];
            printf("%-20s %5d %10.5f %10.4f %10.5f %12.2f %12.1f\n", names[m], spps[k], sqrt(mse),
                   sqrt(mse * spps[k]), sqrt(mss), 1e6 * st.render_seconds / spl, (double)st.density_evaluations / spl);
            fflush(stdout);
            hz_scene_free(s);
        }
    free(ref);
    free(refv);
    free(smooth);
    return 0;
}
