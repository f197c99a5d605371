/* ellipsoid: a sphere under a non-similar affine map, intersected exactly in its local space
   as an Embree user geometry (tessellating would facet it). */
#include <math.h>
#include "ellipsoid.h"

/* Closest root of |to_local(o + t·d) - c| = r with t in [tn, tf]. */
static int ellipsoid_root(const sshape *sh, vec3 o, vec3 d, float tn, float tf, float *t) {
    const float *m = sh->to_local.m;
    double ol[3], dl[3];
    for (int i = 0; i < 3; ++i) {
        ol[i] = (double)m[i * 4] * o.x + (double)m[i * 4 + 1] * o.y + (double)m[i * 4 + 2] * o.z +
                m[i * 4 + 3] - (double)v3_idx(sh->c, i);
        dl[i] = (double)m[i * 4] * d.x + (double)m[i * 4 + 1] * d.y + (double)m[i * 4 + 2] * d.z;
    }
    double a = dl[0] * dl[0] + dl[1] * dl[1] + dl[2] * dl[2];
    double b = 2 * (ol[0] * dl[0] + ol[1] * dl[1] + ol[2] * dl[2]);
    double c = ol[0] * ol[0] + ol[1] * ol[1] + ol[2] * ol[2] - (double)sh->r * sh->r;
    double disc = b * b - 4 * a * c;
    if (!(a > 0) || disc < 0) return 0;
    double q = -0.5 * (b + copysign(sqrt(disc), b));
    double t0 = q / a, t1 = q != 0 ? c / q : t0;
    if (t0 > t1) { double s = t0; t0 = t1; t1 = s; }
    if (t0 >= tn && t0 <= tf) { *t = (float)t0; return 1; }
    if (t1 >= tn && t1 <= tf) { *t = (float)t1; return 1; }
    return 0;
}

static void ellipsoid_bounds(const struct RTCBoundsFunctionArguments *a) {
    const sshape *sh = a->geometryUserPtr;
    struct RTCBounds *b = a->bounds_o;
    b->lower_x = sh->bounds.lo.x; b->lower_y = sh->bounds.lo.y; b->lower_z = sh->bounds.lo.z;
    b->upper_x = sh->bounds.hi.x; b->upper_y = sh->bounds.hi.y; b->upper_z = sh->bounds.hi.z;
}

/* RTCRayN and RTCHitN are structure-of-arrays of N lanes (rtcore_ray.h; the accessors there
   are C++ only): ray fields 0..11, then hit fields from 12·N. */
static void ellipsoid_intersect(const struct RTCIntersectFunctionNArguments *a) {
    const sshape *sh = a->geometryUserPtr;
    float *f = (float *)a->rayhit;
    unsigned *u = (unsigned *)a->rayhit;
    unsigned N = a->N;
    for (unsigned i = 0; i < N; ++i) {
        if (!a->valid[i] || !(u[9 * N + i] & sh->vis)) continue;
        vec3 o = v3(f[0 * N + i], f[1 * N + i], f[2 * N + i]);
        vec3 d = v3(f[4 * N + i], f[5 * N + i], f[6 * N + i]);
        float t;
        if (!ellipsoid_root(sh, o, d, f[3 * N + i], f[8 * N + i], &t)) continue;
        f[8 * N + i] = t;
        float *h = f + 12 * N;
        unsigned *hu = u + 12 * N;
        h[0 * N + i] = 0; h[1 * N + i] = 0; h[2 * N + i] = 1; /* Ng: recomputed in fill_hit */
        h[3 * N + i] = 0; h[4 * N + i] = 0;
        hu[5 * N + i] = a->primID;
        hu[6 * N + i] = a->geomID;
        hu[7 * N + i] = a->context->instID[0];
    }
}

static void ellipsoid_occluded(const struct RTCOccludedFunctionNArguments *a) {
    const sshape *sh = a->geometryUserPtr;
    float *f = (float *)a->ray;
    unsigned *u = (unsigned *)a->ray;
    unsigned N = a->N;
    for (unsigned i = 0; i < N; ++i) {
        if (!a->valid[i] || !(u[9 * N + i] & sh->vis)) continue;
        vec3 o = v3(f[0 * N + i], f[1 * N + i], f[2 * N + i]);
        vec3 d = v3(f[4 * N + i], f[5 * N + i], f[6 * N + i]);
        float t;
        if (ellipsoid_root(sh, o, d, f[3 * N + i], f[8 * N + i], &t)) f[8 * N + i] = -INFINITY;
    }
}

void ellipsoid_attach(sshape *sh) {
    rtcSetGeometryUserPrimitiveCount(sh->geom, 1);
    rtcSetGeometryUserData(sh->geom, sh);
    rtcSetGeometryBoundsFunction(sh->geom, ellipsoid_bounds, NULL);
    rtcSetGeometryIntersectFunction(sh->geom, ellipsoid_intersect);
    rtcSetGeometryOccludedFunction(sh->geom, ellipsoid_occluded);
}
