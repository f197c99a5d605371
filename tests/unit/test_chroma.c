/* test_chroma: chromatic media (volume scattering and absorption, spectral.h) against numbers
   known independently — an absorbing slab before a white sky gives e^(−σ_c·L) in each channel
   and alpha 1 − mean_c e^(−σ_c·L) (camera rays, both alpha estimators, every accel); a
   chromatic scattering cloud equals, channel by channel, three grey renders each with that
   channel's extinction and albedo; a constant colour grid equals its product with scattering;
   and majorants bound every channel's extinction at 10^5 points of a chromatic grid volume
   whose colour grid goes above 1. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "accel.h"
#include "scene.h"
#include "openvdb.h"
#include "rng.h"
#include "testlib.h"
#include "volume.h"

static const char *ACCELS[] = {"none", "grid", "octree"};

/* ---------------------------------------------------------------- the absorbing slab */

/* Orthographic camera looking down −Z through a slab of thickness L, density 1, density_scale
   k and absorption (1, 2, 3), no scattering, before a white sky. */
static void slab(const char *accel, const char *estimator) {
    const double L = 1, k = 0.5, a[3] = {1, 2, 3};
    const int spp = tl_scaled(256);
    char json[2048];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\","
             "\"render\":{\"width\":16,\"height\":16,\"spp\":%d,\"accel\":\"%s\",\"alpha_estimator\":\"%s\"},"
             "\"camera\":{\"type\":\"orthographic\",\"height\":2,\"transform\":[{\"translate\":[0,0,5]}]},"
             "\"lights\":[{\"type\":\"environment\",\"radiance\":[1,1,1]}],"
             "\"volumes\":[{\"density\":{\"type\":\"constant\",\"value\":1,"
             "\"bounds\":[[-3,-3,%g],[3,3,%g]]},\"density_scale\":%g,\"absorption\":[1,2,3]}]}",
             spp, accel, estimator, -0.5 * L, 0.5 * L, k);
    hz_stats st;
    hz_scene *s = tl_render(tl_write_scene("chroma_slab", json), NULL, &st);
    CHECK(s != NULL, "slab (%s, %s) failed to render", accel, estimator);
    if (!s) return;
    int w = hz_film_width(s), h = hz_film_height(s);
    double sum[4] = {0}, var[4] = {0}, n = (double)w * h;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double m[4], v[4];
            hz_film_pixel(s, x, y, m, v);
            for (int c = 0; c < 4; ++c) {
                sum[c] += m[c];
                var[c] += v[c];
            }
        }
    double tsum = 0;
    for (int c = 0; c < 3; ++c) {
        double expect = exp(-k * a[c] * L), mean = sum[c] / n, se = sqrt(var[c]) / n;
        tsum += expect;
        CHECK(fabs(mean - expect) <= 3 * se + 1e-6, "%s, %s: channel %d: %.5f, expected e^-%g = %.5f (%.2f se)", accel,
              estimator, c, mean, k * a[c] * L, expect, (mean - expect) / se);
    }
    double alpha = 1 - tsum / 3, mean = sum[3] / n, se = sqrt(var[3]) / n;
    if (strcmp(estimator, "delta") == 0) se = sqrt(alpha * (1 - alpha) / (n * spp)); /* Bernoulli(alpha) */
    CHECK(fabs(mean - alpha) <= 3 * se + 1e-6, "%s, %s: alpha %.5f, expected 1 - mean_c e^-σcL = %.5f (%.2f se)", accel,
          estimator, mean, alpha, (mean - alpha) / se);
    hz_scene_free(s);
}

/* ---------------------------------------------------------------- equivalences */

/* The scene of the cloud: a soft sphere of density 1 lit by a sun and a sky, seen from the
   side; MEDIUM is the volume's coefficient keys. */
static hz_scene *cloud(const char *name, const char *medium, const char *density, int spp) {
    char json[4096];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\","
             "\"render\":{\"width\":16,\"height\":16,\"spp\":%d,\"max_depth\":12,\"seed\":%d},"
             "\"camera\":{\"type\":\"perspective\",\"fov\":40,"
             "\"transform\":[{\"look_at\":{\"eye\":[0,0.5,4],\"target\":[0,0,0],\"up\":[0,1,0]}}]},"
             "\"lights\":[{\"type\":\"environment\",\"radiance\":[0.4,0.4,0.4]},"
             "{\"type\":\"distant\",\"direction\":[-0.5,-1,-0.3],\"irradiance\":[3,3,3]}],"
             "\"volumes\":[{\"density\":%s,%s,\"anisotropy\":0.3}]}",
             spp, (int)strlen(name), density, medium);
    hz_stats st;
    hz_scene *s = tl_render(tl_write_scene(name, json), NULL, &st);
    CHECK(s != NULL, "%s failed to render", name);
    return s;
}

/* z-score of the difference of channel ca of a and channel cb of b over the image (the pixel
   differences are independent, of mean 0 when the two estimate the same image). */
static double image_z(const hz_scene *a, int ca, const hz_scene *b, int cb, double *mean_a) {
    int w = hz_film_width(a), h = hz_film_height(a);
    double d = 0, v = 0, sa = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double ma[4], va[4], mb[4], vb[4];
            hz_film_pixel(a, x, y, ma, va);
            hz_film_pixel(b, x, y, mb, vb);
            d += ma[ca] - mb[cb];
            v += va[ca] + vb[cb];
            sa += ma[ca];
        }
    *mean_a = sa / ((double)w * h);
    return v > 0 ? d / sqrt(v) : (d == 0 ? 0 : INFINITY);
}

static const char SPHERE[] = "{\"type\":\"sphere\",\"radius\":1,\"falloff\":0.5,\"value\":1}";

/* Chromatic scattering cloud == per channel, a grey cloud with that channel's extinction and
   albedo (white lights, so one grey channel is the whole answer). */
static void cloud_vs_grey(void) {
    const double k = 2, sc[3] = {0.9, 0.5, 0.15}, ab[3] = {0.1, 0.6, 0.05};
    const int spp = tl_scaled(192);
    char medium[512];
    snprintf(medium, sizeof medium, "\"density_scale\":%g,\"scattering\":[%g,%g,%g],\"absorption\":[%g,%g,%g]", k,
             sc[0], sc[1], sc[2], ab[0], ab[1], ab[2]);
    hz_scene *chroma = cloud("chroma_cloud", medium, SPHERE, spp);
    for (int c = 0; c < 3 && chroma; ++c) {
        double t = sc[c] + ab[c], al = sc[c] / t;
        snprintf(medium, sizeof medium, "\"density_scale\":%.9g,\"albedo\":[%.9g,%.9g,%.9g]", k * t, al, al, al);
        char name[32];
        snprintf(name, sizeof name, "grey_cloud_%d", c);
        hz_scene *grey = cloud(name, medium, SPHERE, spp);
        if (!grey) continue;
        double mean;
        double z = image_z(chroma, c, grey, c, &mean);
        CHECK(fabs(z) <= 3, "channel %d: chromatic cloud and its grey reference differ by %.2f standard errors", c, z);
        CHECK(mean > 0.02, "channel %d: the cloud image is nearly black (%.4f): the test would see nothing", c, mean);
        hz_scene_free(grey);
    }
    hz_scene_free(chroma);
}

/* A .vdb with a density block (8^3 voxels of 1 in the middle of a 12^3 box, 0 around) and a
   vec3 colour grid "Cd" over the whole box: constant (0.5, 1.5, 0.25) when random is 0, else
   random values in [0, 2) per voxel and channel. Voxel size 0.25, centred on the origin. */
static int write_grids(const char *path, int random) {
    enum { R = 12 };
    static float dens[R * R * R], col[3 * R * R * R];
    rng g;
    rng_seed(&g, 5, 0, 0, 0);
    for (int z = 0; z < R; ++z)
        for (int y = 0; y < R; ++y)
            for (int x = 0; x < R; ++x) {
                int i = (z * R + y) * R + x, in = x >= 2 && x < 10 && y >= 2 && y < 10 && z >= 2 && z < 10;
                dens[i] = in ? (random ? 0.2f + rng_f(&g) : 1.0f) : 0.0f;
                col[3 * i] = random ? 2 * rng_f(&g) : 0.5f;
                col[3 * i + 1] = random ? 2 * rng_f(&g) : 1.5f;
                col[3 * i + 2] = random ? 2 * rng_f(&g) : 0.25f;
            }
    ovdb_wgrid gr[2];
    memset(gr, 0, sizeof gr);
    double map[12] = {0.25, 0, 0, -1.5, 0, 0.25, 0, -1.5, 0, 0, 0.25, -1.5};
    gr[0].name = "density";
    gr[0].type = OVDB_W_FLOAT;
    gr[0].values = dens;
    gr[1].name = "Cd";
    gr[1].type = OVDB_W_VEC3S;
    gr[1].values = col;
    for (int k = 0; k < 2; ++k) {
        gr[k].res[0] = gr[k].res[1] = gr[k].res[2] = R;
        memcpy(gr[k].map, map, sizeof map);
    }
    hz_error err;
    memset(&err, 0, sizeof err);
    hz_status st = ovdb_write(path, gr, 2, &err);
    CHECK(st == HZ_OK, "writing %s: %s", path, err.message);
    return st == HZ_OK;
}

/* A constant colour grid C scales scattering: the same image as scattering·C without it. */
static void color_grid_constant(void) {
    char path[512], density[1024];
    snprintf(path, sizeof path, "%s/chroma_const.vdb", HZ_BUILD_DIR);
    if (!write_grids(path, 0)) return;
    snprintf(density, sizeof density, "{\"type\":\"openvdb\",\"file\":\"%s\",\"grid\":\"density\"}", path);
    const int spp = tl_scaled(192);
    hz_scene *a = cloud("chroma_grid", "\"density_scale\":3,\"scattering\":[1.6,0.6,2.4],\"absorption\":[0.2,0.1,0.3],"
                                       "\"color_grid\":\"Cd\"", density, spp);
    hz_scene *b = cloud("chroma_nogrid", "\"density_scale\":3,\"scattering\":[0.8,0.9,0.6],\"absorption\":[0.2,0.1,0.3]",
                        density, spp);
    for (int c = 0; c < 3 && a && b; ++c) {
        double mean, z = image_z(a, c, b, c, &mean);
        CHECK(fabs(z) <= 3, "channel %d: colour grid (0.5, 1.5, 0.25) and scattering times it differ by %.2f se", c, z);
        CHECK(mean > 0.02, "channel %d: nearly black (%.4f)", c, mean);
    }
    hz_scene_free(a);
    hz_scene_free(b);
}

/* ---------------------------------------------------------------- majorants */

/* At points along random rays through a chromatic grid volume with a random colour grid
   (values to 2), every channel's extinction σ̄·ext_c stays within its segment's majorant. */
static void majorants(const char *accel) {
    char path[512], json[2048];
    snprintf(path, sizeof path, "%s/chroma_random.vdb", HZ_BUILD_DIR);
    if (!write_grids(path, 1)) return;
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\",\"render\":{\"width\":4,\"height\":4,\"spp\":1,\"accel\":\"%s\"},"
             "\"camera\":{\"type\":\"perspective\",\"fov\":40,\"transform\":[{\"translate\":[0,0,5]}]},"
             "\"volumes\":[{\"density\":{\"type\":\"openvdb\",\"file\":\"%s\",\"grid\":\"density\"},"
             "\"density_scale\":4,\"scattering\":[1,0.2,0.5],\"absorption\":[0.1,0.5,0.05],\"color_grid\":\"Cd\"},"
             "{\"density\":{\"type\":\"noise\",\"bounds\":[[-1,-1,-1],[1,1,1]]},\"density_scale\":2,"
             "\"absorption\":[0.5,1,2]}]}",
             accel, path);
    hz_scene *s = NULL;
    hz_error err;
    memset(&err, 0, sizeof err);
    hz_status hs = hz_scene_load(tl_write_scene("chroma_majorants", json), NULL, &s, &err);
    CHECK(hs == HZ_OK, "%s: %s", accel, err.message);
    if (hs != HZ_OK) return;
    const aggregate *a = &s->aggregates[0];
    box3 b = a->bounds;
    vec3 c = box_center(b), h = v3_scale(box_size(b), 0.5f);
    rng g;
    rng_seed(&g, 77, 0, 0, 0);
    long points = 0;
    int bad = 0;
    float worst = 0;
    for (int n = 0; points < 100000 && n < 100000; ++n) {
        vec3 in = v3(b.lo.x + 2 * h.x * rng_f(&g), b.lo.y + 2 * h.y * rng_f(&g), b.lo.z + 2 * h.z * rng_f(&g));
        vec3 d;
        do d = v3(2 * rng_f(&g) - 1, 2 * rng_f(&g) - 1, 2 * rng_f(&g) - 1);
        while (v3_len(d) < 0.1f || v3_len(d) > 1);
        d = v3_norm(d);
        vec3 o = v3_madd(c, d, -3 * v3_len(h));
        ray3 r = {o, v3_norm(v3_sub(in, o)), 0.5f};
        walker w;
        w.include_empty = 0;
        walk_begin(&w, a, &r, 0.0f, INFINITY, RAY_CAMERA);
        seg sg;
        while (walk_next(&w, &sg)) {
            for (int q = 0; q < 4; ++q) {
                vec3 p = ray_at(&r, sg.t0 + (sg.t1 - sg.t0) * rng_f(&g));
                vec3 sum = v3s(0);
                for (int v = 0; v < s->nvolumes; ++v) {
                    const volume *vol = &s->volumes[v];
                    uint64_t cnt = 0;
                    float e = vol_extinction(vol, p, r.time, &cnt);
                    vec3 sc, ext;
                    vol_channels(vol, p, r.time, &sc, &ext);
                    sum = v3_add(sum, v3_scale(ext, e));
                }
                float m = v3_maxc(sum);
                if (!(m <= sg.maj * (1 + 1e-6f))) {
                    ++bad;
                    worst = fmaxf(worst, m / sg.maj);
                }
                ++points;
            }
        }
    }
    CHECK(points >= 100000, "%s: only %ld points checked", accel, points);
    CHECK(bad == 0, "%s: %d of %ld points have a channel above their segment's majorant (worst %.4f x)", accel, bad,
          points, worst);
    hz_scene_free(s);
}

int main(void) {
    for (int i = 0; i < 3; ++i) {
        slab(ACCELS[i], "delta");
        slab(ACCELS[i], "ratio");
        majorants(ACCELS[i]);
    }
    cloud_vs_grey();
    color_grid_constant();
    return tl_finish("test_chroma");
}
