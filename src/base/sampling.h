/* sampling: direction sampling routines, each with its pdf beside it; random numbers are
   arguments, so every function is pure and testable. */
#ifndef HZ_SAMPLING_H
#define HZ_SAMPLING_H

#include "vec.h"

#define HZ_PI 3.14159265358979323846f
#define HZ_INV_4PI 0.07957747154594767f

/* Orthonormal basis around unit n (Duff et al. 2017). */
static inline void smp_basis(vec3 n, vec3 *t, vec3 *b) {
    float sign = copysignf(1.0f, n.z);
    float a = -1.0f / (sign + n.z);
    float bb = n.x * n.y * a;
    *t = v3(1.0f + sign * n.x * n.x * a, sign * bb, -sign * n.x);
    *b = v3(bb, sign + n.y * n.y * a, -n.y);
}

static inline vec3 smp_uniform_sphere(float u1, float u2) {
    float z = 1.0f - 2.0f * u1;
    float r = sqrtf(fmaxf(0.0f, 1.0f - z * z));
    float phi = 2.0f * HZ_PI * u2;
    return v3(r * cosf(phi), r * sinf(phi), z);
}

/* Uniform direction in the cone around unit axis whose half-angle θ has 1 − cos θ = om,
   given as such: for a small cone (a far sphere light, a sun disk) 1 − cos θ computed from a
   float cosine is all rounding, while om = sin²θ/(1 + cos θ) keeps its precision; so do
   sin t = √(v·(2 − v)), v = 1 − cos t. pdf below. */
static inline vec3 smp_cone_om(vec3 axis, float om, float u1, float u2) {
    float v = u1 * om;
    float cos_t = 1.0f - v, sin_t = sqrtf(fmaxf(0.0f, v * (2.0f - v)));
    float phi = 2.0f * HZ_PI * u2;
    vec3 t, b;
    smp_basis(axis, &t, &b);
    return v3_add(v3_add(v3_scale(t, sin_t * cosf(phi)), v3_scale(b, sin_t * sinf(phi))), v3_scale(axis, cos_t));
}
static inline float smp_cone_pdf_om(float om) { return 1.0f / (2.0f * HZ_PI * om); }
/* The same by the cosine of the half-angle (wide cones). */
static inline vec3 smp_cone(vec3 axis, float cos_max, float u1, float u2) {
    return smp_cone_om(axis, 1.0f - cos_max, u1, u2);
}
static inline float smp_cone_pdf(float cos_max) { return smp_cone_pdf_om(1.0f - cos_max); }

/* Henyey-Greenstein: cos_t is the cosine between the incoming propagation direction and the
   scattered one (g > 0 scatters forward). */
static inline float smp_hg_pdf(float g, float cos_t) {
    float d = 1.0f + g * g - 2.0f * g * cos_t;
    return HZ_INV_4PI * (1.0f - g * g) / (d * sqrtf(d));
}

/* Samples the scattered direction about the incoming propagation direction wd. */
static inline vec3 smp_hg(float g, vec3 wd, float u1, float u2, float *pdf) {
    float cos_t;
    if (fabsf(g) < 1e-3f) {
        cos_t = 1.0f - 2.0f * u1;
    } else {
        float sq = (1.0f - g * g) / (1.0f + g - 2.0f * g * u1);
        cos_t = (1.0f + g * g - sq * sq) / (2.0f * g);
    }
    cos_t = fminf(1.0f, fmaxf(-1.0f, cos_t));
    float sin_t = sqrtf(fmaxf(0.0f, 1.0f - cos_t * cos_t));
    float phi = 2.0f * HZ_PI * u2;
    vec3 t, b;
    smp_basis(wd, &t, &b);
    *pdf = smp_hg_pdf(g, cos_t);
    return v3_norm(v3_add(v3_add(v3_scale(t, sin_t * cosf(phi)), v3_scale(b, sin_t * sinf(phi))), v3_scale(wd, cos_t)));
}

static inline float smp_power_heuristic(float a, float b) {
    float a2 = a * a, b2 = b * b;
    return a2 + b2 > 0 ? a2 / (a2 + b2) : 0.0f;
}

/* Tent filter of radius 1 pixel, by inversion: an offset in (-1, 1). */
static inline float smp_tent(float u) {
    return u < 0.5f ? sqrtf(2.0f * u) - 1.0f : 1.0f - sqrtf(2.0f - 2.0f * u);
}

#endif
