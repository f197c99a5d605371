/* vec: small 3-vector, colour and box arithmetic used everywhere (header-only). */
#ifndef HZ_VEC_H
#define HZ_VEC_H

#include <math.h>
#include <float.h>

typedef struct vec3 { float x, y, z; } vec3;
typedef struct box3 { vec3 lo, hi; } box3;

static inline vec3 v3(float x, float y, float z) { vec3 r = {x, y, z}; return r; }
static inline vec3 v3s(float s) { return v3(s, s, s); }
static inline vec3 v3_add(vec3 a, vec3 b) { return v3(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline vec3 v3_sub(vec3 a, vec3 b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline vec3 v3_mul(vec3 a, vec3 b) { return v3(a.x * b.x, a.y * b.y, a.z * b.z); }
static inline vec3 v3_scale(vec3 a, float s) { return v3(a.x * s, a.y * s, a.z * s); }
static inline vec3 v3_madd(vec3 a, vec3 b, float s) { return v3(a.x + b.x * s, a.y + b.y * s, a.z + b.z * s); }
static inline float v3_dot(vec3 a, vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline vec3 v3_cross(vec3 a, vec3 b) {
    return v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline float v3_len(vec3 a) { return sqrtf(v3_dot(a, a)); }
static inline vec3 v3_norm(vec3 a) { float l = v3_len(a); return l > 0 ? v3_scale(a, 1.0f / l) : a; }
/* plain comparisons: fminf/fmaxf are library calls under strict IEEE semantics */
static inline float minf(float a, float b) { return a < b ? a : b; }
static inline float maxf(float a, float b) { return a > b ? a : b; }
static inline vec3 v3_min(vec3 a, vec3 b) { return v3(minf(a.x, b.x), minf(a.y, b.y), minf(a.z, b.z)); }
static inline vec3 v3_max(vec3 a, vec3 b) { return v3(maxf(a.x, b.x), maxf(a.y, b.y), maxf(a.z, b.z)); }
static inline float v3_maxc(vec3 a) { return fmaxf(a.x, fmaxf(a.y, a.z)); }
static inline float v3_idx(vec3 a, int i) { return i == 0 ? a.x : (i == 1 ? a.y : a.z); }
static inline float v3_lum(vec3 c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }
static inline int v3_is_zero(vec3 a) { return a.x == 0 && a.y == 0 && a.z == 0; }

static inline box3 box_empty(void) {
    box3 b = {v3s(FLT_MAX), v3s(-FLT_MAX)};
    return b;
}
static inline int box_is_empty(box3 b) { return b.lo.x > b.hi.x || b.lo.y > b.hi.y || b.lo.z > b.hi.z; }
static inline box3 box_union(box3 a, box3 b) { box3 r = {v3_min(a.lo, b.lo), v3_max(a.hi, b.hi)}; return r; }
static inline box3 box_grow(box3 a, vec3 p) { box3 r = {v3_min(a.lo, p), v3_max(a.hi, p)}; return r; }
static inline box3 box_intersect(box3 a, box3 b) { box3 r = {v3_max(a.lo, b.lo), v3_min(a.hi, b.hi)}; return r; }
static inline int box_overlaps(box3 a, box3 b) {
    return a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && a.lo.y <= b.hi.y && b.lo.y <= a.hi.y &&
           a.lo.z <= b.hi.z && b.lo.z <= a.hi.z;
}
/* a contains b entirely */
static inline int box_contains(box3 a, box3 b) {
    return a.lo.x <= b.lo.x && a.lo.y <= b.lo.y && a.lo.z <= b.lo.z && a.hi.x >= b.hi.x &&
           a.hi.y >= b.hi.y && a.hi.z >= b.hi.z;
}
static inline int box_inside(box3 b, vec3 p) {
    return p.x >= b.lo.x && p.x <= b.hi.x && p.y >= b.lo.y && p.y <= b.hi.y && p.z >= b.lo.z && p.z <= b.hi.z;
}
static inline vec3 box_size(box3 b) { return v3_sub(b.hi, b.lo); }
static inline vec3 box_center(box3 b) { return v3_scale(v3_add(b.lo, b.hi), 0.5f); }
static inline float box_diag(box3 b) { return v3_len(box_size(b)); }

/* Slab test of the ray o + t·d (inv_d = 1/d) against b; clips [*t0, *t1]. Returns 1 on overlap. */
static inline int box_clip_ray(box3 b, vec3 o, vec3 inv_d, float *t0, float *t1) {
    float tx0 = (b.lo.x - o.x) * inv_d.x, tx1 = (b.hi.x - o.x) * inv_d.x;
    float ty0 = (b.lo.y - o.y) * inv_d.y, ty1 = (b.hi.y - o.y) * inv_d.y;
    float tz0 = (b.lo.z - o.z) * inv_d.z, tz1 = (b.hi.z - o.z) * inv_d.z;
    /* fminf/fmaxf drop the NaN that 0·inf gives on an axis-parallel ray lying in a slab plane */
    float lo = fmaxf(fmaxf(fminf(tx0, tx1), fminf(ty0, ty1)), fmaxf(fminf(tz0, tz1), *t0));
    float hi = fminf(fminf(fmaxf(tx0, tx1), fmaxf(ty0, ty1)), fminf(fmaxf(tz0, tz1), *t1));
    if (lo > hi) return 0;
    *t0 = lo;
    *t1 = hi;
    return 1;
}

typedef struct ray3 {
    vec3 o;      /* origin, world space */
    vec3 d;      /* direction, unit length, world space */
    float time;  /* shutter time */
} ray3;

static inline vec3 ray_at(const ray3 *r, float t) { return v3_madd(r->o, r->d, t); }
static inline vec3 v3_inv(vec3 d) { return v3(1.0f / d.x, 1.0f / d.y, 1.0f / d.z); }

#endif
