/* test_bsdf: for diffuse, rough conductor and rough dielectric (both sides), the pdf
   integrates to the fraction of samples kept, sampled directions pass a chi-square test
   against bsdf_pdf, and sample weights equal eval/pdf (eval includes |cos|); smooth
   dielectrics reflect with the Fresnel probability, refract by Snell's law, conserve
   energy, and ior 1 is invisible. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "bsdf.h"
#include "rng.h"
#include "sampling.h"
#include "testlib.h"

#define PI_D 3.14159265358979323846

static material mat(int type, vec3 refl, float ior, float rough) {
    material m;
    memset(&m, 0, sizeof m);
    m.type = type;
    m.reflectance = refl;
    m.ior = ior;
    m.roughness = rough;
    m.interior = -1;
    return m;
}

/* Direction at polar angle theta (degrees) from n, in the plane of n and its first tangent;
   negative side when below. */
static vec3 dir_at(vec3 n, float theta_deg, int below) {
    vec3 t, b;
    smp_basis(n, &t, &b);
    float th = theta_deg * HZ_PI / 180.0f;
    vec3 w = v3_add(v3_scale(t, sinf(th)), v3_scale(n, cosf(th)));
    return below ? v3_scale(w, -1) : w;
}

/* Exact Fresnel reflectance in double, from Snell's law (independent of bsdf.c). */
static double fresnel_ref(double cos_i, double n1, double n2) {
    double sin_i = sqrt(fmax(0, 1 - cos_i * cos_i));
    double sin_t = n1 / n2 * sin_i;
    if (sin_t >= 1) return 1;
    double cos_t = sqrt(1 - sin_t * sin_t);
    double rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
    double rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i);
    return 0.5 * (rs * rs + rp * rp);
}

/* ---- chi-square machinery ------------------------------------------------------------ */

enum { NZ = 20, NPHI = 40 };

typedef struct pdf_ctx {
    const material *m;
    vec3 ns, ng, wo, t, b;
    double phi; /* for the inner integral */
} pdf_ctx;

static double pdf_at(pdf_ctx *c, double z, double phi) {
    double r = sqrt(fmax(0, 1 - z * z));
    vec3 w = v3_add(v3_add(v3_scale(c->t, (float)(r * cos(phi))), v3_scale(c->b, (float)(r * sin(phi)))),
                    v3_scale(c->ns, (float)z));
    return bsdf_pdf(c->m, c->ns, c->ng, c->wo, v3_norm(w));
}

/* Adaptive Simpson in z at fixed phi, then in phi: the lobes are peaked, so a fixed grid
   would bias the expected counts of a million samples. */
static double simpson_z(pdf_ctx *c, double a, double b, double fa, double fm, double fb, double whole, double eps, int depth) {
    double m = 0.5 * (a + b), lm = 0.5 * (a + m), rm = 0.5 * (m + b);
    double flm = pdf_at(c, lm, c->phi), frm = pdf_at(c, rm, c->phi);
    double left = (m - a) / 6 * (fa + 4 * flm + fm), right = (b - m) / 6 * (fm + 4 * frm + fb);
    if (depth <= 0 || fabs(left + right - whole) <= 15 * eps) return left + right + (left + right - whole) / 15;
    return simpson_z(c, a, m, fa, flm, fm, left, eps / 2, depth - 1) + simpson_z(c, m, b, fm, frm, fb, right, eps / 2, depth - 1);
}

static double inner(pdf_ctx *c, double phi, double z0, double z1, double eps) {
    c->phi = phi;
    double fa = pdf_at(c, z0, phi), fb = pdf_at(c, z1, phi), fm = pdf_at(c, 0.5 * (z0 + z1), phi);
    double whole = (z1 - z0) / 6 * (fa + 4 * fm + fb);
    return simpson_z(c, z0, z1, fa, fm, fb, whole, eps, 10);
}

static double simpson_phi(pdf_ctx *c, double z0, double z1, double a, double b, double fa, double fm, double fb,
                          double whole, double eps, int depth) {
    double m = 0.5 * (a + b), lm = 0.5 * (a + m), rm = 0.5 * (m + b);
    double flm = inner(c, lm, z0, z1, eps), frm = inner(c, rm, z0, z1, eps);
    double left = (m - a) / 6 * (fa + 4 * flm + fm), right = (b - m) / 6 * (fm + 4 * frm + fb);
    if (depth <= 0 || fabs(left + right - whole) <= 15 * eps) return left + right + (left + right - whole) / 15;
    return simpson_phi(c, z0, z1, a, m, fa, flm, fm, left, eps / 2, depth - 1) +
           simpson_phi(c, z0, z1, m, b, fm, frm, fb, right, eps / 2, depth - 1);
}

/* ∫∫ pdf dz dφ over one bin (dω = dz dφ) */
static double bin_integral(pdf_ctx *c, double z0, double z1, double p0, double p1) {
    /* split each bin in 2 x 2 first so that a lobe between sample points is not missed */
    double sum = 0;
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) {
            double za = z0 + (z1 - z0) * i / 2, zb = z0 + (z1 - z0) * (i + 1) / 2;
            double pa = p0 + (p1 - p0) * j / 2, pb = p0 + (p1 - p0) * (j + 1) / 2;
            double eps = 1e-7;
            double fa = inner(c, pa, za, zb, eps), fb = inner(c, pb, za, zb, eps), fm = inner(c, 0.5 * (pa + pb), za, zb, eps);
            double whole = (pb - pa) / 6 * (fa + 4 * fm + fb);
            sum += simpson_phi(c, za, zb, pa, pb, fa, fm, fb, whole, eps, 8);
        }
    return sum;
}

/* Upper 0.001 quantile of chi-square with k degrees of freedom (Wilson-Hilferty; within a
   fraction of a percent for k >= 10). */
static double chi2_quantile_999(int k) {
    const double z = 3.090232306;
    double h = 2.0 / (9.0 * k);
    double c = 1 - h + z * sqrt(h);
    return k * c * c * c;
}

static const double *sort_key;
static int cmp_idx(const void *a, const void *b) {
    double x = sort_key[*(const int *)a], y = sort_key[*(const int *)b];
    return x < y ? -1 : x > y;
}

/* Samples n directions for wo, bins them in (cos θ, φ) about ns, and compares with bsdf_pdf
   integrated over each bin; checks the pdf's integral against the kept fraction and every
   sample's weight and pdf against eval and pdf. */
static void chi2_case(const char *name, const material *m, vec3 ns, vec3 ng, vec3 wo, int n, uint64_t seed) {
    static double expected[NZ * NPHI + 1];
    static int order[NZ * NPHI + 1];
    static long observed[NZ * NPHI + 1];
    memset(observed, 0, sizeof observed);
    pdf_ctx c = {m, ns, ng, wo, v3s(0), v3s(0), 0};
    smp_basis(ns, &c.t, &c.b);
    rng g;
    rng_seed(&g, seed, 1, 2, 3);
    long kept = 0, bad_pdf = 0, bad_weight = 0, bad_flags = 0;
    double worst_pdf = 0, worst_w = 0;
    for (int i = 0; i < n; ++i) {
        bsdf_sample_out s;
        float u1 = rng_f(&g), u2 = rng_f(&g), u3 = rng_f(&g);
        if (!bsdf_sample(m, ns, ng, wo, u1, u2, u3, &s)) continue;
        ++kept;
        float z = v3_dot(s.wi, ns);
        double phi = atan2(v3_dot(s.wi, c.b), v3_dot(s.wi, c.t));
        if (phi < 0) phi += 2 * PI_D;
        int iz = (int)((z + 1) * 0.5f * NZ), ip = (int)(phi / (2 * PI_D) * NPHI);
        iz = iz < 0 ? 0 : iz >= NZ ? NZ - 1 : iz;
        ip = ip < 0 ? 0 : ip >= NPHI ? NPHI - 1 : ip;
        observed[iz * NPHI + ip]++;
        /* the sample agrees with eval and pdf */
        float p = bsdf_pdf(m, ns, ng, wo, s.wi);
        double rp = fabs(p - s.pdf) / fmax(s.pdf, 1e-20);
        if (rp > worst_pdf) worst_pdf = rp;
        /* within 0.06° of the horizon float rounding of wi's cosine dominates (weights there
           are ~cos, tiny): compare those absolutely */
        int grazing = fabsf(v3_dot(s.wi, ns)) < 1e-3f;
        /* and in the far tails (next to total internal reflection 1 - F loses digits) */
        int tail = s.pdf < 1e-3f && rp < 1e-2;
        if (rp > 2e-3 && !tail && !(grazing && fabs(p - s.pdf) < 1e-3 * (1 + s.pdf))) {
            ++bad_pdf;
            if (getenv("HZ_TEST_VERBOSE")) printf("  bad pdf: cos_i %g pdf %g vs %g\n", v3_dot(s.wi, ns), s.pdf, p);
        }
        vec3 f = bsdf_eval(m, ns, ng, wo, s.wi);
        vec3 w = v3_scale(f, 1.0f / p); /* eval includes the cosine */
        vec3 dw = v3_sub(w, s.weight);
        double rw = fmax(fabsf(dw.x), fmax(fabsf(dw.y), fabsf(dw.z))) / fmax(v3_maxc(s.weight), 1e-20);
        if (rw > worst_w) worst_w = rw;
        if (!isfinite(rw) || (rw > 2e-3 && !(grazing && v3_maxc(v3_sub(w, s.weight)) < 1e-3f &&
                                              v3_maxc(v3_sub(s.weight, w)) < 1e-3f))) {
            ++bad_weight;
            if (getenv("HZ_TEST_VERBOSE")) printf("  bad weight: cos_i %g w %g vs %g pdf %g\n", v3_dot(s.wi, ns), s.weight.x, w.x, s.pdf);
        }
        int refl = v3_dot(s.wi, ng) * v3_dot(wo, ng) > 0;
        if ((s.flags & BSDF_SPECULAR) || (refl ? s.flags != BSDF_REFLECTION : s.flags != BSDF_TRANSMISSION) ||
            s.crossed == refl || (refl && s.eta != 1))
            ++bad_flags;
    }
    CHECK(bad_pdf == 0, "%s: sample pdf != bsdf_pdf for %ld of %ld samples (worst relative %g)", name, bad_pdf, kept, worst_pdf);
    CHECK(bad_weight == 0, "%s: weight != eval/pdf for %ld of %ld samples (worst relative %g)", name, bad_weight, kept, worst_w);
    CHECK(bad_flags == 0, "%s: wrong flags or crossing for %ld samples", name, bad_flags);

    double total = 0;
    for (int iz = 0; iz < NZ; ++iz)
        for (int ip = 0; ip < NPHI; ++ip) {
            double e = bin_integral(&c, -1 + 2.0 * iz / NZ, -1 + 2.0 * (iz + 1) / NZ, 2 * PI_D * ip / NPHI,
                                    2 * PI_D * (ip + 1) / NPHI);
            expected[iz * NPHI + ip] = e * n;
            total += e;
        }
    double frac = (double)kept / n;
    double sd = sqrt(fmax(frac * (1 - frac), 1e-6) / n);
    CHECK(total <= 1 + 2e-3, "%s: pdf integrates to %g > 1", name, total);
    CHECK(fabs(total - frac) < 5 * sd + 2e-3, "%s: pdf integrates to %.5f but %.5f of samples are kept", name, total, frac);
    /* one more cell: dropped samples */
    int cells = NZ * NPHI;
    expected[cells] = fmax(0, 1 - total) * n;
    observed[cells] = n - kept;
    ++cells;

    for (int i = 0; i < cells; ++i) order[i] = i;
    sort_key = expected;
    qsort(order, (size_t)cells, sizeof order[0], cmp_idx);
    double chi2 = 0, pe = 0, po = 0;
    int dof = 0;
    long impossible = 0;
    for (int k = 0; k < cells; ++k) {
        int i = order[k];
        if (expected[i] <= 0) {
            impossible += observed[i];
            continue;
        }
        if (expected[i] < 5 || pe > 0) {
            /* pool the small cells, smallest first, until the pool expects 5 */
            pe += expected[i];
            po += observed[i];
            if (pe >= 5) {
                chi2 += (po - pe) * (po - pe) / pe;
                ++dof;
                pe = po = 0;
            }
            continue;
        }
        chi2 += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
        ++dof;
    }
    if (pe > 0) { /* leftover pool */
        chi2 += (po - pe) * (po - pe) / pe;
        ++dof;
    }
    dof -= 1;
    CHECK(impossible == 0, "%s: %ld samples where the pdf is 0", name, impossible);
    double q = chi2_quantile_999(dof);
    CHECK(dof > 0 && chi2 < q, "%s: chi-square %.1f with %d dof (0.001 quantile %.1f)", name, chi2, dof, q);
    if (getenv("HZ_TEST_VERBOSE"))
        printf("%-40s kept %.4f ∫pdf %.4f chi2 %.1f / %.1f (%d dof) worst pdf %.2g weight %.2g\n", name, frac,
               total, chi2, q, dof, worst_pdf, worst_w);
}

/* ---- cases --------------------------------------------------------------------------- */

static void chi2_tests(void) {
    const int N = 1000000;
    vec3 z = v3(0, 0, 1);
    vec3 tilted = v3_norm(v3(0.3f, -0.5f, 0.8f));
    char name[128];
    uint64_t seed = 1;

    material dif = mat(MAT_DIFFUSE, v3(0.8f, 0.5f, 0.2f), 1, 0);
    chi2_case("diffuse, normal incidence", &dif, z, z, z, N, seed++);
    chi2_case("diffuse, 70 deg, tilted frame", &dif, tilted, tilted, dir_at(tilted, 70, 0), N, seed++);
    chi2_case("diffuse, from below", &dif, z, z, dir_at(z, 40, 1), N, seed++);
    {
        /* shading normal 15° off the geometric one: directions where they disagree drop */
        vec3 ns = v3_norm(v3(sinf(0.26f), 0, cosf(0.26f)));
        chi2_case("diffuse, bent shading normal", &dif, ns, z, dir_at(z, 60, 0), N, seed++);
    }

    const float croughs[] = {0.3f, 0.6f, 0.9f};
    const float thetas[] = {10, 45, 80};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            material m = mat(MAT_CONDUCTOR, v3(0.9f, 0.6f, 0.3f), 1, croughs[i]);
            snprintf(name, sizeof name, "conductor r=%.1f, %g deg", croughs[i], thetas[j]);
            chi2_case(name, &m, tilted, tilted, dir_at(tilted, thetas[j], 0), N, seed++);
        }
    {
        material m = mat(MAT_CONDUCTOR, v3(0.9f, 0.6f, 0.3f), 1, 0.5f);
        chi2_case("conductor r=0.5, from below", &m, z, z, dir_at(z, 30, 1), N, seed++);
    }

    const float droughs[] = {0.3f, 0.6f};
    const float iors[] = {1.5f, 1.33f, 0.8f};
    const float dthetas[] = {20, 70};
    for (int i = 0; i < 2; ++i)
        for (int k = 0; k < 3; ++k)
            for (int side = 0; side < 2; ++side)
                for (int j = 0; j < 2; ++j) {
                    material m = mat(MAT_DIELECTRIC, v3s(1), iors[k], droughs[i]);
                    snprintf(name, sizeof name, "dielectric r=%.1f ior=%.2f %s %g deg", droughs[i], iors[k],
                             side ? "inside" : "outside", dthetas[j]);
                    vec3 n = (i + k + j) % 2 ? tilted : z;
                    chi2_case(name, &m, n, n, dir_at(n, dthetas[j], side), N, seed++);
                }
    {
        material m = mat(MAT_DIELECTRIC, v3s(1), 1.5f, 0.5f);
        vec3 ns = v3_norm(v3(sinf(0.2f), 0, cosf(0.2f)));
        chi2_case("dielectric r=0.5, bent shading normal", &m, ns, z, dir_at(z, 50, 0), N, seed++);
        chi2_case("dielectric r=0.5, bent, inside", &m, ns, z, dir_at(z, 30, 1), N, seed++);
    }
}

static void smooth_dielectric_tests(void) {
    vec3 n = v3_norm(v3(-0.2f, 0.4f, 0.9f));
    material glass = mat(MAT_DIELECTRIC, v3s(1), 1.5f, 0);
    bsdf_sample_out s;
    CHECK(bsdf_is_delta(&glass), "smooth glass is delta");

    /* normal incidence: F = ((1.5-1)/(1.5+1))² = 0.04 from either side */
    for (int side = 0; side < 2; ++side) {
        vec3 wo = side ? v3_scale(n, -1) : n;
        float eta = side ? 1 / 1.5f : 1.5f;
        CHECK(bsdf_sample(&glass, n, n, wo, 0.5f, 0.5f, 0.0399f, &s) && s.flags == (BSDF_REFLECTION | BSDF_SPECULAR) &&
                  fabsf(s.pdf - 0.04f) < 1e-6f && !s.crossed && v3_len(v3_sub(s.wi, wo)) < 1e-5f &&
                  fabsf(s.weight.x - 1) < 1e-6f,
              "side %d: normal incidence reflects when u3 < 0.04 (pdf %g)", side, s.pdf);
        CHECK(bsdf_sample(&glass, n, n, wo, 0.5f, 0.5f, 0.0401f, &s) && s.flags == (BSDF_TRANSMISSION | BSDF_SPECULAR) &&
                  fabsf(s.pdf - 0.96f) < 1e-6f && s.crossed && v3_len(v3_add(s.wi, wo)) < 1e-5f &&
                  fabsf(s.eta - eta) < 1e-6f && fabsf(s.weight.y - 1 / (eta * eta)) < 1e-5f,
              "side %d: normal incidence transmits when u3 > 0.04 (weight %g, eta %g)", side, s.weight.y, s.eta);
        CHECK(fabsf(bsdf_fresnel_dielectric(side ? -1.0f : 1.0f, 1.5f) - 0.04f) < 1e-6f, "F(normal) = 0.04");
    }

    /* Fresnel at many angles, outside and inside (TIR beyond asin(1/1.5) ≈ 41.8°), against
       an independent double-precision formula; the sampler's reflection probability is F */
    const float angles[] = {0, 20, 41, 42, 56.309932f /* Brewster */, 75, 85, 89, 89.9f};
    for (size_t a = 0; a < sizeof angles / sizeof angles[0]; ++a)
        for (int side = 0; side < 2; ++side) {
            vec3 wo = dir_at(n, angles[a], side);
            double c = cos(angles[a] * PI_D / 180);
            double F = side ? fresnel_ref(c, 1.5, 1.0) : fresnel_ref(c, 1.0, 1.5);
            float Fb = bsdf_fresnel_dielectric(side ? -(float)c : (float)c, 1.5f);
            CHECK(fabs(Fb - F) < 2e-5, "F(%g deg, side %d) = %g, expected %g", angles[a], side, Fb, F);
            /* reflect probability */
            rng g;
            rng_seed(&g, 77, a, side, 0);
            int refl = 0, ok = 1;
            const int M = 200000;
            for (int i = 0; i < M; ++i) {
                if (!bsdf_sample(&glass, n, n, wo, rng_f(&g), rng_f(&g), rng_f(&g), &s)) { ok = 0; continue; }
                refl += (s.flags & BSDF_REFLECTION) != 0;
            }
            double fr = (double)refl / M, sd = sqrt(fmax(F * (1 - F), 1e-9) / M);
            CHECK(ok && fabs(fr - F) < 5 * sd + 1e-6, "%g deg side %d: reflected %.5f of samples, F = %.5f", angles[a], side, fr, F);
            if (F >= 1) CHECK(refl == M, "%g deg inside: total internal reflection always reflects", angles[a]);
            /* the refracted direction obeys Snell's law, in the plane of incidence */
            if (F < 1 && bsdf_sample(&glass, n, n, wo, 0.3f, 0.3f, 0.99999f, &s) && (s.flags & BSDF_TRANSMISSION)) {
                double sin_i = sqrt(fmax(0, 1 - c * c));
                double sin_t = v3_len(v3_cross(s.wi, n));
                double ni = side ? 1.5 : 1.0, nt = side ? 1.0 : 1.5;
                CHECK(fabs(ni * sin_i - nt * sin_t) < 1e-4, "%g deg side %d: Snell %g vs %g", angles[a], side, ni * sin_i, nt * sin_t);
                CHECK(fabs(v3_dot(v3_cross(wo, n), s.wi)) < 1e-5f, "%g deg: refraction leaves the plane", angles[a]);
                CHECK(v3_dot(s.wi, n) * v3_dot(wo, n) < 0 && s.crossed, "%g deg: refraction crosses", angles[a]);
            }
        }
    CHECK(bsdf_fresnel_dielectric(0.0f, 1.5f) == 1.0f, "F at exactly grazing incidence is 1");

    /* white furnace: weight, with the radiance factor 1/eta² undone, is 1 for every sample */
    rng g;
    rng_seed(&g, 99, 0, 0, 0);
    double sum = 0;
    int bad = 0;
    const int M = 200000;
    for (int i = 0; i < M; ++i) {
        vec3 wo = smp_uniform_sphere(rng_f(&g), rng_f(&g));
        if (fabsf(v3_dot(wo, n)) < 1e-4f) continue;
        if (!bsdf_sample(&glass, n, n, wo, rng_f(&g), rng_f(&g), rng_f(&g), &s)) { ++bad; continue; }
        double w = s.weight.x * ((s.flags & BSDF_TRANSMISSION) ? (double)s.eta * s.eta : 1.0);
        sum += w;
        if (fabs(w - 1) > 1e-5) ++bad;
    }
    CHECK(bad == 0 && fabs(sum / M - 1) < 1e-3, "smooth dielectric furnace: mean %g, %d bad samples", sum / M, bad);
    CHECK(bsdf_pdf(&glass, n, n, n, v3_scale(n, -1)) == 0 && v3_is_zero(bsdf_eval(&glass, n, n, n, n)),
          "delta lobes: pdf and eval are 0");
}

static void index_matched_tests(void) {
    vec3 n = v3_norm(v3(0.1f, 0.2f, 1));
    const float roughs[] = {0, 0.5f};
    for (int r = 0; r < 2; ++r) {
        material m = mat(MAT_DIELECTRIC, v3s(1), 1.0f, roughs[r]);
        CHECK(bsdf_is_delta(&m), "ior 1 is delta");
        rng g;
        rng_seed(&g, 5, (uint64_t)r, 0, 0);
        int bad = 0;
        for (int i = 0; i < 10000; ++i) {
            vec3 wo = smp_uniform_sphere(rng_f(&g), rng_f(&g));
            bsdf_sample_out s;
            if (!bsdf_sample(&m, n, n, wo, rng_f(&g), rng_f(&g), rng_f(&g), &s)) { ++bad; continue; }
            if (s.wi.x != -wo.x || s.wi.y != -wo.y || s.wi.z != -wo.z || s.weight.x != 1 || s.weight.y != 1 ||
                s.weight.z != 1 || s.flags != (BSDF_TRANSMISSION | BSDF_SPECULAR) || !s.crossed || s.eta != 1)
                ++bad;
        }
        CHECK(bad == 0, "ior 1, roughness %g: %d samples did not pass straight through", roughs[r], bad);
    }
}

static void other_tests(void) {
    vec3 n = v3(0, 0, 1);
    bsdf_sample_out s;
    /* matte never scatters */
    material matte = mat(MAT_MATTE, v3s(0), 1, 0);
    CHECK(!bsdf_sample(&matte, n, n, dir_at(n, 30, 0), 0.5f, 0.5f, 0.5f, &s), "matte gives no sample");
    CHECK(v3_is_zero(bsdf_eval(&matte, n, n, dir_at(n, 30, 0), dir_at(n, 10, 0))) &&
              bsdf_pdf(&matte, n, n, dir_at(n, 30, 0), dir_at(n, 10, 0)) == 0 && bsdf_is_delta(&matte),
          "matte: eval and pdf are 0");

    /* mirror: the reflected direction, weight Schlick F */
    material mirror = mat(MAT_CONDUCTOR, v3(0.9f, 0.5f, 0.1f), 1, 0);
    vec3 wo = dir_at(n, 60, 0);
    CHECK(bsdf_is_delta(&mirror), "mirror is delta");
    CHECK(bsdf_sample(&mirror, n, n, wo, 0.1f, 0.9f, 0.5f, &s) && s.flags == (BSDF_REFLECTION | BSDF_SPECULAR) &&
              fabsf(s.wi.x + wo.x) < 1e-6f && fabsf(s.wi.z - wo.z) < 1e-6f && !s.crossed,
          "mirror reflects");
    float k = powf(1 - 0.5f, 5);
    CHECK(fabsf(s.weight.x - (0.9f + 0.1f * k)) < 1e-5f && fabsf(s.weight.z - (0.1f + 0.9f * k)) < 1e-5f,
          "mirror weight is Schlick's F (%g %g %g)", s.weight.x, s.weight.y, s.weight.z);
    CHECK(bsdf_sample(&mirror, n, n, dir_at(n, 60, 1), 0.1f, 0.9f, 0.5f, &s) && v3_dot(s.wi, n) < 0,
          "a conductor reflects on the back too");

    /* diffuse: weight = reflectance; eval = R/π on wo's side only */
    material dif = mat(MAT_DIFFUSE, v3(0.25f, 0.5f, 0.75f), 1, 0);
    CHECK(bsdf_sample(&dif, n, n, wo, 0.3f, 0.7f, 0.5f, &s) && fabsf(s.weight.y - 0.5f) < 1e-6f &&
              s.flags == BSDF_REFLECTION && v3_dot(s.wi, n) > 0 && fabsf(s.pdf - v3_dot(s.wi, n) / HZ_PI) < 1e-6f,
          "diffuse sample");
    CHECK(fabsf(bsdf_eval(&dif, n, n, wo, dir_at(n, 20, 0)).z - 0.75f / HZ_PI * cosf(20 * HZ_PI / 180)) < 1e-6f &&
              v3_is_zero(bsdf_eval(&dif, n, n, wo, dir_at(n, 20, 1))) && !bsdf_is_delta(&dif),
          "diffuse eval");
    {
        /* wo above the surface but below a shading normal tilted 30°: ng shades instead */
        vec3 ns = v3_norm(v3(sinf(0.52f), 0, cosf(0.52f)));
        vec3 w = v3_norm(v3(-0.9f, 0, 0.2f));
        CHECK(v3_dot(w, ns) < 0 && v3_dot(w, n) > 0, "setup");
        CHECK(bsdf_sample(&dif, ns, n, w, 0.3f, 0.7f, 0.5f, &s) && v3_dot(s.wi, n) > 0 &&
                  fabsf(s.pdf - v3_dot(s.wi, n) / HZ_PI) < 1e-5f &&
                  fabsf(bsdf_pdf(&dif, ns, n, w, s.wi) - s.pdf) < 1e-5f,
              "wo below the shading hemisphere falls back to ng");
        chi2_case("diffuse, wo below the shading normal", &dif, ns, n, w, 1000000, 1000);
    }
    /* rough conductor and dielectric furnaces: single-scattering GGX loses some energy, never
       gains any (white reflectance, radiance factor undone) */
    const float roughs[] = {0.3f, 0.6f, 1.0f};
    for (int r = 0; r < 3; ++r) {
        material cm = mat(MAT_CONDUCTOR, v3s(1), 1, roughs[r]);
        material dm = mat(MAT_DIELECTRIC, v3s(1), 1.5f, roughs[r]);
        for (int side = 0; side < 2; ++side) {
            for (int th = 0; th < 3; ++th) {
                vec3 w = dir_at(n, 10 + 35 * th, side);
                rng g;
                rng_seed(&g, 3, (uint64_t)r, (uint64_t)side, (uint64_t)th);
                double sc = 0, sd = 0;
                const int M = 100000;
                for (int i = 0; i < M; ++i) {
                    float u1 = rng_f(&g), u2 = rng_f(&g), u3 = rng_f(&g);
                    if (bsdf_sample(&cm, n, n, w, u1, u2, u3, &s)) sc += s.weight.x;
                    if (bsdf_sample(&dm, n, n, w, u1, u2, u3, &s))
                        sd += s.weight.x * ((s.flags & BSDF_TRANSMISSION) ? (double)s.eta * s.eta : 1.0);
                }
                sc /= M;
                sd /= M;
                /* GGX α = 1 keeps about a third (much of the reflected lobe falls below) */
                double lo = roughs[r] < 0.5f ? 0.85 : roughs[r] < 0.9f ? 0.5 : 0.25;
                CHECK(sc <= 1.005 && sc > lo, "conductor r=%g %d deg: furnace %g", roughs[r], 10 + 35 * th, sc);
                CHECK(sd <= 1.005 && sd > lo, "dielectric r=%g side %d %d deg: furnace %g", roughs[r], side, 10 + 35 * th, sd);
            }
        }
    }
    CHECK(fabsf(bsdf_alpha(0.5f) - 0.25f) < 1e-7f, "alpha = roughness²");
}

int main(void) {
    smooth_dielectric_tests();
    index_matched_tests();
    other_tests();
    chi2_tests();
    return tl_finish("test_bsdf");
}
