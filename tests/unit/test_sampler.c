/* test_sampler: the dimension table of sampler.h. Independent mode is the PCG32 stream the
   renderer drew before the table, value for value; Sobol mode gives each (pixel, dimension)
   pair a 2D projection of far lower star discrepancy than independent samples, stratifies
   each 1D dimension, and is a pure function of (seed, pixel, index, dimension): what came
   before in the path changes nothing. Padding (a repeated slot, bounces past the table) is
   the stream's, so no dimension is ever used twice in one path. */
#include <math.h>
#include <string.h>
#include "rng.h"
#include "sampler.h"
#include "testlib.h"

/* Warnock's formula for the L2 star discrepancy of points in [0,1)². */
static double l2_star(const float (*p)[2], int n) {
    double a = 1.0 / 9.0, b = 0, c = 0;
    for (int i = 0; i < n; ++i) b += (1 - p[i][0] * p[i][0]) * (1 - p[i][1] * p[i][1]);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) c += (1 - fmax(p[i][0], p[j][0])) * (1 - fmax(p[i][1], p[j][1]));
    return sqrt(a - b / (2.0 * n) + c / ((double)n * n));
}

/* A path's worth of requests: camera slots, then per bounce the integrator's order. */
static void draw_path(sampler *sp, int bounces, float *out, int *n) {
    float u[2];
    *n = 0;
    spl_2d(sp, SPL_PIXEL, u);
    out[(*n)++] = u[0];
    out[(*n)++] = u[1];
    out[(*n)++] = spl_1d(sp, SPL_TIME);
    for (int b = 0; b < bounces; ++b) {
        spl_bounce(sp, b);
        out[(*n)++] = spl_1d(sp, SPL_FREE_FLIGHT);
        out[(*n)++] = spl_1d(sp, SPL_LIGHT_CHOICE);
        spl_2d(sp, SPL_LIGHT, u);
        out[(*n)++] = u[0];
        out[(*n)++] = u[1];
        out[(*n)++] = spl_1d(sp, SPL_RR);
        spl_2d(sp, SPL_SCATTER, u);
        out[(*n)++] = u[0];
        out[(*n)++] = u[1];
        out[(*n)++] = rng_f(&sp->g); /* a tracker's own draw between slots */
    }
}

static void check_independent_is_stream(void) {
    int bad = 0;
    for (uint32_t i = 0; i < 50; ++i) {
        sampler sp;
        spl_start(&sp, SAMPLER_INDEPENDENT, 1234, 77 + i, i);
        float got[400];
        int n;
        draw_path(&sp, 40, got, &n);
        rng g;
        rng_seed(&g, 1234, 77 + i, i, 0);
        for (int k = 0; k < n; ++k) bad += got[k] != rng_f(&g);
    }
    CHECK(bad == 0, "independent mode differs from the PCG32 stream in %d values", bad);
}

/* Any dimension's value is a function of (seed, pixel, index, dimension) alone. */
static void check_pure(void) {
    int bad = 0, same = 0;
    for (uint32_t i = 0; i < 64; ++i) {
        sampler a, b;
        spl_start(&a, SAMPLER_SOBOL, 5, 900, i);
        spl_start(&b, SAMPLER_SOBOL, 5, 900, i);
        float buf[400];
        int n;
        draw_path(&a, 3, buf, &n); /* a draws bounces 0..2 first, b jumps straight to 3 */
        spl_bounce(&a, 3);
        spl_bounce(&b, 3);
        float ua[2], ub[2];
        spl_2d(&a, SPL_SCATTER, ua);
        spl_2d(&b, SPL_SCATTER, ub);
        bad += ua[0] != ub[0] || ua[1] != ub[1];
        /* the second draw of a slot within a bounce is padding, never the first value again */
        spl_2d(&b, SPL_SCATTER, ub);
        same += ua[0] == ub[0] && ua[1] == ub[1];
    }
    CHECK(bad == 0, "%d samples' dimensions depend on the draws before them", bad);
    CHECK(same == 0, "a repeated slot returned its first value %d times", same);
    sampler p;
    spl_start(&p, SAMPLER_SOBOL, 5, 900, 0);
    spl_bounce(&p, SPL_TABLE_BOUNCES);
    CHECK(spl_dimension(&p, SPL_SCATTER) == -1, "bounce past the table has dimension %d", spl_dimension(&p, SPL_SCATTER));
    spl_bounce(&p, 2);
    CHECK(spl_dimension(&p, SPL_RR) == SPL_CAMERA_SLOTS + 2 * SPL_BOUNCE_SLOTS + SPL_RR, "table layout");
}

/* Per pixel, N samples of a 2D slot: Sobol's L2 star discrepancy at least 4x below
   independent samples' (random: about 0.023 at N = 256 by E[D²] = (1/4 − 1/9)/N). */
static void check_discrepancy(void) {
    enum { N = 256, PIXELS = 16 };
    static float p[N][2], q[N][2];
    const int bounce[3] = {SPL_CAMERA, 0, 7}, slot[3] = {SPL_PIXEL, SPL_LIGHT, SPL_SCATTER};
    for (int c = 0; c < 3; ++c) {
        double ds = 0, dr = 0;
        for (int px = 0; px < PIXELS; ++px) {
            for (int i = 0; i < N; ++i) {
                sampler a, b;
                spl_start(&a, SAMPLER_SOBOL, 3, (uint64_t)px * 31, (uint32_t)i);
                spl_start(&b, SAMPLER_INDEPENDENT, 3, (uint64_t)px * 31, (uint32_t)i);
                if (bounce[c] != SPL_CAMERA) {
                    spl_bounce(&a, bounce[c]);
                    spl_bounce(&b, bounce[c]);
                }
                spl_2d(&a, slot[c], p[i]);
                spl_2d(&b, slot[c], q[i]);
            }
            ds += l2_star((const float(*)[2])p, N);
            dr += l2_star((const float(*)[2])q, N);
        }
        printf("bounce %d slot %d: L2 star discrepancy sobol %.5f, independent %.5f\n", bounce[c], slot[c],
               ds / PIXELS, dr / PIXELS);
        CHECK(ds * 4 < dr, "bounce %d slot %d: sobol %.5f not 4x below independent %.5f", bounce[c], slot[c],
              ds / PIXELS, dr / PIXELS);
    }
    /* 1D slots: the first 2^m samples fall one in each of 2^m intervals */
    int bad = 0;
    for (int px = 0; px < 8; ++px) {
        int seen[64] = {0};
        for (int i = 0; i < 64; ++i) {
            sampler a;
            spl_start(&a, SAMPLER_SOBOL, 3, (uint64_t)px, (uint32_t)i);
            spl_bounce(&a, 4);
            int k = (int)(spl_1d(&a, SPL_FREE_FLIGHT) * 64);
            if (k < 0 || k >= 64 || seen[k]++) ++bad;
        }
    }
    CHECK(bad == 0, "1D free-flight dimension not stratified in %d cases", bad);
}

/* Across pixels, one sample's value is uniform (chi-square, 31 degrees of freedom, below
   31 + 6·7.9), and two dimensions of one sample are uncorrelated (|r| < 5 SE). */
static void check_uniform(void) {
    enum { BINS = 32, PIX = 32768 };
    int h[BINS] = {0};
    double sa = 0, sb = 0, sab = 0, saa = 0, sbb = 0;
    for (uint64_t px = 0; px < PIX; ++px) {
        sampler a;
        spl_start(&a, SAMPLER_SOBOL, 11, px, 3);
        spl_bounce(&a, 1);
        float x = spl_1d(&a, SPL_RR), u[2];
        spl_2d(&a, SPL_SCATTER, u);
        ++h[(int)(x * BINS)];
        sa += x; sb += u[0]; sab += x * u[0]; saa += x * x; sbb += u[0] * u[0];
    }
    double chi = 0, e = (double)PIX / BINS;
    for (int b = 0; b < BINS; ++b) chi += (h[b] - e) * (h[b] - e) / e;
    CHECK(chi < 31 + 6 * 7.9, "chi-square %.1f over pixels", chi);
    double cov = sab / PIX - sa * sb / ((double)PIX * PIX);
    double r = cov / sqrt((saa / PIX - sa * sa / ((double)PIX * PIX)) * (sbb / PIX - sb * sb / ((double)PIX * PIX)));
    CHECK(fabs(r) < 5.0 / sqrt((double)PIX), "dimensions correlate across pixels: r %.4f", r);
}

int main(void) {
    check_independent_is_stream();
    check_pure();
    check_discrepancy();
    check_uniform();
    return tl_finish("test_sampler");
}
