/* alpha_noise: per-pixel alpha noise of the alpha pass with delta tracking against ratio
   tracking on one scene, at equal spp, with the cost of each in density evaluations per
   alpha ray (machine-independent), so the two can be compared at equal cost.

   usage: alpha_noise SCENE.json [SPP] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "scene.h"

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: alpha_noise SCENE.json [SPP]\n");
        return 2;
    }
    hz_overrides ov;
    hz_overrides_init(&ov);
    ov.spp = argc > 2 ? atoi(argv[2]) : 16;
    double *mean[2] = {NULL, NULL}, *var[2] = {NULL, NULL}, evals[2];
    int w = 0, h = 0;
    for (int e = 0; e < 2; ++e) {
        hz_scene *s;
        hz_error err;
        if (hz_scene_load(argv[1], &ov, &s, &err) != HZ_OK) {
            fprintf(stderr, "alpha_noise: %s\n", err.message);
            return 2;
        }
        s->render.alpha_estimator = e == 0 ? ALPHA_DELTA : ALPHA_RATIO;
        /* the lighting pass is the same for both: subtract a render without alpha */
        hz_stats st, st0;
        s->render.alpha = 0;
        if (hz_render(s, NULL, NULL, &st0, &err) != HZ_OK) return 2;
        s->render.alpha = 1;
        if (hz_render(s, NULL, NULL, &st, &err) != HZ_OK) return 2;
        w = hz_film_width(s);
        h = hz_film_height(s);
        mean[e] = malloc(sizeof(double) * (size_t)w * h);
        var[e] = malloc(sizeof(double) * (size_t)w * h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                double m[4], v[4];
                hz_film_pixel(s, x, y, m, v);
                mean[e][y * w + x] = m[3];
                var[e][y * w + x] = v[3] * ov.spp; /* per-sample variance */
            }
        evals[e] = (double)(st.density_evaluations - st0.density_evaluations) / (double)st.alpha_rays;
        hz_scene_free(s);
    }
    /* the same pixels for both: where the (smoother) ratio estimate is partly transparent */
    double sd[2] = {0, 0}, v2[2] = {0, 0};
    long n = 0;
    for (int i = 0; i < w * h; ++i) {
        if (mean[1][i] <= 0.02 || mean[1][i] >= 0.98) continue;
        for (int e = 0; e < 2; ++e) {
            sd[e] += sqrt(var[e][i]);
            v2[e] += var[e][i];
        }
        ++n;
    }
    printf("%s at %d spp: alpha over the %ld pixels with 0.02 < alpha < 0.98\n", argv[1], ov.spp, n);
    printf("%-8s %16s %16s %20s\n", "alpha", "mean sd/sample", "evals/alpha ray", "1/(variance·evals)");
    double eff[2];
    for (int e = 0; e < 2; ++e) {
        double mv = v2[e] / (n ? n : 1);
        eff[e] = 1.0 / (mv * (evals[e] > 1e-9 ? evals[e] : 1e-9));
        printf("%-8s %16.4f %16.3f %20.4g\n", e == 0 ? "delta" : "ratio", sd[e] / (n ? n : 1), evals[e], eff[e]);
    }
    printf("ratio over delta at equal cost (density evaluations): %.3gx\n", eff[1] / eff[0]);
    for (int e = 0; e < 2; ++e) {
        free(mean[e]);
        free(var[e]);
    }
    return 0;
}
