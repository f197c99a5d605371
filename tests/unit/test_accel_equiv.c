/* test_accel_equiv: the three accel modes (octree, grid, none) converge to the same image on
   a scene of 24 overlapping volumes of mixed types — constant boxes, hard and soft spheres,
   noise clouds and dense grids, some rotated and scaled, some hidden from a ray class. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "rng.h"
#include "testlib.h"

#define W 20
#define H 14
static double M[3][W * H][4], V[3][W * H][4];

static int volume_json(char *buf, size_t cap, int i, rng *g) {
    float cx = -2.2f + 4.4f * rng_f(g), cy = -1.2f + 2.4f * rng_f(g), cz = -1.0f + 2.0f * rng_f(g);
    float r = 0.3f + 0.6f * rng_f(g);
    const char *vis[4] = {"", ",\"visibility\":{\"camera\":false}", ",\"visibility\":{\"shadow\":false}",
                          ",\"visibility\":{\"indirect\":false}"};
    char dens[1024];
    switch (i % 5) {
    case 0:
        snprintf(dens, sizeof dens, "{\"type\":\"constant\",\"value\":%.3f,\"bounds\":[[%.3f,%.3f,%.3f],[%.3f,%.3f,%.3f]]}",
                 0.3 + rng_f(g), -r, -0.6 * r, -r, r, 0.6 * r, r);
        break;
    case 1:
        snprintf(dens, sizeof dens, "{\"type\":\"sphere\",\"value\":%.3f,\"radius\":%.3f,\"falloff\":0}", 0.5 + 2 * rng_f(g), r);
        break;
    case 2:
        snprintf(dens, sizeof dens, "{\"type\":\"sphere\",\"value\":%.3f,\"radius\":%.3f,\"falloff\":%.3f}", 1 + 2 * rng_f(g), r,
                 0.6 * r);
        break;
    case 3:
        snprintf(dens, sizeof dens,
                 "{\"type\":\"noise\",\"bounds\":[[%.3f,%.3f,%.3f],[%.3f,%.3f,%.3f]],\"frequency\":%.3f,\"seed\":%d}", -r,
                 -r, -r, r, r, r, 1.5 / r, i);
        break;
    default: {
        int n = snprintf(dens, sizeof dens,
                         "{\"type\":\"dense\",\"resolution\":[4,3,2],\"bounds\":[[%.3f,%.3f,%.3f],[%.3f,%.3f,%.3f]],\"values\":[",
                         -r, -r, -r, r, r, r);
        for (int k = 0; k < 24; ++k) n += snprintf(dens + n, sizeof dens - n, "%s%.3f", k ? "," : "", 3 * rng_f(g));
        snprintf(dens + n, sizeof dens - n, "]}");
    }
    }
    return snprintf(buf, cap,
                    "{\"density\":%s,\"density_scale\":%.3f,\"albedo\":[%.2f,%.2f,%.2f],\"anisotropy\":%.2f%s,"
                    "\"transform\":[{\"scale\":[1,%.3f,1]},{\"rotate\":[%.1f,0.3,1,0.2]},{\"translate\":[%.3f,%.3f,%.3f]}]}",
                    dens, 0.5 + rng_f(g), 0.5 + 0.5 * rng_f(g), 0.5 + 0.5 * rng_f(g), 0.5 + 0.5 * rng_f(g),
                    -0.3 + 0.8 * rng_f(g), vis[i % 7 < 4 ? i % 7 : 0], 0.7 + 0.6 * rng_f(g), 360 * rng_f(g), cx, cy, cz);
}

int main(void) {
    static char json[65536];
    const char *accels[3] = {"octree", "grid", "none"};
    for (int a = 0; a < 3; ++a) {
        rng g;
        rng_seed(&g, 2024, 0, 0, 0); /* the same scene for every accel */
        int n = snprintf(json, sizeof json,
                         "{\"format\":\"haze-1\",\"render\":{\"width\":%d,\"height\":%d,\"spp\":256,\"accel\":\"%s\","
                         "\"grid_resolution\":8},"
                         "\"camera\":{\"fov\":50,\"transform\":[{\"translate\":[0,0,5.5]}]},"
                         "\"lights\":[{\"type\":\"distant\",\"direction\":[0.4,-1,-0.6],\"irradiance\":[2.5,2.5,2.5]},"
                         "{\"type\":\"sphere\",\"center\":[-2.5,2,1],\"radius\":0.4,\"radiance\":[6,5,4]},"
                         "{\"type\":\"environment\",\"radiance\":[0.15,0.2,0.3]}],\"volumes\":[",
                         W, H, accels[a]);
        for (int i = 0; i < 24; ++i) {
            if (i) json[n++] = ',';
            n += volume_json(json + n, sizeof json - n, i, &g);
        }
        snprintf(json + n, sizeof json - n, "]}");
        hz_stats st;
        hz_scene *s = tl_render(tl_write_scene("accel_equiv", json), NULL, &st);
        CHECK(s != NULL, "%s renders", accels[a]);
        if (!s) return tl_finish("test_accel_equiv");
        for (int i = 0; i < W * H; ++i) hz_film_pixel(s, i % W, i / W, M[a][i], V[a][i]);
        printf("%s: %.2f density evaluations and %.2f segments per camera ray\n", accels[a],
               (double)st.density_evaluations / st.camera_rays, (double)st.segments / st.camera_rays);
        hz_scene_free(s);
    }
    for (int a = 1; a < 3; ++a) {
        int bad = 0;
        double d[4] = {0}, v[4] = {0};
        for (int i = 0; i < W * H; ++i)
            for (int c = 0; c < 4; ++c) {
                double diff = M[a][i][c] - M[0][i][c], se = sqrt(V[a][i][c] + V[0][i][c]);
                if (fabs(diff) > 4 * se + 1e-6) ++bad;
                d[c] += diff;
                v[c] += V[a][i][c] + V[0][i][c];
            }
        /* 1120 channels at 4 standard errors: about 0.07 expected outside by chance */
        CHECK(bad <= 2, "%s vs octree: %d pixel channels differ by more than 4 standard errors", accels[a], bad);
        for (int c = 0; c < 4; ++c)
            CHECK(fabs(d[c]) <= 4 * sqrt(v[c]), "%s vs octree: channel %d means differ by %g (se %g)", accels[a], c,
                  d[c] / (W * H), sqrt(v[c]) / (W * H));
    }
    return tl_finish("test_accel_equiv");
}
