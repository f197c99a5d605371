/* test_lights: environment-map importance sampling against uniform sampling and exact texel
   sums, its pdf and direction mapping; quad lights against analytic irradiance. */
#include <math.h>
#include <string.h>
#include "envmap.h"
#include "film.h"
#include "light.h"
#include "rng.h"
#include "sampling.h"
#include "testlib.h"

static const double PI_D = 3.14159265358979323846;

/* ---------------------------------------------------------------------------------------
   Helpers
   --------------------------------------------------------------------------------------- */

/* Writes w·h·3 texels (row 0 at the top) as an RGBA EXR in the build folder. */
static const char *write_map(const char *name, int w, int h, const float *rgb) {
    static char path[4096];
    snprintf(path, sizeof path, "%s/test_lights_tmp_%s.exr", HZ_BUILD_DIR, name);
    film *f = NULL;
    hz_error err;
    if (film_create(&f, w, h, 0, &err) != HZ_OK) {
        fprintf(stderr, "%s\n", err.message);
        exit(1);
    }
    film_set_samples(f, 1);
    for (int k = 0; k < w * h; ++k) {
        for (int c = 0; c < 3; ++c) f->sum[(size_t)k * f->nsums + c] = rgb[k * 3 + c];
        f->sum[(size_t)k * f->nsums + 3] = 1;
    }
    image_meta m = {.scene = "test_lights", .spp = 1};
    if (film_write_exr(f, &m, path, &err) != HZ_OK) {
        fprintf(stderr, "%s\n", err.message);
        exit(1);
    }
    film_free(f);
    return path;
}

static env_map *load_map(const char *name, int w, int h, const float *rgb, float scale, const xform *xf) {
    env_map *m = NULL;
    hz_error err;
    hz_status st = env_load(&m, write_map(name, w, h, rgb), scale, xf, &err);
    CHECK(st == HZ_OK && m, "env_load %s: %s", name, err.message);
    if (!m) exit(1);
    return m;
}

/* A smooth sky with a warm horizon band and noise, so that no two texels agree. */
static float *sky_texels(int w, int h) {
    float *t = malloc(sizeof *t * (size_t)w * h * 3);
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            float v = (j + 0.5f) / h, u = (i + 0.5f) / w;
            float noise = (float)(rng_hash64((uint64_t)(j * w + i)) % 1000) / 1000.0f;
            float *c = t + ((size_t)j * w + i) * 3;
            c[0] = 0.2f + 2.0f * expf(-40 * (v - 0.5f) * (v - 0.5f)) + 0.3f * noise;
            c[1] = 0.4f + 1.0f * (1 - v) + 0.2f * noise * u;
            c[2] = 1.5f * (1 - v) * (1 - v) + 0.1f * noise;
        }
    return t;
}

/* Exact texel sums in light space: ∫ L dω (per channel and luminance) and ∫ lum·max(0, n·Rω)
   dω for world normal n and rotation R (light-to-world; NULL = identity), the cosine
   integrated over K×K cells of each texel, equal in solid angle. Also the exact variances
   of one-sample estimators of the latter: uniform (4π f) and importance (f / pdf). */
typedef struct exact { double rgb[3], lum, cos_lum, var_uniform, var_is; } exact;

static exact exact_sums(const env_map *m, vec3 n, const xform *rot) {
    exact e;
    memset(&e, 0, sizeof e);
    const int K = 8, w = m->width, h = m->height;
    double f2_uniform = 0, f2_is = 0;
    for (int j = 0; j < h; ++j) {
        double c0 = cos(PI_D * j / h), c1 = cos(PI_D * (j + 1) / h);
        double omega = 2 * PI_D / w * (c0 - c1);
        for (int i = 0; i < w; ++i) {
            const float *t = m->rgb + ((size_t)j * w + i) * 3;
            double lum = v3_lum(v3(t[0], t[1], t[2]));
            for (int c = 0; c < 3; ++c) e.rgb[c] += t[c] * omega;
            e.lum += lum * omega;
            /* the texel's pdf as env_pdf gives it at its centre */
            vec3 dc = env_uv_to_dir((i + 0.5f) / w, (j + 0.5f) / h);
            if (rot) dc = xf_vector(rot, dc);
            double pdf = env_pdf(m, dc);
            for (int a = 0; a < K; ++a)
                for (int b = 0; b < K; ++b) {
                    double z = c0 - (a + 0.5) / K * (c0 - c1), st = sqrt(fmax(0, 1 - z * z));
                    double phi = 2 * PI_D * ((i + (b + 0.5) / K) / w - 0.5);
                    vec3 d = v3((float)(st * sin(phi)), (float)z, (float)(-st * cos(phi)));
                    if (rot) d = xf_vector(rot, d);
                    double f = lum * fmax(0.0, v3_dot(n, d)), dw = omega / (K * K);
                    e.cos_lum += f * dw;
                    f2_uniform += 4 * PI_D * f * f * dw;
                    if (f > 0) f2_is += pdf > 0 ? f * f / pdf * dw : INFINITY;
                }
        }
    }
    e.var_uniform = f2_uniform - e.cos_lum * e.cos_lum;
    e.var_is = f2_is - e.cos_lum * e.cos_lum;
    return e;
}

typedef struct estimate { double mean, se, var; } estimate;

static estimate finish(double sum, double sum2, int n) {
    estimate e;
    e.mean = sum / n;
    e.var = fmax(0.0, sum2 / n - e.mean * e.mean);
    e.se = sqrt(e.var / (n - 1));
    return e;
}

/* ∫ lum(L)·max(0, n·ω) dω (n non-zero) or ∫ lum(L) dω (n zero) by importance sampling. */
static estimate estimate_is(const env_map *m, vec3 n, int N, uint64_t seed) {
    rng r;
    rng_seed(&r, seed, 1, 0, 0);
    double s = 0, s2 = 0;
    for (int k = 0; k < N; ++k) {
        vec3 d;
        float pdf;
        vec3 L = env_sample(m, rng_f(&r), rng_f(&r), &d, &pdf);
        double f = v3_lum(L) * (v3_is_zero(n) ? 1.0 : fmax(0.0, v3_dot(n, d)));
        double x = pdf > 0 ? f / pdf : 0;
        s += x;
        s2 += x * x;
    }
    return finish(s, s2, N);
}

static estimate estimate_uniform(const env_map *m, vec3 n, int N, uint64_t seed) {
    rng r;
    rng_seed(&r, seed, 2, 0, 0);
    double s = 0, s2 = 0;
    for (int k = 0; k < N; ++k) {
        vec3 d = smp_uniform_sphere(rng_f(&r), rng_f(&r));
        double f = v3_lum(env_eval(m, d)) * (v3_is_zero(n) ? 1.0 : fmax(0.0, v3_dot(n, d)));
        double x = f * 4 * PI_D;
        s += x;
        s2 += x * x;
    }
    return finish(s, s2, N);
}

/* ---------------------------------------------------------------------------------------
   Environment maps
   --------------------------------------------------------------------------------------- */

static int close_to(float a, float b, float tol) { return fabsf(a - b) <= tol; }

static void test_env_mapping(void) {
    float u, v;
    env_dir_to_uv(v3(0, 0, -1), &u, &v);
    CHECK(close_to(u, 0.5f, 1e-6f) && close_to(v, 0.5f, 1e-6f), "-Z: u=%g v=%g, want 0.5 0.5", u, v);
    env_dir_to_uv(v3(0, 1, 0), &u, &v);
    CHECK(close_to(v, 0.0f, 1e-6f), "+Y: v=%g, want 0 (row 0 = top)", v);
    env_dir_to_uv(v3(0, -1, 0), &u, &v);
    CHECK(close_to(v, 1.0f, 1e-6f), "-Y: v=%g, want 1", v);
    env_dir_to_uv(v3(1, 0, 0), &u, &v);
    CHECK(close_to(u, 0.75f, 1e-6f), "+X: u=%g, want 0.75 (½ + atan2(1, 0)/2π)", u);
    env_dir_to_uv(v3(-1, 0, 0), &u, &v);
    CHECK(close_to(u, 0.25f, 1e-6f), "-X: u=%g, want 0.25", u);
    env_dir_to_uv(v3(0, 0, 2), &u, &v); /* any length */
    CHECK(close_to(fabsf(u - 0.5f), 0.5f, 1e-6f) && close_to(v, 0.5f, 1e-6f), "+Z: u=%g v=%g", u, v);
    /* the docs/scene-format.md formula itself, at scattered directions, and the inverse */
    rng r;
    rng_seed(&r, 11, 0, 0, 0);
    int bad = 0;
    for (int k = 0; k < 1000; ++k) {
        vec3 d = smp_uniform_sphere(rng_f(&r), rng_f(&r));
        env_dir_to_uv(d, &u, &v);
        float fu = 0.5f + atan2f(d.x, -d.z) / (2 * HZ_PI), fv = acosf(d.y) / HZ_PI;
        vec3 back = env_uv_to_dir(u, v);
        bad += !close_to(u, fu, 1e-5f) || !close_to(v, fv, 1e-3f) || v3_len(v3_sub(back, d)) > 1e-4f;
    }
    CHECK(bad == 0, "%d of 1000 directions disagree with the formula or do not round-trip", bad);

    /* lookups through a file: texel (i, j) holds (i, j, 1), row 0 at the top */
    enum { W = 8, H = 4 };
    float t[W * H * 3];
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            t[(j * W + i) * 3 + 0] = (float)i;
            t[(j * W + i) * 3 + 1] = (float)j;
            t[(j * W + i) * 3 + 2] = 1;
        }
    env_map *m = load_map("index", W, H, t, 1, NULL);
    xform rot = xf_rotate(90, v3(0, 1, 0));
    env_map *mr = load_map("index_rot", W, H, t, 1, &rot);
    vec3 c = env_eval(m, v3(0, 1, 0));
    CHECK(c.y == 0, "+Y looks up row %g, want 0 (the top)", c.y);
    c = env_eval(m, v3(0, -1, 0));
    CHECK(c.y == H - 1, "-Y looks up row %g, want %d", c.y, H - 1);
    c = env_eval(m, v3_norm(v3(0.01f, 0.2f, -1)));
    CHECK(c.x == W / 2 && c.y == 1, "just off -Z (right of u=½, above the horizon): texel (%g, %g), want (%d, 1)",
          c.x, c.y, W / 2);
    /* rotating the map: world direction R·d sees what d saw without the transform */
    vec3 wmz = xf_vector(&rot, v3(0, 0, -1));
    CHECK(v3_len(v3_sub(wmz, v3(-1, 0, 0))) < 1e-5f, "rotate 90 about +Y takes -Z to (%g %g %g)", wmz.x, wmz.y, wmz.z);
    c = env_eval(mr, v3_norm(v3(-1, 0.2f, -0.01f)));
    CHECK(c.x == W / 2 && c.y == 1, "rotated map: world -X sees texel (%g, %g), want (%d, 1)", c.x, c.y, W / 2);
    bad = 0;
    for (int k = 0; k < 2000; ++k) {
        vec3 d = smp_uniform_sphere(rng_f(&r), rng_f(&r));
        vec3 dw = xf_vector(&rot, d);
        vec3 a = env_eval(m, d), b = env_eval(mr, dw);
        float pa = env_pdf(m, d), pb = env_pdf(mr, dw);
        /* directions on a texel edge may round either way */
        bad += (a.x != b.x || a.y != b.y || fabsf(pa - pb) > 1e-4f * pa) ? 1 : 0;
    }
    CHECK(bad <= 4, "rotated map disagrees with the unrotated one at %d of 2000 directions", bad);
    env_free(m);
    env_free(mr);
}

/* ∫ env_pdf dω over the world sphere, on a grid of cells equal in solid angle. */
static double pdf_integral(const env_map *m, int nphi, int nz) {
    double sum = 0;
    for (int a = 0; a < nz; ++a)
        for (int b = 0; b < nphi; ++b) {
            double z = 1 - 2 * (a + 0.5) / nz, st = sqrt(fmax(0, 1 - z * z)), phi = 2 * PI_D * (b + 0.5) / nphi;
            sum += env_pdf(m, v3((float)(st * cos(phi)), (float)(st * sin(phi)), (float)z));
        }
    return sum * 4 * PI_D / ((double)nphi * nz);
}

static void test_env_pdf(void) {
    enum { W = 64, H = 32 };
    float *t = sky_texels(W, H);
    /* a black texel and a black row: pdf exactly 0 there, never sampled */
    for (int c = 0; c < 3; ++c) t[(5 * W + 7) * 3 + c] = 0;
    for (int i = 0; i < W; ++i)
        for (int c = 0; c < 3; ++c) t[(20 * W + i) * 3 + c] = 0;
    xform rs = xf_mul(xf_rotate(30, v3(1, 2, 0.5f)), xf_scale(v3(1, 2, 0.5f)));
    const xform *xfs[] = {NULL, &rs};
    for (int x = 0; x < 2; ++x) {
        env_map *m = load_map(x ? "sky_scaled" : "sky", W, H, t, 1.5f, xfs[x]);
        double integral = pdf_integral(m, 2048, 1024);
        CHECK(fabs(integral - 1) < (x ? 5e-3 : 1e-3), "%s: ∫ env_pdf dω = %.6f", x ? "scaled+rotated" : "plain",
              integral);
        rng r;
        rng_seed(&r, 5, (uint64_t)x, 0, 0);
        int mismatch = 0, zero = 0, black = 0;
        for (int k = 0; k < 100000; ++k) {
            vec3 d;
            float pdf;
            vec3 L = env_sample(m, rng_f(&r), rng_f(&r), &d, &pdf);
            float p2 = env_pdf(m, d);
            vec3 L2 = env_eval(m, d);
            mismatch += fabsf(p2 - pdf) > 1e-6f * pdf || L.x != L2.x || L.y != L2.y || L.z != L2.z ||
                        fabsf(v3_len(d) - 1) > 1e-5f;
            zero += !(pdf > 0);
            black += v3_is_zero(L);
        }
        CHECK(mismatch == 0, "%s: env_pdf/env_eval disagree with env_sample %d times", x ? "scaled" : "plain", mismatch);
        CHECK(zero == 0 && black == 0, "%s: %d samples with pdf 0, %d in black texels", x ? "scaled" : "plain", zero,
              black);
        if (!x) {
            vec3 d = env_uv_to_dir((7 + 0.5f) / W, (5 + 0.5f) / H);
            vec3 e = env_uv_to_dir(0.3f, (20 + 0.5f) / H);
            CHECK(env_pdf(m, d) == 0 && env_pdf(m, e) == 0, "black texel pdf %g, black row pdf %g", env_pdf(m, d),
                  env_pdf(m, e));
            CHECK(env_eval(m, d).x == 0 && env_eval(m, env_uv_to_dir(0.5f / W, 0.5f / H)).x == t[0] * 1.5f, "eval applies scale");
        }
        /* importance sampling agrees with uniform sampling on the transformed map */
        estimate a = estimate_is(m, v3s(0), 200000, 21), b = estimate_uniform(m, v3s(0), 200000, 22);
        double z = (a.mean - b.mean) / sqrt(a.se * a.se + b.se * b.se);
        CHECK(fabs(z) < 4, "%s: ∫ lum dω: IS %.5f ± %.5f, uniform %.5f ± %.5f (%.1f se)", x ? "scaled" : "plain", a.mean,
              a.se, b.mean, b.se, z);
        env_free(m);
    }
    free(t);

    /* a black map: no sample, pdf 0 */
    float black[4 * 2 * 3] = {0};
    env_map *m = load_map("black", 4, 2, black, 1, NULL);
    vec3 d;
    float pdf = 1;
    env_sample(m, 0.3f, 0.6f, &d, &pdf);
    CHECK(pdf == 0 && env_pdf(m, v3(0, 1, 0)) == 0, "black map: sample pdf %g", pdf);
    env_free(m);
}

static void test_env_estimates(void) {
    enum { W = 64, H = 32, N = 200000 };
    float *t = sky_texels(W, H);
    xform rot = xf_rotate(-50, v3(1, 0.3f, 0.2f));
    const xform *xfs[] = {NULL, &rot};
    const vec3 normals[] = {v3(0, 1, 0), v3(0, -1, 0), v3_norm(v3(1, 0.2f, -0.5f)), v3_norm(v3(-0.3f, 0.1f, 1))};
    for (int x = 0; x < 2; ++x) {
        env_map *m = load_map(x ? "est_rot" : "est", W, H, t, 1, xfs[x]);
        exact e = exact_sums(m, v3(0, 1, 0), xfs[x]);
        CHECK(fabs(e.lum - m->power) < 1e-6 * e.lum, "power %g, texel sum %g", m->power, e.lum);
        estimate a = estimate_is(m, v3s(0), N, 31), b = estimate_uniform(m, v3s(0), N, 32);
        CHECK(fabs(a.mean - e.lum) < 4 * a.se + 1e-6 * e.lum && fabs(b.mean - e.lum) < 4 * b.se,
              "∫ lum dω: exact %.5f, IS %.5f ± %.5f, uniform %.5f ± %.5f", e.lum, a.mean, a.se, b.mean, b.se);
        /* per channel, through importance sampling */
        rng r;
        rng_seed(&r, 40, (uint64_t)x, 0, 0);
        double s[3] = {0}, s2[3] = {0};
        for (int k = 0; k < N; ++k) {
            vec3 d;
            float pdf;
            vec3 L = env_sample(m, rng_f(&r), rng_f(&r), &d, &pdf);
            double v[3] = {L.x / pdf, L.y / pdf, L.z / pdf};
            for (int c = 0; c < 3; ++c) s[c] += v[c], s2[c] += v[c] * v[c];
        }
        for (int c = 0; c < 3; ++c) {
            estimate ec = finish(s[c], s2[c], N);
            CHECK(fabs(ec.mean - e.rgb[c]) < 4 * ec.se + 1e-6, "channel %d: exact %.5f, IS %.5f ± %.5f", c, e.rgb[c],
                  ec.mean, ec.se);
        }
        for (size_t k = 0; k < sizeof normals / sizeof normals[0]; ++k) {
            exact en = exact_sums(m, normals[k], xfs[x]);
            a = estimate_is(m, normals[k], N, 50 + k);
            b = estimate_uniform(m, normals[k], N, 60 + k);
            double tol = 1e-4 * en.cos_lum; /* the cosine's kink inside horizon texels */
            CHECK(fabs(a.mean - en.cos_lum) < 4 * a.se + tol && fabs(b.mean - en.cos_lum) < 4 * b.se + tol,
                  "%s, normal %zu: ∫ lum cos dω exact %.5f, IS %.5f ± %.5f, uniform %.5f ± %.5f", x ? "rotated" : "plain",
                  k, en.cos_lum, a.mean, a.se, b.mean, b.se);
            CHECK(fabs(a.var - en.var_is) < 0.05 * en.var_is + 1e-9, "IS variance %g, exact %g", a.var, en.var_is);
        }
        env_free(m);
    }
    free(t);

    /* a faint sky with a sun one texel wide, 1e5 times brighter */
    enum { SW = 256, SH = 128 };
    float *sun = malloc(sizeof *sun * SW * SH * 3);
    for (int k = 0; k < SW * SH * 3; ++k) sun[k] = 0.05f;
    int si = 160, sj = 40;
    for (int c = 0; c < 3; ++c) sun[(sj * SW + si) * 3 + c] = 5000.0f;
    env_map *m = load_map("sun", SW, SH, sun, 1, NULL);
    vec3 n = env_uv_to_dir((si + 0.5f) / SW, (sj + 0.5f) / SH);
    exact e = exact_sums(m, n, NULL);
    estimate a = estimate_is(m, n, N, 71), b = estimate_uniform(m, n, N, 72);
    CHECK(fabs(a.mean - e.cos_lum) < 4 * a.se + 1e-4 * e.cos_lum, "sun: exact %.5f, IS %.5f ± %.5f", e.cos_lum, a.mean,
          a.se);
    /* uniform sampling hits the sun about 4 times in 10^5 samples: its exact variance is the
       fair comparison, its estimate only has to be within reach */
    CHECK(fabs(b.mean - e.cos_lum) < 4 * sqrt(e.var_uniform / N), "sun: uniform %.5f, exact %.5f ± %.5f", b.mean,
          e.cos_lum, sqrt(e.var_uniform / N));
    double ratio = e.var_is / e.var_uniform;
    CHECK(ratio < 1e-3, "sun: IS/uniform variance ratio %g", ratio);
    printf("sun map %dx%d: irradiance %.4f; variance per sample IS %.4g (sampled %.4g), uniform %.4g: ratio %.3g\n", SW,
           SH, e.cos_lum, e.var_is, a.var, e.var_uniform, ratio);
    env_free(m);
    free(sun);
}

/* ---------------------------------------------------------------------------------------
   Scene-level environment lights: light_prepare, light_* dispatch, errors
   --------------------------------------------------------------------------------------- */

static void test_env_light(void) {
    enum { W = 32, H = 16 };
    float *t = sky_texels(W, H);
    const char *path = write_map("scene_sky", W, H, t); /* a static buffer: copied below */
    char map_path[4096];
    snprintf(map_path, sizeof map_path, "%s", path);
    hz_scene s;
    memset(&s, 0, sizeof s);
    light lights[2];
    memset(lights, 0, sizeof lights);
    s.path = "lights_test.json";
    s.lights = lights;
    s.nlights = 2;
    lights[0].type = LIGHT_SPHERE;
    lights[0].center = v3(0, 5, 0);
    lights[0].radius = 1;
    lights[0].radiance = v3s(4);
    lights[1].type = LIGHT_ENVIRONMENT;
    lights[1].map = map_path;
    lights[1].scale = 2;
    lights[1].xf = xf_rotate(90, v3(0, 1, 0));
    lights[1].has_xf = 1;
    lights[1].radiance = v3s(1);
    hz_error err;
    CHECK(light_environment(&lights[1], v3(0, 1, 0)).x == 0, "an unprepared map is black");
    CHECK(light_prepare(&s, &err) == HZ_OK, "light_prepare: %s", err.message);
    const env_map *m = light_env_map(&lights[1]);
    CHECK(m && m->width == W && m->height == H && light_env_map(&lights[0]) == NULL, "map loaded");
    if (m) {
        rng r;
        rng_seed(&r, 3, 0, 0, 0);
        int bad = 0;
        for (int k = 0; k < 1000; ++k) {
            light_sample ls;
            vec3 p = v3(rng_f(&r), rng_f(&r), rng_f(&r));
            if (!light_sample_at(&lights[1], p, rng_f(&r), rng_f(&r), &ls)) {
                ++bad;
                continue;
            }
            vec3 L = light_environment(&lights[1], ls.wi);
            bad += ls.delta || !isinf(ls.dist) || fabsf(light_pdf(&lights[1], p, ls.wi) - ls.pdf) > 1e-6f * ls.pdf ||
                   L.x != ls.li.x || L.z != ls.li.z;
        }
        CHECK(bad == 0, "light_sample_at/light_pdf/light_environment disagree %d times", bad);
        /* scale and transform reach the lookup: world −X is the map's −Z */
        vec3 L = light_environment(&lights[1], v3(-1, 0, 0));
        vec3 want = env_eval(m, v3(-1, 0, 0));
        float u, v;
        env_dir_to_uv(v3(0, 0, -1), &u, &v);
        int i = (int)(u * W), j = (int)(v * H);
        const float *tex = t + (j * W + i) * 3;
        CHECK(L.x == want.x && fabsf(L.x - 2 * tex[0]) < 1e-5f, "world -X: %g, texel at map -Z x scale %g", L.x,
              2 * tex[0]);
        ray3 ray = {v3s(0), v3(-1, 0, 0), 0};
        CHECK(light_emitted(&lights[1], &ray, INFINITY).x == L.x, "light_emitted of the environment");
        light_prepare_selection(&s, box_empty());
        float w_sphere = HZ_PI * v3_lum(lights[0].radiance) / 25, w_env = (float)(m->power / 4);
        CHECK(fabsf(lights[1].select - w_env / (w_env + w_sphere)) < 1e-5f, "env selection %g, want %g",
              lights[1].select, w_env / (w_env + w_sphere));
        /* the power estimate is π × the average luminance (with scale) */
        double avg = 0;
        for (int k = 0; k < W * H; ++k) {
            int jj = k / W;
            double om = 2 * PI_D / W * (cos(PI_D * jj / H) - cos(PI_D * (jj + 1) / H));
            avg += 2 * v3_lum(v3(t[k * 3], t[k * 3 + 1], t[k * 3 + 2])) * om / (4 * PI_D);
        }
        CHECK(fabs(w_env - PI_D * avg) < 1e-4 * w_env, "env power %g, π·average luminance %g", w_env, PI_D * avg);
    }
    CHECK(light_prepare(&s, &err) == HZ_OK && light_env_map(&lights[1]) != NULL, "second light_prepare reloads");
    light_free_all(&s);
    CHECK(light_env_map(&lights[1]) == NULL, "light_free_all releases the map");

    /* a broken file: the message names the scene, the light and the file */
    char bad_path[4096];
    snprintf(bad_path, sizeof bad_path, "%s/test_lights_tmp_broken.exr", HZ_BUILD_DIR);
    FILE *f = fopen(bad_path, "wb");
    if (f) {
        fputs("not an exr", f);
        fclose(f);
    }
    lights[1].map = bad_path;
    hz_status st = light_prepare(&s, &err);
    CHECK(st != HZ_OK && strstr(err.message, "lights_test.json: lights[1].map: ") && strstr(err.message, bad_path),
          "broken map: %s", err.message);
    light_free_all(&s);
    /* non-finite texels */
    t[7] = NAN;
    env_map *mm = NULL;
    st = env_from_texels(&mm, W, H, t, 1, NULL, &err);
    CHECK(st == HZ_ERR_INVALID && !mm && strstr(err.message, "texel (2, 0)"), "NaN texel: %s", err.message);
    free(t);
}

/* ---------------------------------------------------------------------------------------
   Quads
   --------------------------------------------------------------------------------------- */

static light make_quad(vec3 corner, vec3 eu, vec3 ev, float L) {
    light l;
    memset(&l, 0, sizeof l);
    l.type = LIGHT_QUAD;
    l.corner = corner;
    l.edge_u = eu;
    l.edge_v = ev;
    l.radiance = v3s(L);
    return l;
}

/* Irradiance at p (normal n) from a uniform polygon of radiance L seen from its lit side:
   Lambert's contour formula E = L/2 · Σ γ_i (n · unit(v_i × v_i+1)). */
static double polygon_irradiance(const vec3 *verts, int nv, vec3 p, vec3 n, double L) {
    double sum = 0;
    for (int i = 0; i < nv; ++i) {
        vec3 a = v3_norm(v3_sub(verts[i], p)), b = v3_norm(v3_sub(verts[(i + 1) % nv], p));
        double g = acos(fmin(1.0, fmax(-1.0, (double)v3_dot(a, b))));
        sum += g * v3_dot(n, v3_norm(v3_cross(a, b)));
    }
    return 0.5 * L * fabs(sum);
}

/* E at p with normal n by next-event estimation of the quad: mean of L cos / pdf. */
static estimate quad_irradiance(const light *l, vec3 p, vec3 n, int N, uint64_t seed, int *bad) {
    rng r;
    rng_seed(&r, seed, 7, 0, 0);
    double s = 0, s2 = 0;
    vec3 nq = v3_cross(l->edge_u, l->edge_v);
    float size = fmaxf(v3_len(l->edge_u), v3_len(l->edge_v));
    for (int k = 0; k < N; ++k) {
        light_sample ls;
        double x = 0;
        if (light_sample_at(l, p, rng_f(&r), rng_f(&r), &ls)) {
            /* the point lies on the quad, and light_pdf agrees */
            vec3 q = v3_sub(v3_madd(p, ls.wi, ls.dist), l->corner);
            float nn = v3_dot(nq, nq);
            float a = v3_dot(v3_cross(q, l->edge_v), nq) / nn, b = v3_dot(v3_cross(l->edge_u, q), nq) / nn;
            float off = fabsf(v3_dot(q, nq)) / sqrtf(nn);
            float pdf2 = light_pdf(l, p, ls.wi);
            *bad += a < -1e-4f || a > 1 + 1e-4f || b < -1e-4f || b > 1 + 1e-4f || off > 1e-4f * size ||
                    fabsf(pdf2 - ls.pdf) > 2e-3f * ls.pdf || ls.delta || v3_dot(ls.wi, nq) >= 0;
            x = ls.li.x * fmax(0.0, v3_dot(n, ls.wi)) / ls.pdf;
        }
        s += x;
        s2 += x * x;
    }
    return finish(s, s2, N);
}

/* Exact irradiance on the axis of a square of side a at height h (four corner rectangles
   of the tabulated dA-to-rectangle form factor), × π L. */
static double square_axis_irradiance(double a, double h, double L) {
    double A = a / (2 * h), B = A;
    double F = (A / sqrt(1 + A * A) * atan(B / sqrt(1 + A * A)) + B / sqrt(1 + B * B) * atan(A / sqrt(1 + B * B))) /
               (2 * PI_D);
    return PI_D * L * 4 * F;
}

static void quad_case(const char *what, const light *l, vec3 p, vec3 n, double exact, int N) {
    int bad = 0;
    estimate e = quad_irradiance(l, p, n, N, 81, &bad);
    CHECK(bad == 0, "%s: %d samples off the quad or with a pdf that light_pdf does not give", what, bad);
    CHECK(fabs(e.mean - exact) < 4 * e.se + 1e-6 * exact, "%s: E = %.6f ± %.6f, exact %.6f (%.2f se)", what, e.mean, e.se,
          exact, (e.mean - exact) / e.se);
    printf("%s: E = %.6f ± %.6f, exact %.6f (%+.2f se, relative %.2g)\n", what, e.mean, e.se, exact,
           (e.mean - exact) / (e.se > 0 ? e.se : 1), (e.mean - exact) / exact);
    /* ∫ light_pdf dω = 1, by uniform sampling of a cone that holds the quad */
    vec3 centre = v3_add(l->corner, v3_scale(v3_add(l->edge_u, l->edge_v), 0.5f));
    vec3 axis = v3_norm(v3_sub(centre, p));
    vec3 corners[4] = {l->corner, v3_add(l->corner, l->edge_u), v3_add(l->corner, l->edge_v),
                       v3_add(v3_add(l->corner, l->edge_u), l->edge_v)};
    double half = 0;
    for (int c = 0; c < 4; ++c) half = fmax(half, acos(fmin(1.0, v3_dot(axis, v3_norm(v3_sub(corners[c], p))))));
    float cm = (float)cos(fmin(PI_D, 1.2 * half + 1e-3));
    rng r;
    rng_seed(&r, 90, 0, 0, 0);
    double s = 0, s2 = 0;
    const int M = 400000;
    for (int k = 0; k < M; ++k) {
        double x = light_pdf(l, p, smp_cone(axis, cm, rng_f(&r), rng_f(&r))) / smp_cone_pdf(cm);
        s += x;
        s2 += x * x;
    }
    estimate pi = finish(s, s2, M);
    CHECK(fabs(pi.mean - 1) < 4 * pi.se + 1e-3, "%s: ∫ light_pdf dω = %.4f ± %.4f", what, pi.mean, pi.se);
}

static void test_quads(void) {
    const int N = 200000;
    const float L = 3.0f;
    /* a square of side 2 at y = 1, lit side down: edge_u × edge_v = (2,0,0) × (0,0,2) = (0,-4,0) */
    vec3 eu = v3(2, 0, 0), ev = v3(0, 0, 2);
    vec3 nl = v3_cross(eu, ev);
    CHECK(nl.y < 0, "the test square faces down");
    light sq = make_quad(v3(-1, 1, -1), eu, ev, L);
    for (int k = 0; k < 3; ++k) {
        double h = k == 0 ? 0.25 : (k == 1 ? 1.0 : 4.0);
        vec3 p = v3(0, 1 - (float)h, 0);
        char what[96];
        snprintf(what, sizeof what, "square a=2, on the axis at h=%g (spherical rectangle)", h);
        quad_case(what, &sq, p, v3(0, 1, 0), square_axis_irradiance(2, h, L), N);
    }
    /* off the axis, tilted receiver: Lambert's polygon formula */
    vec3 verts[4] = {sq.corner, v3_add(sq.corner, eu), v3_add(v3_add(sq.corner, eu), ev), v3_add(sq.corner, ev)};
    vec3 p = v3(1.7f, 0.2f, -0.4f), n = v3_norm(v3(-0.5f, 1, 0.2f));
    quad_case("square, off axis, tilted receiver", &sq, p, n, polygon_irradiance(verts, 4, p, n, L), N);
    /* a tiny far square: area sampling */
    light tiny = make_quad(v3(-0.0025f, 1, -0.0025f), v3(0.005f, 0, 0), v3(0, 0, 0.005f), L);
    quad_case("square a=0.005 at h=1 (area sampling)", &tiny, v3(0, 0, 0), v3(0, 1, 0),
              square_axis_irradiance(0.005, 1, L), N);
    /* a parallelogram: area sampling */
    vec3 pu = v3(1.5f, 0, 0.2f), pv = v3(0.6f, 0.1f, -1.2f);
    light par = make_quad(v3(-0.5f, 1.2f, 0.4f), pu, pv, L);
    vec3 pn = v3_cross(pu, pv);
    vec3 pp = v3_add(v3(0.1f, 1.2f, -0.1f), v3_scale(v3_norm(pn), 0.7f));
    vec3 pverts[4] = {par.corner, v3_add(par.corner, pu), v3_add(v3_add(par.corner, pu), pv), v3_add(par.corner, pv)};
    vec3 rn = v3_scale(v3_norm(pn), -1.0f);
    quad_case("parallelogram (area sampling)", &par, pp, rn, polygon_irradiance(pverts, 4, pp, rn, L), N);

    /* nothing from the back */
    rng r;
    rng_seed(&r, 99, 0, 0, 0);
    vec3 above = v3(0.2f, 2, 0.1f);
    int lit = 0;
    for (int k = 0; k < 1000; ++k) {
        light_sample ls;
        lit += light_sample_at(&sq, above, rng_f(&r), rng_f(&r), &ls);
        lit += light_pdf(&sq, above, v3(0, -1, 0)) > 0;
    }
    CHECK(lit == 0, "the back side was sampled or given a pdf %d times", lit);
    CHECK(light_pdf(&sq, v3(0, 0, 0), v3(0, -1, 0)) == 0 && light_pdf(&sq, v3(0, 0, 0), v3(0, 1, 0)) > 0,
          "pdf only toward the quad");

    /* rays: opaque from both sides, emitting from the lit side only */
    light ls2[2] = {sq, make_quad(v3(0, 0, 0), v3(1, 0, 0), v3(0, 1, 0), 1)};
    ls2[1].type = LIGHT_SPHERE;
    ls2[1].center = v3(0, 3, 0);
    ls2[1].radius = 0.5f;
    ls2[1].radiance = v3s(7);
    hz_scene s;
    memset(&s, 0, sizeof s);
    s.lights = ls2;
    s.nlights = 2;
    float t = 0;
    ray3 up = {v3(0, 0, 0), v3(0, 1, 0), 0}, down = {v3(0.3f, 5, 0.2f), v3(0, -1, 0), 0};
    int hit = light_hit(&s, &up, 0, INFINITY, &t);
    CHECK(hit == 0 && fabsf(t - 1) < 1e-5f, "up: light %d at t=%g, want the quad at 1", hit, t);
    CHECK(light_emitted(&ls2[0], &up, t).x == L, "lit side emits %g", light_emitted(&ls2[0], &up, t).x);
    hit = light_hit(&s, &down, 0, INFINITY, &t);
    float t_sphere = 2 - sqrtf(0.25f - 0.13f);
    CHECK(hit == 1 && fabsf(t - t_sphere) < 1e-4f, "down: light %d at t=%g, want the sphere at %g", hit, t, t_sphere);
    hit = light_hit(&s, &down, 2.5f, INFINITY, &t);
    CHECK(hit == 0 && fabsf(t - 4) < 1e-5f, "down past the sphere: light %d at t=%g, want the quad at 4", hit, t);
    CHECK(light_emitted(&ls2[0], &down, t).x == 0, "back side emits nothing");
    CHECK(light_hit_sphere(&s, &down, 2.5f, INFINITY, &t) == 0, "light_hit_sphere is light_hit");
    CHECK(light_hit(&s, &down, 2.5f, 3.9f, &t) == -1, "tmax respected");
    ray3 miss = {v3(1.5f, 0, 0), v3(0, 1, 0), 0};
    CHECK(light_hit(&s, &miss, 0, INFINITY, &t) == -1, "a ray beside the quad misses");
    CHECK(light_samplable(&sq), "quads take part in next-event estimation");
    /* selection: a quad in front of the volumes outweighs the same quad seen from far */
    light_prepare_selection(&s, box_empty());
    CHECK(s.lights[0].select > 0 && s.lights[0].select < 1, "quad selection %g", s.lights[0].select);
}

int main(void) {
    test_env_mapping();
    test_env_pdf();
    test_env_estimates();
    test_env_light();
    test_quads();
    return tl_finish("test_lights");
}
