/* test_estimators: light sampling alone, phase/BSDF sampling alone and their MIS converge to
   the same image (render.light_sampling), for volumes and a diffuse floor under sphere, quad,
   environment and distant lights. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "testlib.h"

#define W 16
static double M[3][W * W][4], V[3][W * W][4];

int main(void) {
    const char *modes[3] = {"mis", "light", "phase"};
    for (int k = 0; k < 3; ++k) {
        char json[4096];
        snprintf(json, sizeof json,
                 "{\"format\":\"haze-1\",\"render\":{\"width\":%d,\"height\":%d,\"spp\":512,\"light_sampling\":\"%s\"},"
                 "\"camera\":{\"fov\":45,\"transform\":[{\"look_at\":{\"eye\":[0,1.5,4],\"target\":[0,0.5,0]}}]},"
                 "\"lights\":[{\"type\":\"sphere\",\"center\":[1.5,2,0.5],\"radius\":0.6,\"radiance\":[4,3,2]},"
                 "{\"type\":\"quad\",\"corner\":[-2,2.5,-1],\"edge_u\":[1.5,0,0],\"edge_v\":[0,0,1.5],\"radiance\":[1,2,3]},"
                 "{\"type\":\"environment\",\"radiance\":[0.2,0.2,0.25]},"
                 "{\"type\":\"distant\",\"direction\":[0.3,-1,-0.2],\"irradiance\":[0.5,0.5,0.5]}],"
                 "\"materials\":{\"floor\":{\"type\":\"diffuse\",\"reflectance\":[0.6,0.6,0.6]}},"
                 "\"shapes\":[{\"type\":\"quad\",\"corner\":[-4,0,4],\"edge_u\":[8,0,0],\"edge_v\":[0,0,-8],"
                 "\"material\":\"floor\"}],"
                 "\"volumes\":[{\"density\":{\"type\":\"sphere\",\"value\":1.2,\"radius\":0.8,\"falloff\":0.4},"
                 "\"albedo\":[0.8,0.8,0.8],\"anisotropy\":0.5,\"transform\":[{\"translate\":[0,0.9,0]}]}]}",
                 W, W, modes[k]);
        hz_scene *s = tl_render(tl_write_scene("estimators", json), NULL, NULL);
        CHECK(s != NULL, "%s renders", modes[k]);
        if (!s) return tl_finish("test_estimators");
        for (int i = 0; i < W * W; ++i) hz_film_pixel(s, i % W, i / W, M[k][i], V[k][i]);
        hz_scene_free(s);
    }
    for (int k = 1; k < 3; ++k) {
        int bad = 0;
        double d[3] = {0}, v[3] = {0};
        for (int i = 0; i < W * W; ++i)
            for (int c = 0; c < 3; ++c) {
                double diff = M[k][i][c] - M[0][i][c], se = sqrt(V[k][i][c] + V[0][i][c]);
                if (fabs(diff) > 5 * se + 1e-5) ++bad;
                d[c] += diff;
                v[c] += V[k][i][c] + V[0][i][c];
            }
        CHECK(bad <= 1, "%s vs mis: %d pixel channels differ by more than 5 standard errors", modes[k], bad);
        for (int c = 0; c < 3; ++c)
            CHECK(fabs(d[c]) <= 4 * sqrt(v[c]), "%s vs mis: channel %d image means differ by %g (se %g)", modes[k], c,
                  d[c] / (W * W), sqrt(v[c]) / (W * W));
    }
    return tl_finish("test_estimators");
}
