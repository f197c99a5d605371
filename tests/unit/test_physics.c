/* test_physics: analytic checks of the renderer — slab alpha against 1 − e^(−σL), black
   albedo-0 slabs, white furnaces (multiple scattering and NEE together), determinism
   across thread counts — for every accel mode. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "testlib.h"

static const char *ACCELS[] = {"none", "grid", "octree"};
#define NACCELS 3

/* Orthographic camera looking down −Z through a slab of thickness L and extinction sigma. */
static void slab_case(const char *accel, double sigma, double L, const char *estimator) {
    char json[2048];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\","
             "\"render\":{\"width\":16,\"height\":16,\"spp\":64,\"accel\":\"%s\",\"alpha_estimator\":\"%s\"},"
             "\"camera\":{\"type\":\"orthographic\",\"height\":2,\"transform\":[{\"translate\":[0,0,5]}]},"
             "\"lights\":[{\"type\":\"distant\",\"direction\":[0,0,-1],\"irradiance\":[1,1,1]}],"
             "\"volumes\":[{\"density\":{\"type\":\"constant\",\"value\":%.17g,"
             "\"bounds\":[[-3,-3,%.17g],[3,3,%.17g]]},\"albedo\":[0,0,0]}]}",
             accel, estimator, sigma, -0.5 * L, 0.5 * L);
    const char *path = tl_write_scene("slab", json);
    hz_stats st;
    hz_scene *s = tl_render(path, NULL, &st);
    CHECK(s != NULL, "slab scene (%s) failed to render", accel);
    if (!s) return;
    int w = hz_film_width(s), h = hz_film_height(s);
    double sum = 0, rgb = 0, var = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double m[4], v[4];
            hz_film_pixel(s, x, y, m, v);
            sum += m[3];
            var += v[3];
            rgb += fabs(m[0]) + fabs(m[1]) + fabs(m[2]);
        }
    double n = (double)w * h;
    double mean = sum / n;
    double expect = 1.0 - exp(-sigma * L);
    /* standard error of the image mean: from the per-pixel variances of their means */
    double se = sqrt(var) / n;
    if (strcmp(estimator, "delta") == 0) {
        /* a delta-tracking alpha sample is Bernoulli(expect): its standard error is known */
        se = sqrt(expect * (1 - expect) / (n * 64));
    }
    CHECK(fabs(mean - expect) <= 4 * se + 1e-6, "accel %s, %s, sigma*L=%g: mean alpha %.6f, expected %.6f (se %.2g)",
          accel, estimator, sigma * L, mean, expect, se);
    CHECK(rgb == 0.0, "accel %s: albedo-0 slab has colour %g (must be 0)", accel, rgb);
    hz_scene_free(s);
}

/* An albedo-1 sphere inside a constant environment of radiance 1: every pixel is 1. */
static void furnace_case(const char *accel, double g, double density) {
    char json[2048];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\","
             "\"render\":{\"width\":12,\"height\":12,\"spp\":256,\"max_depth\":100000,\"accel\":\"%s\"},"
             "\"camera\":{\"fov\":40,\"transform\":[{\"translate\":[0,0,4]}]},"
             "\"lights\":[{\"type\":\"environment\",\"radiance\":[1,1,1]}],"
             "\"volumes\":[{\"density\":{\"type\":\"sphere\",\"value\":%.17g,\"radius\":1,\"falloff\":0.3},"
             "\"albedo\":[1,1,1],\"anisotropy\":%.17g},"
             "{\"density\":{\"type\":\"noise\",\"bounds\":[[-1,-1,-1],[1,1,1]],\"frequency\":2},"
             "\"density_scale\":2,\"albedo\":[1,1,1],\"anisotropy\":%.17g,\"transform\":[{\"translate\":[0.4,0,0]}]}]}",
             accel, density, g, -g);
    const char *path = tl_write_scene("furnace", json);
    hz_stats st;
    hz_scene *s = tl_render(path, NULL, &st);
    CHECK(s != NULL, "furnace scene (%s) failed to render", accel);
    if (!s) return;
    int w = hz_film_width(s), h = hz_film_height(s), bad = 0;
    double sum = 0, var = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double m[4], v[4];
            hz_film_pixel(s, x, y, m, v);
            for (int c = 0; c < 3; ++c) {
                double se = sqrt(v[c]);
                if (fabs(m[c] - 1.0) > 4 * se + 1e-5) {
                    ++bad;
                    if (bad < 5) fprintf(stderr, "  pixel %d,%d ch %d: %.5f (se %.3g)\n", x, y, c, m[c], se);
                }
            }
            sum += m[1];
            var += v[1];
        }
    double n = (double)w * h;
    double mean = sum / n, se = sqrt(var) / n;
    CHECK(bad == 0, "accel %s, g=%g: %d pixel channels off 1 by more than 4 standard errors", accel, g, bad);
    CHECK(fabs(mean - 1.0) <= 4 * se + 1e-5, "accel %s, g=%g: image mean %.5f, expected 1 (se %.2g)", accel, g,
          mean, se);
    CHECK(st.real_collisions > 0 && st.shadow_rays > 0, "furnace must scatter and use NEE");
    hz_scene_free(s);
}

static void determinism_case(const char *accel) {
    char json[2048];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\","
             "\"render\":{\"width\":24,\"height\":16,\"spp\":8,\"accel\":\"%s\"},"
             "\"camera\":{\"fov\":50,\"transform\":[{\"look_at\":{\"eye\":[0,1,5],\"target\":[0,0,0]}}]},"
             "\"lights\":[{\"type\":\"distant\",\"direction\":[1,-1,-0.5],\"irradiance\":[3,3,3]},"
             "{\"type\":\"sphere\",\"center\":[2,2,0],\"radius\":0.3,\"radiance\":[5,4,3]},"
             "{\"type\":\"environment\",\"radiance\":[0.2,0.3,0.5]}],"
             "\"volumes\":[{\"density\":{\"type\":\"noise\",\"bounds\":[[-2,-1,-1],[2,1,1]]},"
             "\"density_scale\":3,\"albedo\":[0.9,0.8,0.7],\"anisotropy\":0.4}]}",
             accel);
    const char *path = tl_write_scene("determinism", json);
    hz_overrides o1, o2;
    hz_overrides_init(&o1);
    hz_overrides_init(&o2);
    o1.threads = 1;
    o2.threads = 2;
    hz_scene *a = tl_render(path, &o1, NULL), *b = tl_render(path, &o2, NULL);
    CHECK(a && b, "determinism scene (%s) failed to render", accel);
    if (a && b) {
        int diff = 0;
        double total = 0;
        for (int y = 0; y < hz_film_height(a); ++y)
            for (int x = 0; x < hz_film_width(a); ++x) {
                double ma[4], va[4], mb[4], vb[4];
                hz_film_pixel(a, x, y, ma, va);
                hz_film_pixel(b, x, y, mb, vb);
                diff += memcmp(ma, mb, sizeof ma) != 0;
                total += ma[0];
            }
        CHECK(diff == 0, "accel %s: %d pixels differ between 1 and 2 threads", accel, diff);
        CHECK(total > 0, "determinism scene must not be black");
    }
    hz_scene_free(a);
    hz_scene_free(b);
}

int main(void) {
    const double taus[3] = {0.1, 1.0, 3.0};
    for (int a = 0; a < NACCELS; ++a) {
        for (int i = 0; i < 3; ++i) {
            slab_case(ACCELS[a], taus[i] / 0.5, 0.5, "delta");
            slab_case(ACCELS[a], taus[i] / 2.0, 2.0, "ratio");
        }
        furnace_case(ACCELS[a], 0.0, 2.0);
        furnace_case(ACCELS[a], 0.6, 4.0);
        determinism_case(ACCELS[a]);
    }
    return tl_finish("test_physics");
}
