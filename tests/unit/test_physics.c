/* test_physics: analytic checks of the renderer — slab alpha against 1 − e^(−σL), black
   albedo-0 slabs, the transmittance of a soft sphere (closed-form optical depth) as each ray
   class sees it (camera rays, both alpha estimators, indirect rays after a mirror, shadow
   rays to a floor) fitted for an extinction scale, white furnaces (multiple scattering and
   NEE together), determinism across thread counts — for every accel mode. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "testlib.h"

static const char *ACCELS[] = {"none", "grid", "octree"};
#define NACCELS 3

/* Orthographic camera looking down −Z through a slab of thickness L and extinction sigma. */
static void slab_case(const char *accel, double sigma, double L, const char *estimator) {
    char json[2048];
    const int spp = tl_scaled(512);
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\","
             "\"render\":{\"width\":16,\"height\":16,\"spp\":%d,\"accel\":\"%s\",\"alpha_estimator\":\"%s\"},"
             "\"camera\":{\"type\":\"orthographic\",\"height\":2,\"transform\":[{\"translate\":[0,0,5]}]},"
             "\"lights\":[{\"type\":\"distant\",\"direction\":[0,0,-1],\"irradiance\":[1,1,1]}],"
             "\"volumes\":[{\"density\":{\"type\":\"constant\",\"value\":%.17g,"
             "\"bounds\":[[-3,-3,%.17g],[3,3,%.17g]]},\"albedo\":[0,0,0]}]}",
             spp, accel, estimator, sigma, -0.5 * L, 0.5 * L);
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
        se = sqrt(expect * (1 - expect) / (n * spp));
    }
    CHECK(fabs(mean - expect) <= 4 * se + 1e-6, "accel %s, %s, sigma*L=%g: mean alpha %.6f, expected %.6f (%.2f se)",
          accel, estimator, sigma * L, mean, expect, (mean - expect) / se);
    CHECK(rgb == 0.0, "accel %s: albedo-0 slab has colour %g (must be 0)", accel, rgb);
    hz_scene_free(s);
}

/* ---------------------------------------------------------------- soft-sphere transmittance */

/* The density "sphere" of radius R with a linear falloff of width F (1 at r <= R − F, then
   (R − r)/F down to 0 at R): its optical depth along a line at distance b from the centre,
   per unit of extinction, in closed form. With G(s) = s·√(b²+s²)/2 + b²·ln(s + √(b²+s²))/2,
   ∫ (R − √(b²+s²)) ds = R·s − G(s). */
#define SR 1.0
#define SF 0.6
static double G(double b, double s) { double h = sqrt(b * b + s * s); return 0.5 * s * h + 0.5 * b * b * log(s + h); }
static double soft_depth(double b) {
    if (b >= SR) return 0;
    double so = sqrt(SR * SR - b * b), ri = SR - SF, si = b < ri ? sqrt(ri * ri - b * b) : 0;
    return 2 * si + 2 * (SR * (so - si) - (G(b, so) - G(b, si))) / SF;
}

/* Expected value of f(τ) and of −τ·f'(τ)·…: for each pixel of a W×W orthographic view of
   height H centred on the sphere, the tent-filtered mean of T = e^(−k·σ·τ(b)) at k = 1 and
   its derivative in k (the extinction scale). */
#define SW 32
#define SH 2.0
static double sphere_T[SW * SW], sphere_dT[SW * SW];
static void sphere_expect(double sigma) {
    const int K = 40;
    for (int y = 0; y < SW; ++y)
        for (int x = 0; x < SW; ++x) {
            double t = 0, dt = 0, wsum = 0;
            for (int j = 0; j < K; ++j)
                for (int i = 0; i < K; ++i) {
                    double du = -1 + (i + 0.5) * 2.0 / K, dv = -1 + (j + 0.5) * 2.0 / K;
                    double w = (1 - fabs(du)) * (1 - fabs(dv));
                    double px = SH / SW, wx = (x + 0.5 + du) * px - SH / 2, wy = SH / 2 - (y + 0.5 + dv) * px;
                    double tau = sigma * soft_depth(sqrt(wx * wx + wy * wy)), T = exp(-tau);
                    t += w * T;
                    dt += w * -tau * T;
                    wsum += w;
                }
            sphere_T[y * SW + x] = t / wsum;
            sphere_dT[y * SW + x] = dt / wsum;
        }
}

/* Compares a channel of the W×W film with a + b·T (T per pixel from sphere_expect) and fits
   the extinction scale k (a 3% extinction bias is k = 1.03) by least squares on the
   derivative, k − 1 = Σ w·r / Σ w·g (g = b·dT/dk, r the residual), its standard error from
   the pixels' variances: with `bernoulli` each sample is 0 or |b|, whose variance is known
   exactly, and w = g/v; otherwise (ratio tracking) the film's sample variances, pooled, and
   w = g, since a pixel's own sample variance is unreliable where collisions are rare.
   Checks: k = 1 within 4 standard errors; χ² over 16 groups of pixels (by expected value)
   within 6 of its standard deviations of 16, and with exact variances also χ² over the
   pixels; pixels whose footprint misses the medium exact. */
static int by_T(const void *a, const void *b) {
    double x = sphere_T[*(const int *)a], y = sphere_T[*(const int *)b];
    return (x > y) - (x < y);
}
static void fit_scale(const hz_scene *s, int ch, double a, double b, int bernoulli, int spp, const char *what) {
    static int order[SW * SW];
    static double res[SW * SW], var[SW * SW];
    double num = 0, den = 0, ev = 0, chi2 = 0;
    int n = 0, nchi = 0, off_bad = 0;
    for (int i = 0; i < SW * SW; ++i) {
        double m[4], v[4];
        hz_film_pixel(s, i % SW, i / SW, m, v);
        double e = a + b * sphere_T[i], g = b * sphere_dT[i];
        res[i] = m[ch] - e;
        var[i] = bernoulli ? b * b * sphere_T[i] * (1 - sphere_T[i]) / spp : v[ch];
        if (sphere_T[i] == 1) { /* off the medium */
            if (fabs(res[i]) > 1e-6) ++off_bad;
            continue;
        }
        order[n++] = i;
        double w = bernoulli ? g / var[i] : g;
        num += w * res[i];
        den += w * g;
        ev += w * w * var[i];
        /* the per-pixel χ² where both outcomes are expected 5 times or more (rarer ones
           have a heavy tail) */
        if (bernoulli && spp * fmin(sphere_T[i], 1 - sphere_T[i]) >= 5) {
            chi2 += res[i] * res[i] / var[i];
            ++nchi;
        }
    }
    double k = 1 + num / den, se = sqrt(ev) / fabs(den), z = (k - 1) / se;
    qsort(order, (size_t)n, sizeof *order, by_T);
    double gchi2 = 0;
    for (int q = 0; q < 16; ++q) {
        double R = 0, V = 0;
        for (int j = q * n / 16; j < (q + 1) * n / 16; ++j) {
            R += res[order[j]];
            V += var[order[j]];
        }
        gchi2 += V > 0 ? R * R / V : 0;
    }
    CHECK(fabs(z) <= 4, "%s: extinction scale %.4f ± %.4f (%.2f se)", what, k, se, z);
    CHECK(gchi2 <= 16 + 6 * sqrt(32.0), "%s: χ² %.1f over 16 groups of pixels", what, gchi2);
    if (bernoulli) CHECK(chi2 <= nchi + 6 * sqrt(2.0 * nchi), "%s: χ² %.1f over %d pixels", what, chi2, nchi);
    CHECK(off_bad == 0, "%s: %d pixels off the medium are not exact", what, off_bad);
    printf("  %s: extinction scale %.4f ± %.4f (%+.2f se; a 3%% bias is %.1f se), χ² %.1f/16 groups", what, k, se, z,
           0.03 / se, gchi2);
    if (bernoulli) printf(", %.0f/%d pixels", chi2, nchi);
    printf("\n");
}

/* The soft sphere (σ = 2.5: optical depth 3.5 through the centre) seen by each ray class:
   camera rays (RGB in front of a sky of 1: T) and the alpha pass (1 − T) with either
   estimator; indirect rays (the sphere hidden from camera rays, between the camera and a
   mirror of reflectance 0.9 that faces it: 0.9·T; twice the samples, since only this render
   checks them); shadow rays (the sphere seen by shadow
   rays only, between a distant light of irradiance π and a diffuse floor of reflectance 0.5:
   0.5·T, by residual ratio tracking). */
static void soft_sphere_case(const char *accel, int classes) {
    const double sigma = 2.5;
    const int spp = tl_scaled(320);
    sphere_expect(sigma);
    const char *cam = "\"camera\":{\"type\":\"orthographic\",\"height\":2.0,\"transform\":[{\"translate\":[0,0,5]}]}";
    char sphere[512];
    for (int k = 0; k < (classes ? 4 : 2); ++k) {
        const char *vis = k == 2 ? ",\"visibility\":{\"camera\":false}"
                                 : (k == 3 ? ",\"visibility\":{\"camera\":false,\"indirect\":false}" : "");
        snprintf(sphere, sizeof sphere,
                 "\"volumes\":[{\"density\":{\"type\":\"sphere\",\"value\":%g,\"radius\":%g,\"falloff\":%g},"
                 "\"albedo\":[0,0,0]%s,\"transform\":[{\"translate\":[0,0,%g]}]}]",
                 sigma, SR, SF, vis, k >= 2 ? 2.5 : 0.0);
        const char *rest[4] = {
            "\"lights\":[{\"type\":\"environment\",\"radiance\":[1,1,1]}]",
            "\"lights\":[{\"type\":\"environment\",\"radiance\":[1,1,1]}]",
            "\"lights\":[{\"type\":\"environment\",\"radiance\":[1,1,1]}],"
            "\"materials\":{\"m\":{\"type\":\"conductor\",\"reflectance\":[0.9,0.9,0.9],\"roughness\":0}},"
            "\"shapes\":[{\"type\":\"quad\",\"corner\":[-3,-3,0],\"edge_u\":[6,0,0],\"edge_v\":[0,6,0],\"material\":\"m\"}]",
            "\"lights\":[{\"type\":\"distant\",\"direction\":[0,0,-1],\"irradiance\":[3.14159265358979,"
            "3.14159265358979,3.14159265358979],\"angle\":0}],"
            "\"materials\":{\"m\":{\"type\":\"diffuse\",\"reflectance\":[0.5,0.5,0.5]}},"
            "\"shapes\":[{\"type\":\"quad\",\"corner\":[-3,-3,0],\"edge_u\":[6,0,0],\"edge_v\":[0,6,0],\"material\":\"m\"}]"};
        char json[4096];
        snprintf(json, sizeof json,
                 "{\"format\":\"haze-1\",\"render\":{\"width\":%d,\"height\":%d,\"spp\":%d,\"seed\":%d,"
                 "\"accel\":\"%s\",\"alpha_estimator\":\"%s\",\"max_depth\":2},%s,%s,%s}",
                 SW, SW, k == 2 ? 2 * spp : spp, 11 + k, accel, k == 1 ? "ratio" : "delta", cam, rest[k], sphere);
        hz_scene *s = tl_render(tl_write_scene("soft_sphere", json), NULL, NULL);
        CHECK(s != NULL, "soft sphere %d (%s) renders", k, accel);
        if (!s) continue;
        char what[128];
        if (k == 0) {
            snprintf(what, sizeof what, "accel %s, camera rays", accel);
            fit_scale(s, 1, 0, 1, 1, spp, what);
            snprintf(what, sizeof what, "accel %s, alpha (delta)", accel);
            fit_scale(s, 3, 1, -1, 1, spp, what);
        } else if (k == 1) {
            snprintf(what, sizeof what, "accel %s, alpha (ratio)", accel);
            fit_scale(s, 3, 1, -1, 0, spp, what);
        } else if (k == 2) {
            snprintf(what, sizeof what, "accel %s, indirect rays after a mirror", accel);
            fit_scale(s, 1, 0, 0.9, 1, 2 * spp, what);
        } else {
            snprintf(what, sizeof what, "accel %s, shadow rays to a floor", accel);
            fit_scale(s, 1, 0, 0.5, 0, spp, what);
        }
        hz_scene_free(s);
    }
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
                /* the slack is the float film's resolution of a variance: where 1 sample of 256
                   scatters (the others see the sky, exactly 1) the sums of squares round at
                   ulp(256) = 3e-5, so se reads 0 while the mean is off 1 by a legal 1.3e-5 */
                double se = sqrt(v[c]);
                if (fabs(m[c] - 1.0) > 4 * se + 1e-4) {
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
        soft_sphere_case(ACCELS[a], a == 2);
        furnace_case(ACCELS[a], 0.0, 2.0);
        furnace_case(ACCELS[a], 0.6, 4.0);
        determinism_case(ACCELS[a]);
    }
    return tl_finish("test_physics");
}
