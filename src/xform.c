/* xform: affine transform construction, products, inverses and box bounds. */
#include "xform.h"

xform xf_identity(void) {
    xform x = {{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0}};
    return x;
}

xform xf_translate(vec3 t) {
    xform x = xf_identity();
    x.m[3] = t.x; x.m[7] = t.y; x.m[11] = t.z;
    return x;
}

xform xf_scale(vec3 s) {
    xform x = xf_identity();
    x.m[0] = s.x; x.m[5] = s.y; x.m[10] = s.z;
    return x;
}

xform xf_rotate(float degrees, vec3 axis) {
    vec3 a = v3_norm(axis);
    double th = (double)degrees * 3.14159265358979323846 / 180.0;
    float c = (float)cos(th), s = (float)sin(th), t = 1 - c;
    xform x = {{t * a.x * a.x + c, t * a.x * a.y - s * a.z, t * a.x * a.z + s * a.y, 0,
                t * a.x * a.y + s * a.z, t * a.y * a.y + c, t * a.y * a.z - s * a.x, 0,
                t * a.x * a.z - s * a.y, t * a.y * a.z + s * a.x, t * a.z * a.z + c, 0}};
    return x;
}

xform xf_look_at(vec3 eye, vec3 target, vec3 up, int *ok) {
    vec3 f = v3_sub(target, eye);
    vec3 r = v3_cross(f, up);
    *ok = v3_len(f) > 0 && v3_len(r) > 1e-6f * v3_len(f) * v3_len(up);
    if (!*ok) return xf_identity();
    vec3 z = v3_norm(v3_scale(f, -1)); /* camera looks down -Z */
    vec3 xa = v3_norm(r);
    vec3 ya = v3_cross(z, xa);
    xform x = {{xa.x, ya.x, z.x, eye.x, xa.y, ya.y, z.y, eye.y, xa.z, ya.z, z.z, eye.z}};
    return x;
}

xform xf_mul(xform a, xform b) {
    xform r;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 4; ++j) {
            float v = a.m[i * 4 + 0] * b.m[0 * 4 + j] + a.m[i * 4 + 1] * b.m[1 * 4 + j] +
                      a.m[i * 4 + 2] * b.m[2 * 4 + j];
            if (j == 3) v += a.m[i * 4 + 3];
            r.m[i * 4 + j] = v;
        }
    }
    return r;
}

int xf_inverse(xform a, xform *out) {
    const float *m = a.m;
    double c00 = (double)m[5] * m[10] - (double)m[6] * m[9];
    double c01 = (double)m[6] * m[8] - (double)m[4] * m[10];
    double c02 = (double)m[4] * m[9] - (double)m[5] * m[8];
    double det = m[0] * c00 + m[1] * c01 + m[2] * c02;
    if (!(fabs(det) > 1e-30) || !isfinite(det)) return 0;
    double id = 1.0 / det;
    double inv[9];
    inv[0] = c00 * id;
    inv[1] = ((double)m[2] * m[9] - (double)m[1] * m[10]) * id;
    inv[2] = ((double)m[1] * m[6] - (double)m[2] * m[5]) * id;
    inv[3] = c01 * id;
    inv[4] = ((double)m[0] * m[10] - (double)m[2] * m[8]) * id;
    inv[5] = ((double)m[2] * m[4] - (double)m[0] * m[6]) * id;
    inv[6] = c02 * id;
    inv[7] = ((double)m[1] * m[8] - (double)m[0] * m[9]) * id;
    inv[8] = ((double)m[0] * m[5] - (double)m[1] * m[4]) * id;
    for (int i = 0; i < 3; ++i) {
        double t = -(inv[i * 3 + 0] * m[3] + inv[i * 3 + 1] * m[7] + inv[i * 3 + 2] * m[11]);
        out->m[i * 4 + 0] = (float)inv[i * 3 + 0];
        out->m[i * 4 + 1] = (float)inv[i * 3 + 1];
        out->m[i * 4 + 2] = (float)inv[i * 3 + 2];
        out->m[i * 4 + 3] = (float)t;
    }
    return xf_is_finite(*out);
}

int xf_is_finite(xform a) {
    for (int i = 0; i < 12; ++i)
        if (!isfinite(a.m[i])) return 0;
    return 1;
}

vec3 xf_point(const xform *x, vec3 p) {
    const float *m = x->m;
    return v3(m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3], m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
              m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11]);
}

vec3 xf_vector(const xform *x, vec3 v) {
    const float *m = x->m;
    return v3(m[0] * v.x + m[1] * v.y + m[2] * v.z, m[4] * v.x + m[5] * v.y + m[6] * v.z,
              m[8] * v.x + m[9] * v.y + m[10] * v.z);
}

vec3 xf_normal(const xform *inv, vec3 n) {
    const float *m = inv->m;
    return v3(m[0] * n.x + m[4] * n.y + m[8] * n.z, m[1] * n.x + m[5] * n.y + m[9] * n.z,
              m[2] * n.x + m[6] * n.y + m[10] * n.z);
}

box3 xf_box(const xform *x, box3 b) {
    /* Arvo's method: exact bounds of the transformed box, padded by a few ulps so that
       float rounding never makes it smaller than the true image */
    const float *m = x->m;
    float lo[3], hi[3];
    float bl[3] = {b.lo.x, b.lo.y, b.lo.z}, bh[3] = {b.hi.x, b.hi.y, b.hi.z};
    for (int i = 0; i < 3; ++i) {
        lo[i] = hi[i] = m[i * 4 + 3];
        for (int j = 0; j < 3; ++j) {
            float e = m[i * 4 + j] * bl[j], f = m[i * 4 + j] * bh[j];
            lo[i] += fminf(e, f);
            hi[i] += fmaxf(e, f);
        }
    }
    /* With no rotation or shear each output is fl(fl(m·x) + t), the same operations as
       xf_point and monotone in x, so the box is exact for the points xf_point maps; otherwise
       the sums of products round differently and a few ulps of padding keep it conservative */
    if (m[1] != 0 || m[2] != 0 || m[4] != 0 || m[6] != 0 || m[8] != 0 || m[9] != 0) {
        for (int i = 0; i < 3; ++i) {
            float pad = 1e-6f * (fabsf(lo[i]) + fabsf(hi[i])) + 1e-30f;
            lo[i] -= pad;
            hi[i] += pad;
        }
    }
    box3 r = {v3(lo[0], lo[1], lo[2]), v3(hi[0], hi[1], hi[2])};
    return r;
}

float xf_max_scale(const xform *x) {
    const float *m = x->m;
    float s = 0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) s += m[i * 4 + j] * m[i * 4 + j];
    return sqrtf(s);
}
