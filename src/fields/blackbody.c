/* blackbody: the colour of a blackbody by temperature (Planck's law against the CIE colour
   matching functions, in linear Rec.709), tabulated once in mired, for temperature emission. */
#include <math.h>
#include <pthread.h>
#include "blackbody.h"

/* CIE 1931 2° colour matching functions: the multi-lobe fit of Wyman, Sloan & Shirley,
   "Simple Analytic Approximations to the CIE XYZ Color Matching Functions" (JCGT 2013),
   within a few percent of the tabulated functions; each lobe a Gaussian with different
   widths left and right of its peak. */
static double lobe(double l, double mu, double s1, double s2) {
    double t = (l - mu) / (l < mu ? s1 : s2);
    return exp(-0.5 * t * t);
}
static void cmf(double l, double *x, double *y, double *z) {
    *x = 1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7) - 0.065 * lobe(l, 501.1, 20.4, 26.2);
    *y = 0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1);
    *z = 1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8);
}

vec3 bb_rgb_exact(double kelvin) {
    if (!(kelvin > 0)) return v3s(0);
    const double c2 = 1.4387768775e-2; /* h c / k, m·K */
    double X = 0, Y = 0, Z = 0;
    for (double l = 360; l <= 830; l += 1) {
        double lm = l * 1e-9;
        /* Planck's law up to a constant factor (the result is normalised) */
        double b = 1.0 / (pow(lm * 1e6, 5) * expm1(c2 / (lm * kelvin)));
        double x, y, z;
        cmf(l, &x, &y, &z);
        X += b * x;
        Y += b * y;
        Z += b * z;
    }
    /* XYZ -> linear Rec.709 / sRGB primaries, D65 white */
    double r = 3.2404542 * X - 1.5371385 * Y - 0.4985314 * Z;
    double g = -0.9692660 * X + 1.8760108 * Y + 0.0415560 * Z;
    double bl = 0.0556434 * X - 0.2040259 * Y + 1.0572252 * Z;
    r = fmax(r, 0);
    g = fmax(g, 0);
    bl = fmax(bl, 0);
    double lum = 0.2126 * r + 0.7152 * g + 0.0722 * bl;
    if (!(lum > 0)) return v3s(0);
    return v3((float)(r / lum), (float)(g / lum), (float)(bl / lum));
}

/* 1000 K .. 40000 K, uniform in mired (1e6 / T), where the colour changes evenly */
#define BB_N 512
#define BB_MIRED_LO (1e6 / 40000.0)
#define BB_MIRED_HI (1e6 / 1000.0)
static vec3 bb_table[BB_N];
static pthread_once_t bb_once = PTHREAD_ONCE_INIT;

static void bb_build(void) {
    for (int i = 0; i < BB_N; ++i) {
        double m = BB_MIRED_LO + (BB_MIRED_HI - BB_MIRED_LO) * i / (BB_N - 1);
        bb_table[i] = bb_rgb_exact(1e6 / m);
    }
}

vec3 bb_rgb(float kelvin) {
    if (!(kelvin > 0)) return v3s(0);
    pthread_once(&bb_once, bb_build);
    double m = 1e6 / kelvin;
    double u = (m - BB_MIRED_LO) / (BB_MIRED_HI - BB_MIRED_LO) * (BB_N - 1);
    if (u <= 0) return bb_table[0];
    if (u >= BB_N - 1) return bb_table[BB_N - 1];
    int i = (int)u;
    float t = (float)(u - i);
    return v3_add(v3_scale(bb_table[i], 1 - t), v3_scale(bb_table[i + 1], t));
}
