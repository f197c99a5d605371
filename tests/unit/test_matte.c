/* test_matte: analytic alpha and colour through homogeneous slabs with matte holdouts
   (in front, behind, overlapping), camera-invisible volumes, light links against a
   single-light scene, and the AOV split radiance = emission + direct + indirect. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <stdlib.h>
#include "film.h"
#include "testlib.h"

#define HEAD_FMT                                                                                  \
    "{\"format\":\"haze-1\",\"render\":{\"width\":16,\"height\":16,\"spp\":%d,\"accel\":\"%s\"," \
    "\"alpha_estimator\":\"%s\"%s},"                                                              \
    "\"camera\":{\"type\":\"orthographic\",\"height\":2,\"transform\":[{\"translate\":[0,0,5]}]},"

static const char *ACCELS[] = {"octree", "grid", "none"};

/* A slab between z0 and z1 (the camera looks down −Z from z = 5, so larger z is nearer). */
static int slab(char *buf, size_t n, double sigma, double z0, double z1, int matte, const char *extra) {
    return snprintf(buf, n,
                    "{\"density\":{\"type\":\"constant\",\"value\":%.17g,\"bounds\":[[-3,-3,%.17g],[3,3,%.17g]]},"
                    "\"matte\":%s%s%s}",
                    sigma, z0, z1, matte ? "true" : "false", strstr(extra, "albedo") ? "" : ",\"albedo\":[0,0,0]",
                    extra);
}

typedef struct image_mean { double m[4], se[4]; } image_mean;

static int render_mean(const char *name, const char *json, image_mean *out, hz_stats *st) {
    const char *path = tl_write_scene(name, json);
    hz_stats local;
    hz_scene *s = tl_render(path, NULL, st ? st : &local);
    CHECK(s != NULL, "%s: scene failed to render", name);
    if (!s) return 0;
    int w = hz_film_width(s), h = hz_film_height(s);
    double sum[4] = {0}, var[4] = {0};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double m[4], v[4];
            hz_film_pixel(s, x, y, m, v);
            for (int c = 0; c < 4; ++c) { sum[c] += m[c]; var[c] += v[c]; }
        }
    double n = (double)w * h;
    for (int c = 0; c < 4; ++c) {
        out->m[c] = sum[c] / n;
        out->se[c] = sqrt(var[c]) / n;
    }
    hz_scene_free(s);
    return 1;
}

static void alpha_case(const char *accel, const char *est, const char *name, double sm, double sn, double L,
                       int arrangement) {
    char a[512], b[512], json[4096];
    double expect, Tm = exp(-sm * L), Tn = exp(-sn * L);
    if (arrangement == 0) { /* matte in front of the non-matte slab */
        slab(a, sizeof a, sm, 0.5, 0.5 + L, 1, "");
        slab(b, sizeof b, sn, -0.5 - L, -0.5, 0, "");
        expect = Tm * (1 - Tn);
    } else if (arrangement == 1) { /* matte behind */
        slab(a, sizeof a, sm, -0.5 - L, -0.5, 1, "");
        slab(b, sizeof b, sn, 0.5, 0.5 + L, 0, "");
        expect = 1 - Tn;
    } else { /* overlapping over the same length */
        slab(a, sizeof a, sm, -0.5 * L, 0.5 * L, 1, "");
        slab(b, sizeof b, sn, -0.5 * L, 0.5 * L, 0, "");
        expect = sn / (sm + sn) * (1 - exp(-(sm + sn) * L));
    }
    snprintf(json, sizeof json, HEAD_FMT "\"volumes\":[%s,%s]}", 64, accel, est, "", a, b);
    image_mean im;
    if (!render_mean(name, json, &im, NULL)) return;
    double se = im.se[3];
    if (strcmp(est, "delta") == 0) se = sqrt(expect * (1 - expect) / (16.0 * 16 * 64));
    CHECK(fabs(im.m[3] - expect) <= 4 * se + 1e-6, "%s %s %s: alpha %.5f, expected %.5f (se %.2g)", accel, est,
          name, im.m[3], expect, se);
    CHECK(im.m[0] == 0 && im.m[1] == 0 && im.m[2] == 0, "%s %s %s: black slabs must give colour 0", accel, est,
          name);
}

/* Colour behind a matte slab is attenuated by Tm: an emissive albedo-0 slab behind it. */
static void colour_behind_matte(const char *accel) {
    char a[512], b[512], json[4096];
    double sm = 0.7, sn = 1.3, L = 1.0, Le = 2.0;
    slab(a, sizeof a, sm, 0.5, 0.5 + L, 1, "");
    slab(b, sizeof b, sn, -0.5 - L, -0.5, 0, ",\"emission\":{\"color\":[1,0.5,0.25],\"scale\":2}");
    snprintf(json, sizeof json, HEAD_FMT "\"volumes\":[%s,%s]}", 64, accel, "delta", "", a, b);
    image_mean im;
    if (!render_mean("behind_matte", json, &im, NULL)) return;
    double expect = exp(-sm * L) * Le * (1 - exp(-sn * L));
    CHECK(fabs(im.m[0] - expect) <= 4 * im.se[0] + 1e-6, "%s: colour behind matte %.5f, expected %.5f (se %.2g)",
          accel, im.m[0], expect, im.se[0]);
    CHECK(fabs(im.m[2] - 0.25 * expect) <= 4 * im.se[2] + 1e-6, "%s: blue behind matte %.5f, expected %.5f",
          accel, im.m[2], 0.25 * expect);
}

/* A matte-only slab: colour 0 and alpha 0, even lit, with an emitter behind it removed too. */
static void matte_only(const char *accel, const char *est) {
    char a[512], json[4096];
    slab(a, sizeof a, 2.0, -0.5, 0.5, 1, ",\"albedo\":[0.9,0.9,0.9]");
    snprintf(json, sizeof json,
             HEAD_FMT "\"lights\":[{\"type\":\"distant\",\"direction\":[0.3,-1,-0.4],\"irradiance\":[2,2,2]}],"
                      "\"volumes\":[%s]}",
             64, accel, est, "", a);
    image_mean im;
    if (!render_mean("matte_only", json, &im, NULL)) return;
    CHECK(im.m[0] == 0 && im.m[1] == 0 && im.m[2] == 0, "%s: matte-only slab has colour %g", accel, im.m[0]);
    CHECK(fabs(im.m[3]) < 1e-6, "%s %s: matte-only slab has alpha %g", accel, est, im.m[3]);
}

/* A camera-invisible volume gives alpha 0 where it is the only thing (its shadow needs a
   floor: see the surface tests). */
static void camera_invisible(const char *accel) {
    char a[512], json[4096];
    slab(a, sizeof a, 2.0, -0.5, 0.5, 0, ",\"albedo\":[0.9,0.9,0.9],\"visibility\":{\"camera\":false}");
    snprintf(json, sizeof json,
             HEAD_FMT "\"lights\":[{\"type\":\"distant\",\"direction\":[0,0,-1],\"irradiance\":[2,2,2]}],"
                      "\"volumes\":[%s]}",
             32, accel, "delta", "", a);
    image_mean im;
    hz_stats st;
    if (!render_mean("cam_invisible", json, &im, &st)) return;
    CHECK(im.m[3] == 0, "%s: camera-invisible volume has alpha %g", accel, im.m[3]);
    CHECK(im.m[0] == 0, "%s: camera rays pass a camera-invisible volume (colour %g)", accel, im.m[0]);
}

/* A volume linked to light A only receives what an A-only scene gives it. */
static void light_link(const char *accel) {
    const char *vol = "{\"density\":{\"type\":\"sphere\",\"value\":1.5,\"radius\":0.9},\"albedo\":[0.8,0.8,0.8]%s}";
    const char *la = "{\"name\":\"A\",\"type\":\"distant\",\"direction\":[1,-0.5,-0.3],\"irradiance\":[3,2,1]}";
    const char *lb = "{\"name\":\"B\",\"type\":\"sphere\",\"center\":[0,-2.5,1],\"radius\":0.3,\"radiance\":[20,20,30]}";
    char v1[512], v2[512], json1[4096], json2[4096];
    snprintf(v1, sizeof v1, vol, ",\"lights\":[\"A\"]");
    snprintf(v2, sizeof v2, vol, "");
    snprintf(json1, sizeof json1, HEAD_FMT "\"lights\":[%s,%s],\"volumes\":[%s]}", 256, accel, "delta", "", la, lb,
             v1);
    snprintf(json2, sizeof json2, HEAD_FMT "\"lights\":[%s],\"volumes\":[%s]}", 256, accel, "delta", "", la, v2);
    char json3[4096];
    snprintf(json3, sizeof json3, HEAD_FMT "\"lights\":[%s,%s],\"volumes\":[%s]}", 256, accel, "delta", "", la,
             lb, v2);
    image_mean linked, alone, both;
    if (!render_mean("linked", json1, &linked, NULL) || !render_mean("alone", json2, &alone, NULL) ||
        !render_mean("both", json3, &both, NULL))
        return;
    /* the link must matter: unlinked, light B adds visibly */
    CHECK(both.m[2] > alone.m[2] + 10 * both.se[2], "%s: light B should light an unlinked volume (%.4f vs %.4f)",
          accel, both.m[2], alone.m[2]);
    for (int c = 0; c < 3; ++c) {
        double se = sqrt(linked.se[c] * linked.se[c] + alone.se[c] * alone.se[c]);
        CHECK(fabs(linked.m[c] - alone.m[c]) <= 4 * se + 1e-6,
              "%s: channel %d linked to A %.5f vs A-only %.5f (se %.2g)", accel, c, linked.m[c], alone.m[c], se);
    }
    CHECK(alone.m[0] > 0.01, "%s: the lit volume must not be black", accel);
}

/* The AOVs split the beauty image: emission + direct + indirect = RGB. */
static void aov_split(void) {
    const char *json =
        "{\"format\":\"haze-1\",\"render\":{\"width\":12,\"height\":8,\"spp\":16,"
        "\"aovs\":[\"albedo\",\"depth\",\"emission\",\"direct\",\"indirect\",\"density_evals\"]},"
        "\"camera\":{\"fov\":40,\"transform\":[{\"translate\":[0,0,4]}]},"
        "\"lights\":[{\"type\":\"distant\",\"direction\":[0.2,-1,-0.3],\"irradiance\":[2,2,2]},"
        "{\"type\":\"environment\",\"radiance\":[0.1,0.2,0.3]}],"
        "\"volumes\":[{\"density\":{\"type\":\"noise\",\"bounds\":[[-1,-1,-1],[1,1,1]]},\"density_scale\":3,"
        "\"albedo\":[0.7,0.8,0.9],\"emission\":{\"color\":[1,0.3,0.1],\"scale\":0.5}}]}";
    const char *path = tl_write_scene("aovs", json);
    hz_scene *s = tl_render(path, NULL, NULL);
    CHECK(s != NULL, "AOV scene failed to render");
    if (!s) return;
    char exr[4096];
    snprintf(exr, sizeof exr, "%s/test_matte_aovs.exr", HZ_BUILD_DIR);
    hz_error err;
    CHECK(hz_write_exr(s, exr, &err) == HZ_OK, "AOV EXR written: %s", err.message);
    hz_scene_free(s);
    const char *names[] = {"R", "G", "B", "A", "emission.R", "emission.G", "emission.B", "direct.R", "direct.G",
                           "direct.B", "indirect.R", "indirect.G", "indirect.B", "albedo.G", "depth.Z",
                           "density_evals.Y"};
    int w, h;
    float *px = NULL;
    CHECK(exrio_read(exr, names, 16, &w, &h, &px, &err) == HZ_OK, "AOV EXR reads back: %s", err.message);
    if (!px) return;
    int bad = 0, hit = 0;
    double evals = 0;
    for (int i = 0; i < w * h; ++i) {
        const float *p = px + 16 * i;
        for (int c = 0; c < 3; ++c) {
            double sum = (double)p[4 + c] + p[7 + c] + p[10 + c];
            if (fabs(sum - p[c]) > 1e-4 * (fabs(p[c]) + 1e-3)) ++bad;
        }
        hit += p[14] > 0;
        evals += p[15];
        if (p[14] > 0 && (p[13] <= 0 || p[13] > 0.8f + 1e-6f)) ++bad; /* albedo.G is 0.8 where hit */
    }
    CHECK(bad == 0, "emission + direct + indirect differs from RGB (or albedo off) at %d places", bad);
    CHECK(hit > 0 && evals > 0, "depth and density_evals AOVs are filled");
    free(px);
}

int main(void) {
    for (int a = 0; a < 3; ++a) {
        const char *ests[2] = {"delta", "ratio"};
        for (int e = 0; e < 2; ++e) {
            alpha_case(ACCELS[a], ests[e], "front", 0.8, 1.2, 1.0, 0);
            alpha_case(ACCELS[a], ests[e], "behind", 0.8, 1.2, 1.0, 1);
            alpha_case(ACCELS[a], ests[e], "overlap", 0.8, 1.2, 1.0, 2);
            alpha_case(ACCELS[a], ests[e], "overlap_thick", 2.5, 0.7, 1.5, 2);
            matte_only(ACCELS[a], ests[e]);
        }
        colour_behind_matte(ACCELS[a]);
        camera_invisible(ACCELS[a]);
        light_link(ACCELS[a]);
    }
    aov_split();
    return tl_finish("test_matte");
}
