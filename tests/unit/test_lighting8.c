/* test_lighting8: emissive volumes as light sources (vlight.h) — the table's point and
   direction pdfs are exact and normalised, volume-light NEE with and without the visibility term converges to the
   collision-estimator reference on a scene where an emitter lights a scattering volume and a
   diffuse floor, and the orthographic emissive sphere still gives Le·(1 − e^(−σ·chord)); and
   equiangular sampling with MIS converges to distance sampling alone. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "scene.h"
#include "testlib.h"
#include "vlight.h"

/* ---------------------------------------------------------------- the table */

static void table_pdf(void) {
    const char *json =
        "{\"format\":\"haze-1\",\"render\":{\"width\":2,\"height\":2,\"spp\":1,\"volume_light_resolution\":8},"
        "\"camera\":{\"fov\":40,\"transform\":[{\"translate\":[0,0,6]}]},"
        "\"volumes\":[{\"density\":{\"type\":\"sphere\",\"value\":3,\"radius\":1,\"falloff\":0.5},\"albedo\":[0.2,0.2,0.2],"
        "\"emission\":{\"color\":[1,0.6,0.2],\"scale\":2},"
        "\"transform\":[{\"scale\":[1,2,1.5]},{\"translate\":[0.5,0,0]}]}]}";
    hz_scene *s;
    hz_error err;
    if (hz_scene_load(tl_write_scene("vl_table", json), NULL, &s, &err) != HZ_OK) {
        CHECK(0, "load: %s", err.message);
        return;
    }
    CHECK(s->nvlights == 1 && s->volumes[0].vlight == &s->vlights[0], "one volume light (%d)", s->nvlights);
    if (s->nvlights != 1) {
        hz_scene_free(s);
        return;
    }
    const vl_table *t = &s->vlights[0];
    /* ∫ pdf over the world bounds = 1 (midpoint rule on a fine lattice) */
    box3 b = s->volumes[0].world_bounds;
    vec3 sz = box_size(b);
    const int N = 96;
    double integral = 0, cellv = (double)sz.x * sz.y * sz.z / ((double)N * N * N);
    int zero_bad = 0;
    for (int z = 0; z < N; ++z)
        for (int y = 0; y < N; ++y)
            for (int x = 0; x < N; ++x) {
                vec3 p = v3_add(b.lo, v3_mul(sz, v3((x + 0.5f) / N, (y + 0.5f) / N, (z + 0.5f) / N)));
                float pdf = vl_pdf(s, t, p);
                integral += pdf * cellv;
                /* a point the table can never pick must not emit */
                if (pdf == 0) {
                    vec3 q = xf_point(&s->volumes[0].to_local, p);
                    if (box_inside(s->volumes[0].density.bounds, q) && dens_eval(&s->volumes[0].density, q) > 0)
                        ++zero_bad;
                }
            }
    CHECK(fabs(integral - 1) < 2e-3, "volume-light pdf integrates to %.5f", integral);
    CHECK(zero_bad == 0, "%d emitting points have pdf 0", zero_bad);
    /* the sampler's pdf is vl_pdf's, and its points emit what the volume does */
    int bad = 0;
    for (int i = 0; i < 2000; ++i) {
        float u[5];
        for (int k = 0; k < 5; ++k) u[k] = (float)fmod((i + 0.5) * (0.6180339887 + 0.1 * k) + 0.37 * k, 1.0);
        vl_sample vs;
        if (!vl_sample_point(s, u[0], u[1], u[2], u[3], u[4], &vs)) {
            ++bad;
            continue;
        }
        float p2 = vl_pdf(s, t, vs.p);
        if (fabsf(p2 - vs.pdf) > 1e-4f * vs.pdf) ++bad;
    }
    CHECK(bad == 0, "%d samples disagree with vl_pdf", bad);
    /* the direction pdf integrates to 1 over the sphere from a point outside, and it is the
       density of the directions toward vl_sample_point's points (the fraction of them in a
       cone, against ∫ pdf over the cone) */
    vec3 o = v3(0.3f, -3.0f, 2.5f);
    const int ND = 400000;
    double sum = 0;
    for (int i = 0; i < ND; ++i) {
        float u1 = (float)((i + 0.5) / ND), u2 = (float)fmod(i * 0.7548776662, 1.0);
        float z = 1 - 2 * u1, r = sqrtf(fmaxf(0.0f, 1 - z * z)), ph = 2 * 3.14159265f * u2;
        sum += vl_dir_pdf(s, o, v3(r * cosf(ph), r * sinf(ph), z));
    }
    double total = sum * 4 * 3.14159265358979 / ND;
    CHECK(fabs(total - 1) < 5e-3, "direction pdf integrates to %.5f over the sphere", total);
    vec3 axis = v3_norm(v3_sub(v3(0.5f, 0.3f, 0.2f), o));
    const float cmax = 0.995f;
    int inside = 0;
    const int NS = 200000;
    for (int i = 0; i < NS; ++i) {
        float u[5];
        for (int k = 0; k < 5; ++k) u[k] = (float)fmod((i + 0.5) * (0.7548776662 + 0.0917 * k) + 0.29 * k, 1.0);
        vl_sample vs;
        if (vl_sample_point(s, u[0], u[1], u[2], u[3], u[4], &vs) && v3_dot(v3_norm(v3_sub(vs.p, o)), axis) >= cmax)
            ++inside;
    }
    double cone = 0;
    const int NC = 200000;
    vec3 tx = v3_norm(v3_cross(axis, fabsf(axis.x) < 0.9f ? v3(1, 0, 0) : v3(0, 1, 0))), ty = v3_cross(axis, tx);
    for (int i = 0; i < NC; ++i) {
        float u1 = (float)((i + 0.5) / NC), u2 = (float)fmod(i * 0.7548776662, 1.0);
        float ct = 1 - u1 * (1 - cmax), st = sqrtf(fmaxf(0.0f, 1 - ct * ct)), ph = 2 * 3.14159265f * u2;
        vec3 w = v3_add(v3_scale(axis, ct), v3_add(v3_scale(tx, st * cosf(ph)), v3_scale(ty, st * sinf(ph))));
        cone += vl_dir_pdf(s, o, w);
    }
    cone *= 2 * 3.14159265358979 * (1 - cmax) / NC;
    double frac = (double)inside / NS;
    CHECK(frac > 0.01 && fabs(frac - cone) < 4 * sqrt(frac / NS) + 2e-3 * cone,
          "cone: sampled fraction %.5f, ∫ pdf %.5f", frac, cone);
    /* collision mode builds no table */
    s->render.volume_light_sampling = VLIGHTS_COLLISION;
    CHECK(vl_prepare(s, &err) == HZ_OK && s->nvlights == 0 && !s->volumes[0].vlight, "collision: no volume lights");
    hz_scene_free(s);
}

/* ---------------------------------------------------------------- convergence */

#define W 16
static double M[3][W * W][4], V[3][W * W][4];

/* Renders `body` (materials, shapes, aggregates, volumes) with the three estimators and
   checks that NEE with and without visibility agree with the collision estimator per pixel
   and over the image, with less variance per sample. */
static void convergence(const char *label, const char *body) {
    const char *modes[3] = {"collision", "nee", "visibility"};
    const int spp[3] = {4096, 1024, 1024};
    for (int k = 0; k < 3; ++k) {
        char json[8192];
        snprintf(json, sizeof json,
                 "{\"format\":\"haze-1\",\"render\":{\"width\":%d,\"height\":%d,\"spp\":%d,\"max_depth\":4,"
                 "\"volume_light_sampling\":\"%s\",\"volume_light_resolution\":8},"
                 "\"camera\":{\"fov\":50,\"transform\":[{\"look_at\":{\"eye\":[0,1.6,4],\"target\":[0,0.5,0]}}]},"
                 "\"lights\":[{\"type\":\"environment\",\"radiance\":[0.05,0.05,0.06]}],%s}",
                 W, W, spp[k], modes[k], body);
        hz_scene *s = tl_render(tl_write_scene("vl_convergence", json), NULL, NULL);
        CHECK(s != NULL, "%s: %s renders", label, modes[k]);
        if (!s) return;
        CHECK((s->nvlights == 1) == (k > 0), "%s: %s: %d volume lights", label, modes[k], s->nvlights);
        for (int i = 0; i < W * W; ++i) hz_film_pixel(s, i % W, i / W, M[k][i], V[k][i]);
        hz_scene_free(s);
    }
    for (int k = 1; k < 3; ++k) {
        int bad = 0;
        double d[3] = {0}, v[3] = {0}, var_k = 0, var_0 = 0;
        for (int i = 0; i < W * W; ++i)
            for (int c = 0; c < 3; ++c) {
                double diff = M[k][i][c] - M[0][i][c], se = sqrt(V[k][i][c] + V[0][i][c]);
                if (fabs(diff) > 5 * se + 1e-5) ++bad;
                d[c] += diff;
                v[c] += V[k][i][c] + V[0][i][c];
                var_k += V[k][i][c] * spp[k];
                var_0 += V[0][i][c] * spp[0];
            }
        CHECK(bad <= 2, "%s: %s vs collision: %d pixel channels differ by more than 5 standard errors", label,
              modes[k], bad);
        for (int c = 0; c < 3; ++c)
            CHECK(fabs(d[c]) <= 4 * sqrt(v[c]), "%s: %s vs collision: channel %d image means differ by %g (se %g)",
                  label, modes[k], c, d[c] / (W * W), sqrt(v[c]) / (W * W));
        /* the point of NEE: less variance per sample than the collision estimator */
        CHECK(var_k < var_0, "%s: %s: per-sample variance %g, collision %g", label, modes[k], var_k, var_0);
        printf("  %s, %s: per-sample variance %.4g, collision-only %.4g (ratio %.2f)\n", label, modes[k], var_k,
               var_0, var_0 / var_k);
    }
}

#define FLOOR_JSON                                                                                      \
    "\"shapes\":[{\"type\":\"quad\",\"corner\":[-4,0,4],\"edge_u\":[8,0,0],\"edge_v\":[0,0,-8],"           \
    "\"material\":\"floor\"}"
#define CLOUD_JSON                                                                                      \
    "{\"density\":{\"type\":\"sphere\",\"value\":1.5,\"radius\":0.7,\"falloff\":0.3},"                       \
    "\"albedo\":[0.9,0.9,0.9],\"anisotropy\":0.3,\"transform\":[{\"translate\":[0.8,0.8,-0.2]}]}"

/* A self-scattering emitter (albedo 0.4, so vertices inside it run volume-light NEE toward
   the emitter they are in) beside a scattering cloud, over a diffuse floor, with a dim
   environment. The emitter is hidden from camera rays, so the image is light it scattered. */
static void open_air(void) {
    convergence("open air",
                "\"materials\":{\"floor\":{\"type\":\"diffuse\",\"reflectance\":[0.7,0.7,0.7]}}," FLOOR_JSON "],"
                "\"volumes\":[{\"density\":{\"type\":\"sphere\",\"value\":4,\"radius\":0.5,\"falloff\":0.2},"
                "\"albedo\":[0.4,0.4,0.4],\"emission\":{\"color\":[3,1.5,0.5],\"scale\":1},"
                "\"visibility\":{\"camera\":false},\"transform\":[{\"translate\":[-0.7,0.6,0]}]}," CLOUD_JSON "]");
}

/* The same emitter inside a rough glass sphere (its interior aggregate): NEE from vertices on
   the glass toward the emitter must walk the interior, as the transmitted path does. */
static void in_glass(void) {
    convergence("in rough glass",
                "\"materials\":{\"floor\":{\"type\":\"diffuse\",\"reflectance\":[0.7,0.7,0.7]},"
                "\"glass\":{\"type\":\"dielectric\",\"ior\":1.3,\"roughness\":0.5,\"interior_aggregate\":\"inside\"}},"
                FLOOR_JSON ",{\"type\":\"sphere\",\"center\":[-0.7,0.6,0],\"radius\":0.62,\"material\":\"glass\"}],"
                "\"aggregates\":{\"inside\":{}},"
                "\"volumes\":[{\"aggregate\":\"inside\",\"density\":{\"type\":\"sphere\",\"value\":4,\"radius\":0.5,"
                "\"falloff\":0.2},\"albedo\":[0.4,0.4,0.4],\"emission\":{\"color\":[3,1.5,0.5],\"scale\":1},"
                "\"transform\":[{\"translate\":[-0.7,0.6,0]}]}," CLOUD_JSON "]");
}

/* ---------------------------------------------------------------- no double counting */

static double tent(double u) { return u < -1 || u > 1 ? 0 : 1 - fabs(u); }

/* An emissive, non-scattering sphere seen orthographically, with volume lights on: nothing
   scatters, so NEE adds nothing and the image is still Le·(1 − e^(−σ·chord)). Beside it a
   scattering sphere lit by the emitter makes NEE run (outside the compared pixels). */
static void emissive_sphere(const char *mode) {
    const double R = 1.0, sigma = 1.7, Le[3] = {2.0, 1.0, 0.5};
    const int Wp = 12;
    const double H = 2.4;
    char json[2048];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\",\"render\":{\"width\":%d,\"height\":%d,\"spp\":128,"
             "\"volume_light_sampling\":\"%s\"},"
             "\"camera\":{\"type\":\"orthographic\",\"height\":%g,\"transform\":[{\"translate\":[0,0,5]}]},"
             "\"volumes\":[{\"density\":{\"type\":\"sphere\",\"value\":%g,\"radius\":%g},\"albedo\":[0,0,0],"
             "\"emission\":{\"color\":[%g,%g,%g],\"scale\":1}},"
             "{\"density\":{\"type\":\"sphere\",\"value\":2,\"radius\":0.5},\"albedo\":[0.9,0.9,0.9],"
             "\"transform\":[{\"translate\":[0,0,-3]}]}]}",
             Wp, Wp, mode, H, sigma, R, Le[0], Le[1], Le[2]);
    hz_scene *s = tl_render(tl_write_scene("vl_emissive_sphere", json), NULL, NULL);
    CHECK(s != NULL, "emissive sphere (%s) renders", mode);
    if (!s) return;
    CHECK(s->nvlights == 1, "%s: the emitter is a volume light", mode);
    int bad = 0;
    double px = H / Wp;
    for (int y = 0; y < Wp; ++y)
        for (int x = 0; x < Wp; ++x) {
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
            /* the scattering sphere behind (radius 0.5) adds light where the emitter is thin:
               compare only where its projection is not */
            double cx = (x + 0.5) * px - H / 2, cy = H / 2 - (y + 0.5) * px;
            if (cx * cx + cy * cy < (0.5 + 1.5 * px) * (0.5 + 1.5 * px)) continue;
            for (int c = 0; c < 3; ++c)
                if (fabs(m[c] - Le[c] * f) > 4 * Le[c] * sqrt(f * (1 - f) / 128) + 2e-3 * Le[c]) {
                    if (bad++ < 3)
                        fprintf(stderr, "  pixel %d,%d ch %d: %.4f, expected %.4f\n", x, y, c, m[c], Le[c] * f);
                }
        }
    CHECK(bad == 0, "%s: %d pixel channels off Le·(1 − e^(−σ·chord))", mode, bad);
    hz_scene_free(s);
}

/* ---------------------------------------------------------------- equiangular sampling */

/* A thin medium around a small sphere light and a small quad light (both above the frame, so
   the variance compared is that of scattered light), with a denser cloud, a floor and an
   environment: equiangular sampling with MIS converges to
   the image without it (delta tracking and NEE alone), with less variance per sample. */
static void equiangular(void) {
    static double E[2][W * W][4], EV[2][W * W][4];
    const int spp = 1024;
    for (int k = 0; k < 2; ++k) {
        char json[4096];
        snprintf(json, sizeof json,
                 "{\"format\":\"haze-1\",\"render\":{\"width\":%d,\"height\":%d,\"spp\":%d,\"max_depth\":4,"
                 "\"equiangular\":%s},"
                 "\"camera\":{\"fov\":50,\"transform\":[{\"look_at\":{\"eye\":[0,1.2,4],\"target\":[0,0.8,0]}}]},"
                 "\"lights\":[{\"type\":\"sphere\",\"center\":[-0.5,3.0,1.0],\"radius\":0.4,\"radiance\":[6,4,2]},"
                 "{\"type\":\"quad\",\"corner\":[0.6,3.5,-0.2],\"edge_u\":[0.2,0,0],\"edge_v\":[0,0,0.2],"
                 "\"radiance\":[40,60,80]},{\"type\":\"environment\",\"radiance\":[0.02,0.02,0.03]}],"
                 "\"materials\":{\"floor\":{\"type\":\"diffuse\",\"reflectance\":[0.6,0.6,0.6]}}," FLOOR_JSON "],"
                 "\"volumes\":[{\"density\":{\"type\":\"constant\",\"value\":0.25,\"bounds\":[[-2,0,-2],[2,4,2]]},"
                 "\"albedo\":[0.9,0.9,0.9],\"anisotropy\":0.8}," CLOUD_JSON "]}",
                 W, W, spp, k ? "true" : "false");
        hz_scene *s = tl_render(tl_write_scene("equiangular", json), NULL, NULL);
        CHECK(s != NULL, "equiangular %d renders", k);
        if (!s) return;
        for (int i = 0; i < W * W; ++i) hz_film_pixel(s, i % W, i / W, E[k][i], EV[k][i]);
        hz_scene_free(s);
    }
    int bad = 0;
    double d[3] = {0}, v[3] = {0}, var1 = 0, var0 = 0;
    for (int i = 0; i < W * W; ++i)
        for (int c = 0; c < 3; ++c) {
            double diff = E[1][i][c] - E[0][i][c], se = sqrt(EV[1][i][c] + EV[0][i][c]);
            if (fabs(diff) > 5 * se + 1e-5) ++bad;
            d[c] += diff;
            v[c] += EV[1][i][c] + EV[0][i][c];
            var1 += EV[1][i][c];
            var0 += EV[0][i][c];
        }
    CHECK(bad <= 2, "equiangular vs distance sampling: %d pixel channels differ by more than 5 standard errors", bad);
    for (int c = 0; c < 3; ++c)
        CHECK(fabs(d[c]) <= 4 * sqrt(v[c]), "equiangular: channel %d image means differ by %g (se %g)", c,
              d[c] / (W * W), sqrt(v[c]) / (W * W));
    CHECK(var1 < var0, "equiangular: variance %g, without %g", var1, var0);
    printf("  equiangular: per-sample variance %.4g, without %.4g (ratio %.2f)\n", var1 * spp, var0 * spp,
           var0 / var1);
}

int main(void) {
    table_pdf();
    emissive_sphere("nee");
    emissive_sphere("visibility");
    open_air();
    in_glass();
    equiangular();
    return tl_finish("test_lighting8");
}
