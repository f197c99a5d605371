/* test_sampling: the Henyey-Greenstein pdf integrates to 1 and its sampler matches it (mean
   cosine = g, and a chi-square test over cosine bins); cone sampling stays in its cone. */
#include <math.h>
#include "rng.h"
#include "sampling.h"
#include "testlib.h"

static void hg_case(float g) {
    /* ∫ p dω = 2π ∫ p(cos) dcos by the midpoint rule */
    double integral = 0;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
        double c = -1 + (i + 0.5) * 2.0 / n;
        integral += smp_hg_pdf(g, (float)c) * 2.0 / n * 2 * HZ_PI;
    }
    CHECK(fabs(integral - 1) < 1e-3, "g=%g: HG pdf integrates to %g", g, integral);

    rng r;
    rng_seed(&r, 1, 2, 3, 0);
    vec3 wd = v3_norm(v3(0.3f, -0.5f, 0.8f));
    enum { BINS = 20, N = 200000 };
    int hist[BINS] = {0};
    double mean_cos = 0;
    int pdf_bad = 0;
    for (int i = 0; i < N; ++i) {
        float pdf;
        vec3 w = smp_hg(g, wd, rng_f(&r), rng_f(&r), &pdf);
        float c = v3_dot(w, wd);
        mean_cos += c;
        if (fabsf(pdf - smp_hg_pdf(g, c)) > 1e-3f * pdf + 1e-4f) ++pdf_bad;
        int b = (int)((c + 1) * 0.5f * BINS);
        hist[b < 0 ? 0 : (b >= BINS ? BINS - 1 : b)]++;
    }
    mean_cos /= N;
    CHECK(fabs(mean_cos - g) < 0.01, "g=%g: mean cosine %g", g, mean_cos);
    CHECK(pdf_bad == 0, "g=%g: returned pdf disagrees with smp_hg_pdf %d times", g, pdf_bad);
    /* chi-square against the pdf integrated over each cosine bin */
    double chi2 = 0;
    for (int b = 0; b < BINS; ++b) {
        double lo = -1 + 2.0 * b / BINS, hi = lo + 2.0 / BINS, p = 0;
        for (int k = 0; k < 1000; ++k) p += smp_hg_pdf(g, (float)(lo + (k + 0.5) * (hi - lo) / 1000)) * (hi - lo) / 1000 * 2 * HZ_PI;
        double e = p * N;
        if (e > 5) chi2 += (hist[b] - e) * (hist[b] - e) / e;
    }
    /* 19 degrees of freedom: P(chi2 > 43.8) = 0.001 */
    CHECK(chi2 < 43.8, "g=%g: chi-square %g over %d bins", g, chi2, BINS);
}

int main(void) {
    hg_case(0.0f);
    hg_case(0.5f);
    hg_case(-0.7f);
    hg_case(0.9f);
    rng r;
    rng_seed(&r, 9, 0, 0, 0);
    vec3 axis = v3_norm(v3(-1, 2, 0.5f));
    int out = 0;
    for (int i = 0; i < 10000; ++i) {
        vec3 w = smp_cone(axis, 0.99f, rng_f(&r), rng_f(&r));
        out += v3_dot(w, axis) < 0.99f - 1e-5f;
    }
    CHECK(out == 0, "%d cone samples left the cone", out);
    return tl_finish("test_sampling");
}
