/* test_emission: emissive volumes against independent answers — a constant emissive sphere
   seen orthographically (radiance Le·(1 − e^(−σ·chord)), integrated over the pixel filter),
   a NanoVDB emission grid against a quadrature along the ray (the blackbody table itself
   is checked in test_nanovdb), and scattering emitters: deep inside a large emissive medium
   the radiance is Le whatever the albedo (the emission furnace), for colour, blackbody and
   grid emission and every volume-light estimator. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "blackbody.h"
#include "nanovdb.h"
#include "nvdb_write.h"
#include "scene.h"
#include "testlib.h"

/* the renderer's pixel filter: a tent of radius 1 pixel */
static double tent(double u) { return u < -1 || u > 1 ? 0 : 1 - fabs(u); }

static void emissive_sphere(const char *accel) {
    const double R = 1.0, sigma = 1.7, Le[3] = {2.0, 1.0, 0.5};
    const int W = 12;
    const double H = 2.4; /* view height: pixels are H/W wide */
    char json[2048];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\",\"render\":{\"width\":%d,\"height\":%d,\"spp\":128,\"accel\":\"%s\"},"
             "\"camera\":{\"type\":\"orthographic\",\"height\":%g,\"transform\":[{\"translate\":[0,0,5]}]},"
             "\"volumes\":[{\"density\":{\"type\":\"sphere\",\"value\":%g,\"radius\":%g},\"albedo\":[0,0,0],"
             "\"emission\":{\"color\":[%g,%g,%g],\"scale\":1}}]}",
             W, W, accel, H, sigma, R, Le[0], Le[1], Le[2]);
    hz_scene *s = tl_render(tl_write_scene("emissive_sphere", json), NULL, NULL);
    CHECK(s != NULL, "emissive sphere (%s) renders", accel);
    if (!s) return;
    int bad = 0;
    double px = H / W;
    for (int y = 0; y < W; ++y)
        for (int x = 0; x < W; ++x) {
            /* expected pixel value: the analytic radiance under the tent filter */
            double num = 0, den = 0;
            const int K = 40;
            for (int j = 0; j < K; ++j)
                for (int i = 0; i < K; ++i) {
                    double du = -1 + (i + 0.5) * 2.0 / K, dv = -1 + (j + 0.5) * 2.0 / K;
                    double w = tent(du) * tent(dv);
                    double wx = (x + 0.5 + du) * px - H / 2, wy = H / 2 - (y + 0.5 + dv) * px;
                    double r2 = wx * wx + wy * wy;
                    double chord = r2 < R * R ? 2 * sqrt(R * R - r2) : 0;
                    num += w * (1 - exp(-sigma * chord));
                    den += w;
                }
            double f = num / den, m[4], v[4];
            hz_film_pixel(s, x, y, m, v);
            /* albedo 0: each sample is Le or 0, a Bernoulli(f) sample, so its standard error is
               known exactly (the sample variance is unreliable where f is near 1) */
            (void)v;
            for (int c = 0; c < 3; ++c)
                if (fabs(m[c] - Le[c] * f) > 4 * Le[c] * sqrt(f * (1 - f) / 128) + 2e-3 * Le[c]) {
                    if (bad++ < 3)
                        fprintf(stderr, "  pixel %d,%d ch %d: %.4f, expected %.4f\n", x, y, c, m[c], Le[c] * f);
                }
        }
    CHECK(bad == 0, "%s: %d pixel channels off Le·(1 − e^(−σ·chord))", accel, bad);
    hz_scene_free(s);
}

/* smoke1's density doubles as its emission grid; the view is a sliver much narrower than a
   voxel, so the image is one ray, integrated here by quadrature with the grid API */
static void grid_emission(void) {
    char file[4096];
    snprintf(file, sizeof file, "%s/scenes/data/smoke1_blosc.nvdb", HZ_SOURCE_DIR);
    const double k = 0.6, scale = 0.8; /* density_scale (per voxel unit) and emission scale */
    char json[8192];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\",\"render\":{\"width\":4,\"height\":4,\"spp\":512},"
             "\"camera\":{\"type\":\"orthographic\",\"height\":0.002,\"transform\":[{\"translate\":[55.3,60.2,300]}]},"
             "\"volumes\":[{\"density\":{\"type\":\"nanovdb\",\"file\":\"%s\"},\"density_scale\":%g,"
             "\"albedo\":[0,0,0],\"emission\":{\"grid\":\"density\",\"color\":[1,0.5,0.25],\"scale\":%g}}]}",
             file, k, scale);
    hz_scene *s = tl_render(tl_write_scene("grid_emission", json), NULL, NULL);
    CHECK(s != NULL, "grid emission renders");
    if (!s) return;
    double sum[3] = {0}, var[3] = {0};
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x) {
            double m[4], v[4];
            hz_film_pixel(s, x, y, m, v);
            for (int c = 0; c < 3; ++c) { sum[c] += m[c] / 16; var[c] += v[c] / 256; }
        }
    hz_scene_free(s);
    nvdb_grid *g;
    hz_error err;
    CHECK(nvdb_grid_open(file, "density", NVDB_SCALAR, &g, &err) == HZ_OK, "open: %s", err.message);
    if (!g) return;
    box3 b = nvdb_grid_bounds(g);
    double L = 0, T = 1, dt = 0.01;
    for (double z = b.hi.z; z > b.lo.z; z -= dt) {
        float d = nvdb_grid_sample(g, v3(55.3f, 60.2f, (float)(z - 0.5 * dt)));
        double sig = k * d, e = scale * d;
        /* exact on a piece of constant σ: emission σ·E·∫T = E·(1 − e^(−σ dt))·T */
        L += T * e * (1 - exp(-sig * dt));
        T *= exp(-sig * dt);
    }
    nvdb_grid_close(g);
    const double col[3] = {1, 0.5, 0.25};
    for (int c = 0; c < 3; ++c)
        CHECK(fabs(sum[c] - col[c] * L) <= 4 * sqrt(var[c]) + 3e-3 * col[c] * L + 1e-6,
              "grid emission channel %d: %.5f, quadrature %.5f (se %.2g)", c, sum[c], col[c] * L, sqrt(var[c]));
    CHECK(L > 0.05, "the test ray must cross emitting smoke (L = %g)", L);
}

/* ---------------------------------------------------------------- the emission furnace */

/* A NanoVDB file of three grids constant over [-20, 20]^3 (voxel 1, the 5^3 lower-node tiles
   of 8^3 voxels that cover it active): density 2.5, temperature 3000 K and heat 2. */
static const char *furnace_grids(void) {
    static char path[4096];
    snprintf(path, sizeof path, "%s/test_emission_tmp_furnace.nvdb", HZ_BUILD_DIR);
    static nw_tile tl[3][125];
    const char *names[3] = {"density", "temperature", "heat"};
    const float value[3] = {2.5f, 3000, 2};
    const double origin[3] = {-20, -20, -20};
    nw_grid g[3];
    for (int k = 0; k < 3; ++k) {
        int n = 0;
        for (int x = 0; x < 5; ++x)
            for (int y = 0; y < 5; ++y)
                for (int z = 0; z < 5; ++z) tl[k][n++] = (nw_tile){x << 8 | y << 4 | z, {value[k], 0, 0}};
        g[k] = nw_make(names[k], 0, NULL, 0, tl[k], n, 1.0, origin);
    }
    CHECK(nw_write(path, g, 3, 1), "writing %s", path);
    for (int k = 0; k < 3; ++k) free(g[k].data);
    return path;
}

/* A camera at the centre of an emissive medium of optical radius 50 (the grids: about 49,
   trilinear interpolation fading the last voxel), albedo (0.2, 0.5, 0.8), no lights: L = Le
   solves the transfer equation, since the medium loses σt·Le per unit length and gains σa·Le
   by emission and σs·Le by in-scattering; light diffuses out of such a medium over
   1/√(3·(1 − a)) ≈ 1.3 mean free paths at albedo 0.8, so paths leave it with probability
   far below the test's resolution. Emitting σt·Le instead of σa·Le would give
   Le/(1 − albedo): 1.25, 2 and 5 × Le. */
static void emission_furnace(const char *kind, const char *mode, double g) {
    const double albedo[3] = {0.2, 0.5, 0.8};
    double Le[3] = {1.5, 1.0, 0.5};
    char volume[1024];
    if (!strcmp(kind, "color")) {
        snprintf(volume, sizeof volume,
                 "\"density\":{\"type\":\"constant\",\"value\":1,\"bounds\":[[-50,-50,-50],[50,50,50]]},"
                 "\"emission\":{\"color\":[%g,%g,%g],\"scale\":1}",
                 Le[0], Le[1], Le[2]);
    } else if (!strcmp(kind, "blackbody")) {
        snprintf(volume, sizeof volume,
                 "\"density\":{\"type\":\"nanovdb\",\"file\":\"%s\"},"
                 "\"emission\":{\"grid\":\"temperature\",\"mode\":\"blackbody\",\"scale\":1.5}",
                 furnace_grids());
        vec3 bb = bb_rgb(3000);
        Le[0] = 1.5 * bb.x;
        Le[1] = 1.5 * bb.y;
        Le[2] = 1.5 * bb.z;
    } else {
        snprintf(volume, sizeof volume,
                 "\"density\":{\"type\":\"nanovdb\",\"file\":\"%s\"},"
                 "\"emission\":{\"grid\":\"heat\",\"color\":[%g,%g,%g],\"scale\":0.5}",
                 furnace_grids(), Le[0], Le[1], Le[2]); /* heat 2 × scale 0.5: Le = color */
    }
    const int spp = tl_scaled(64);
    char json[8192];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\",\"render\":{\"width\":8,\"height\":8,\"spp\":%d,\"max_depth\":1000,"
             "\"volume_light_sampling\":\"%s\"},\"camera\":{\"fov\":90},"
             "\"volumes\":[{%s,\"albedo\":[%g,%g,%g],\"anisotropy\":%g}]}",
             spp, mode, volume, albedo[0], albedo[1], albedo[2], g);
    hz_scene *s = tl_render(tl_write_scene("emission_furnace", json), NULL, NULL);
    CHECK(s != NULL, "emission furnace (%s, %s) renders", kind, mode);
    if (!s) return;
    CHECK((s->nvlights == 1) == (strcmp(mode, "collision") != 0), "%s, %s: %d volume lights", kind, mode,
          s->nvlights);
    double sum[3] = {0}, var[3] = {0};
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
            double m[4], v[4];
            hz_film_pixel(s, x, y, m, v);
            for (int c = 0; c < 3; ++c) {
                sum[c] += m[c] / 64;
                var[c] += v[c] / (64.0 * 64.0);
            }
        }
    hz_scene_free(s);
    for (int c = 0; c < 3; ++c) {
        double se = sqrt(var[c]), z = (sum[c] - Le[c]) / (se + 1e-30);
        CHECK(fabs(sum[c] - Le[c]) <= 4 * se + 1e-6 * Le[c],
              "emission furnace (%s, %s, g %g), albedo %g: radiance %.5f, expected Le = %.5f (%.2f se)", kind, mode, g,
              albedo[c], sum[c], Le[c], z);
        printf("  emission furnace %s, %s, g %g, albedo %g: %.5f, Le %.5f (%+.2f se)\n", kind, mode, g, albedo[c],
               sum[c], Le[c], z);
    }
}

int main(void) {
    emissive_sphere("octree");
    emissive_sphere("none");
    grid_emission();
    const char *modes[3] = {"collision", "nee", "visibility"};
    for (int m = 0; m < 3; ++m) emission_furnace("color", modes[m], m == 1 ? 0.6 : 0.0);
    emission_furnace("blackbody", "visibility", 0.0);
    emission_furnace("blackbody", "collision", 0.0);
    emission_furnace("grid", "nee", 0.0);
    return tl_finish("test_emission");
}
