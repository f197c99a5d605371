/* test_accel_equiv: the three accel modes (octree, grid, none) converge to the same image on
   a scene of 24 overlapping volumes of mixed types — constant boxes, hard and soft spheres,
   noise clouds and dense grids, some rotated and scaled, some hidden from a ray class — and
   on a scene whose majorants are tight (constant boxes and hard spheres apart), where a
   majorant too low shows in the image; and along rays of the first scene every segment each
   mode yields bounds the true extinction and lists every volume that is non-zero there. The
   first scene also renders with an octree whose node budget (octree.max_bytes) binds, which
   must agree with the grid, and with one built by the threshold rule. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "accel.h"
#include "scene.h"
#include "rng.h"
#include "testlib.h"
#include "volume.h"

#define W 20
#define H 14
#define NA 5 /* octree, grid, none, then the budget-bound and the threshold-rule octrees */
static double M[NA][W * H][4], V[NA][W * H][4];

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

/* Images a and b agree: at most `allowed` of the pixel channels past 4 standard errors, each
   channel's image mean within 4, and χ² = Σ d²/v over the pixel channels whose both
   estimates rest on enough samples within 6 of its standard deviations of their count. */
static void compare(const char *label, double (*ma)[4], double (*va)[4], double (*mb)[4], double (*vb)[4], int n,
                    int allowed) {
    int bad = 0, nchi = 0;
    double d[4] = {0}, v[4] = {0}, chi2 = 0;
    for (int i = 0; i < n; ++i)
        for (int c = 0; c < 4; ++c) {
            double diff = ma[i][c] - mb[i][c], var = va[i][c] + vb[i][c];
            if (fabs(diff) > 4 * sqrt(var) + 1e-6) ++bad;
            d[c] += diff;
            v[c] += var;
            /* a pixel whose sample variance is tiny holds rare events: its χ² term has a heavy
               tail, so it is left to the other checks */
            if (var > 1e-6) {
                chi2 += diff * diff / var;
                ++nchi;
            }
        }
    CHECK(bad <= allowed, "%s: %d pixel channels differ by more than 4 standard errors", label, bad);
    for (int c = 0; c < 4; ++c)
        CHECK(fabs(d[c]) <= 4 * sqrt(v[c]), "%s: channel %d means differ by %g (%.2f se)", label, c, d[c] / n,
              d[c] / sqrt(v[c]));
    CHECK(chi2 <= nchi + 6 * sqrt(2.0 * nchi), "%s: χ² %.1f over %d pixel channels", label, chi2, nchi);
    printf("  %s: %d channels past 4 se, channel means %+.2f %+.2f %+.2f %+.2f se, χ² %.0f/%d\n", label, bad,
           d[0] / sqrt(v[0]), d[1] / sqrt(v[1]), d[2] / sqrt(v[2]), d[3] / sqrt(v[3]), chi2, nchi);
}

/* Walks 3000 rays per class through the loaded scene's global aggregate (from outside toward
   a point inside, or from a point inside) and checks at 4 points of every segment that the
   true extinction of the volumes the class sees lies in [min, maj] and that every volume
   non-zero there is on the segment's list. A majorant too low breaks delta tracking where
   the density comes near it, which an image shows only where that is common. */
static void majorants(const hz_scene *s, const char *accel) {
    const aggregate *a = &s->aggregates[0];
    box3 b = a->bounds;
    vec3 c = box_center(b), h = v3_scale(box_size(b), 0.5f);
    rng g;
    rng_seed(&g, 77, 0, 0, 0);
    long points = 0;
    int bad_max = 0, bad_min = 0, bad_list = 0;
    for (int n = 0; n < 3000; ++n) {
        vec3 in = v3(b.lo.x + 2 * h.x * rng_f(&g), b.lo.y + 2 * h.y * rng_f(&g), b.lo.z + 2 * h.z * rng_f(&g));
        vec3 d;
        do d = v3(2 * rng_f(&g) - 1, 2 * rng_f(&g) - 1, 2 * rng_f(&g) - 1);
        while (v3_len(d) < 0.1f || v3_len(d) > 1);
        d = v3_norm(d);
        ray3 r = {n % 2 ? in : v3_madd(c, d, -3 * v3_len(h)), n % 2 ? d : v3_norm(v3_sub(in, v3_madd(c, d, -3 * v3_len(h)))),
                  0.5f};
        for (int cls = 0; cls < RAY_CLASSES; ++cls) {
            walker w;
            w.include_empty = 0;
            walk_begin(&w, a, &r, 0.0f, INFINITY, cls);
            seg sg;
            while (walk_next(&w, &sg)) {
                for (int q = 0; q < 4; ++q) {
                    float t = sg.t0 + (sg.t1 - sg.t0) * rng_f(&g);
                    vec3 p = ray_at(&r, t);
                    float truth = 0;
                    for (int v = 0; v < s->nvolumes; ++v) {
                        const volume *vol = &s->volumes[v];
                        uint64_t cnt = 0;
                        float e = (vol->visibility & (1u << cls)) ? vol_extinction(vol, p, r.time, &cnt) : 0.0f;
                        truth += e;
                        int listed = 0;
                        for (uint32_t k = 0; k < sg.nvols; ++k) listed |= sg.vols[k] == (uint32_t)v;
                        if (e > 0 && !listed) ++bad_list;
                    }
                    bad_max += !(truth <= sg.maj * (1 + 1e-6f));
                    bad_min += !(truth >= sg.min * (1 - 1e-6f));
                    ++points;
                }
            }
        }
    }
    CHECK(points > 10000, "%s: only %ld points checked", accel, points);
    CHECK(bad_max == 0, "%s: %d of %ld points above their segment's majorant", accel, bad_max, points);
    CHECK(bad_min == 0, "%s: %d of %ld points below their segment's minorant", accel, bad_min, points);
    CHECK(bad_list == 0, "%s: %d non-zero volumes missing from segment lists", accel, bad_list);
}

/* The tight scene: six constant boxes of extinction 0.5 to 3 and two hard spheres, apart, in
   an orthographic view; the octree's and grid's majorants equal the density inside them,
   the global majorant of "none" is their sum. */
#define TW 24
#define TH 12
static double TM[3][TW * TH][4], TV[3][TW * TH][4];

static void tight(const char *accel, int a) {
    char json[8192];
    int n = snprintf(json, sizeof json,
                     "{\"format\":\"haze-1\",\"render\":{\"width\":%d,\"height\":%d,\"spp\":%d,\"accel\":\"%s\","
                     "\"grid_resolution\":8},"
                     "\"camera\":{\"type\":\"orthographic\",\"height\":3,\"transform\":[{\"translate\":[0,0,5]}]},"
                     "\"lights\":[{\"type\":\"distant\",\"direction\":[0.3,-0.5,-1],\"irradiance\":[2,2,2]},"
                     "{\"type\":\"environment\",\"radiance\":[0.2,0.2,0.2]}],\"volumes\":[",
                     TW, TH, tl_scaled(1024), accel);
    for (int i = 0; i < 6; ++i)
        n += snprintf(json + n, sizeof json - n,
                      "%s{\"density\":{\"type\":\"constant\",\"value\":%g,\"bounds\":[[%g,-1.4,-0.4],[%g,-0.1,0.4]]},"
                      "\"albedo\":[0.6,0.6,0.6]}",
                      i ? "," : "", 0.5 + 0.5 * i, -2.9 + i, -2.1 + i);
    snprintf(json + n, sizeof json - n,
             ",{\"density\":{\"type\":\"sphere\",\"value\":2,\"radius\":0.6},\"albedo\":[0.6,0.6,0.6],"
             "\"transform\":[{\"translate\":[-1.2,0.75,0]}]},"
             "{\"density\":{\"type\":\"sphere\",\"value\":1,\"radius\":0.6},\"albedo\":[0.6,0.6,0.6],"
             "\"transform\":[{\"translate\":[1.2,0.75,0]}]}]}");
    hz_scene *s = tl_render(tl_write_scene("accel_tight", json), NULL, NULL);
    CHECK(s != NULL, "tight scene (%s) renders", accel);
    if (!s) return;
    for (int i = 0; i < TW * TH; ++i) hz_film_pixel(s, i % TW, i / TW, TM[a][i], TV[a][i]);
    hz_scene_free(s);
}

int main(void) {
    static char json[65536];
    const char *accels[NA] = {"octree", "grid", "none", "octree", "octree"};
    /* the budget: a few hundred nodes of the thousands the cost model wants here */
    const char *octree[NA] = {"", "", "", ",\"octree\":{\"max_bytes\":8000}", ",\"octree\":{\"threshold\":1.442}"};
    const char *names[NA] = {"octree", "grid", "none", "budget-bound octree", "threshold-rule octree"};
    for (int a = 0; a < NA; ++a) {
        rng g;
        rng_seed(&g, 2024, 0, 0, 0); /* the same scene for every accel */
        int n = snprintf(json, sizeof json,
                         "{\"format\":\"haze-1\",\"render\":{\"width\":%d,\"height\":%d,\"spp\":%d,\"accel\":\"%s\","
                         "\"grid_resolution\":8%s},"
                         "\"camera\":{\"fov\":50,\"transform\":[{\"translate\":[0,0,5.5]}]},"
                         "\"lights\":[{\"type\":\"distant\",\"direction\":[0.4,-1,-0.6],\"irradiance\":[2.5,2.5,2.5]},"
                         "{\"type\":\"sphere\",\"center\":[-2.5,2,1],\"radius\":0.4,\"radiance\":[6,5,4]},"
                         "{\"type\":\"environment\",\"radiance\":[0.15,0.2,0.3]}],\"volumes\":[",
                         W, H, tl_scaled(256), accels[a], octree[a]);
        for (int i = 0; i < 24; ++i) {
            if (i) json[n++] = ',';
            n += volume_json(json + n, sizeof json - n, i, &g);
        }
        snprintf(json + n, sizeof json - n, "]}");
        hz_stats st;
        hz_scene *s = tl_render(tl_write_scene("accel_equiv", json), NULL, &st);
        CHECK(s != NULL, "%s renders", names[a]);
        if (!s) return tl_finish("test_accel_equiv");
        for (int i = 0; i < W * H; ++i) hz_film_pixel(s, i % W, i / W, M[a][i], V[a][i]);
        printf("%s: %.2f density evaluations and %.2f segments per camera ray\n", names[a],
               (double)st.density_evaluations / st.camera_rays, (double)st.segments / st.camera_rays);
        int warned = hz_scene_warning_count(s) > 0 && strstr(hz_scene_warning(s, 0), "octree.max_bytes") != NULL;
        CHECK(warned == (a == 3), "%s: %s", names[a], warned ? hz_scene_warning(s, 0) : "no budget warning");
        majorants(s, names[a]);
        hz_scene_free(s);
        if (a < 3) tight(accels[a], a);
    }
    /* 1120 channels at 4 standard errors: about 0.07 expected outside by chance */
    compare("grid vs octree", M[1], V[1], M[0], V[0], W * H, 2);
    compare("none vs octree", M[2], V[2], M[0], V[0], W * H, 2);
    compare("budget-bound octree vs grid", M[3], V[3], M[1], V[1], W * H, 2);
    compare("threshold-rule octree vs octree", M[4], V[4], M[0], V[0], W * H, 2);
    compare("tight scene, grid vs none", TM[1], TV[1], TM[2], TV[2], TW * TH, 2);
    compare("tight scene, octree vs none", TM[0], TV[0], TM[2], TV[2], TW * TH, 2);
    return tl_finish("test_accel_equiv");
}
