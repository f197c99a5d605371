/* xform: affine transform construction, products, inverses, box bounds, the T·R·U
   decomposition, and motion: interpolation over time and conservative swept bounds. */
#include <string.h>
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
            lo[i] += minf(e, f);
            hi[i] += maxf(e, f);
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

/* ---------------------------------------------------------------- decomposition */

/* Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method), w >= 0. */
static void quat_of(double r[3][3], float q[4]) {
    double tr = r[0][0] + r[1][1] + r[2][2], w, x, y, z;
    if (tr > 0) {
        double s = 2 * sqrt(tr + 1.0);
        w = 0.25 * s, x = (r[2][1] - r[1][2]) / s, y = (r[0][2] - r[2][0]) / s, z = (r[1][0] - r[0][1]) / s;
    } else if (r[0][0] > r[1][1] && r[0][0] > r[2][2]) {
        double s = 2 * sqrt(1.0 + r[0][0] - r[1][1] - r[2][2]);
        w = (r[2][1] - r[1][2]) / s, x = 0.25 * s, y = (r[0][1] + r[1][0]) / s, z = (r[0][2] + r[2][0]) / s;
    } else if (r[1][1] > r[2][2]) {
        double s = 2 * sqrt(1.0 + r[1][1] - r[0][0] - r[2][2]);
        w = (r[0][2] - r[2][0]) / s, x = (r[0][1] + r[1][0]) / s, y = 0.25 * s, z = (r[1][2] + r[2][1]) / s;
    } else {
        double s = 2 * sqrt(1.0 + r[2][2] - r[0][0] - r[1][1]);
        w = (r[1][0] - r[0][1]) / s, x = (r[0][2] + r[2][0]) / s, y = (r[1][2] + r[2][1]) / s, z = 0.25 * s;
    }
    double l = sqrt(w * w + x * x + y * y + z * z);
    if (w < 0) l = -l;
    q[0] = (float)(w / l), q[1] = (float)(x / l), q[2] = (float)(y / l), q[3] = (float)(z / l);
}

/* Rotation matrix of the unit quaternion q (v' = q v q*). */
static void rot_of(const float q[4], float r[3][3]) {
    float w = q[0], x = q[1], y = q[2], z = q[3];
    r[0][0] = 1 - 2 * (y * y + z * z), r[0][1] = 2 * (x * y - w * z), r[0][2] = 2 * (x * z + w * y);
    r[1][0] = 2 * (x * y + w * z), r[1][1] = 1 - 2 * (x * x + z * z), r[1][2] = 2 * (y * z - w * x);
    r[2][0] = 2 * (x * z - w * y), r[2][1] = 2 * (y * z + w * x), r[2][2] = 1 - 2 * (x * x + y * y);
}

/* v rotated by q, or by its inverse when inv (v + w·t + u × t with t = 2 u × v). */
static inline vec3 quat_rotate(const float q[4], vec3 v, int inv) {
    float s = inv ? -1.0f : 1.0f;
    vec3 u = v3(s * q[1], s * q[2], s * q[3]);
    vec3 t = v3_scale(v3_cross(u, v), 2.0f);
    return v3_add(v3_add(v, v3_scale(t, q[0])), v3_cross(u, t));
}

static double dot3d(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* a unit vector perpendicular to the unit vector a */
static void perp_of(const double a[3], double out[3]) {
    int k = fabs(a[0]) < fabs(a[1]) ? (fabs(a[0]) < fabs(a[2]) ? 0 : 2) : (fabs(a[1]) < fabs(a[2]) ? 1 : 2);
    double e[3] = {0, 0, 0};
    e[k] = 1;
    double d = dot3d(a, e), l = 0;
    for (int i = 0; i < 3; ++i) out[i] = e[i] - d * a[i], l += out[i] * out[i];
    l = sqrt(l);
    for (int i = 0; i < 3; ++i) out[i] /= l;
}

xf_trs xf_decompose(const xform *x) {
    const float *m = x->m;
    double c[3][3], e[3][3];
    for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i) c[j][i] = m[i * 4 + j];
    /* Gram-Schmidt on the columns, in double; e2 = e0 × e1 keeps R a rotation, and U22 takes
       the sign of the determinant */
    double u00 = sqrt(dot3d(c[0], c[0]));
    for (int i = 0; i < 3; ++i) e[0][i] = u00 > 0 ? c[0][i] / u00 : (i == 0);
    double u01 = dot3d(e[0], c[1]), w1[3];
    for (int i = 0; i < 3; ++i) w1[i] = c[1][i] - u01 * e[0][i];
    double again = dot3d(e[0], w1); /* a second pass against cancellation */
    for (int i = 0; i < 3; ++i) w1[i] -= again * e[0][i];
    u01 += again;
    double u11 = sqrt(dot3d(w1, w1));
    if (u11 > 0)
        for (int i = 0; i < 3; ++i) e[1][i] = w1[i] / u11;
    else
        perp_of(e[0], e[1]);
    e[2][0] = e[0][1] * e[1][2] - e[0][2] * e[1][1];
    e[2][1] = e[0][2] * e[1][0] - e[0][0] * e[1][2];
    e[2][2] = e[0][0] * e[1][1] - e[0][1] * e[1][0];
    double r[3][3];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) r[i][j] = e[j][i];
    xf_trs d;
    d.t = v3(m[3], m[7], m[11]);
    quat_of(r, d.q);
    d.u[0] = (float)u00;
    d.u[1] = (float)u01;
    d.u[2] = (float)dot3d(e[0], c[2]);
    d.u[3] = (float)u11;
    d.u[4] = (float)dot3d(e[1], c[2]);
    d.u[5] = (float)dot3d(e[2], c[2]);
    return d;
}

xform xf_compose(const xf_trs *d) {
    float r[3][3];
    rot_of(d->q, r);
    const float *u = d->u;
    xform x;
    for (int i = 0; i < 3; ++i) {
        x.m[i * 4 + 0] = r[i][0] * u[0];
        x.m[i * 4 + 1] = r[i][0] * u[1] + r[i][1] * u[3];
        x.m[i * 4 + 2] = r[i][0] * u[2] + r[i][1] * u[4] + r[i][2] * u[5];
    }
    x.m[3] = d->t.x, x.m[7] = d->t.y, x.m[11] = d->t.z;
    return x;
}

/* Above this cosine of the quaternions' half-angle (rotations less than 3.6° apart) slerp
   is done as a normalised lerp (Embree's threshold, so that shapes move the same in Embree
   as here); the two differ by at most 1e-6 radians there. */
#define SLERP_NLERP_COS 0.9995f

static void nlerp4(const float a[4], const float b[4], float u, float out[4]) {
    float l = 0;
    for (int k = 0; k < 4; ++k) out[k] = (1 - u) * a[k] + u * b[k], l += out[k] * out[k];
    l = 1.0f / sqrtf(l);
    for (int k = 0; k < 4; ++k) out[k] *= l;
}

static void lerp_tu(const xf_trs *a, const xf_trs *b, float u, xf_trs *out) {
    out->t = v3_add(v3_scale(a->t, 1 - u), v3_scale(b->t, u));
    for (int k = 0; k < 6; ++k) out->u[k] = (1 - u) * a->u[k] + u * b->u[k];
}

xf_trs xf_trs_lerp(const xf_trs *a, const xf_trs *b, float u) {
    xf_trs d;
    lerp_tu(a, b, u, &d);
    float c = 0, q1[4];
    for (int k = 0; k < 4; ++k) c += a->q[k] * b->q[k];
    float s = c < 0 ? -1.0f : 1.0f; /* the shorter arc */
    for (int k = 0; k < 4; ++k) q1[k] = s * b->q[k];
    c *= s;
    if (c > SLERP_NLERP_COS) {
        nlerp4(a->q, q1, u, d.q);
    } else {
        float th = acosf(c > 1 ? 1 : c), si = sinf(th);
        float w0 = sinf((1 - u) * th) / si, w1 = sinf(u * th) / si;
        for (int k = 0; k < 4; ++k) d.q[k] = w0 * a->q[k] + w1 * q1[k];
    }
    return d;
}

/* ---------------------------------------------------------------- motion */

void motion_prepare(motion *m) {
    if (m->n < 1) return;
    int same = 1;
    for (int i = 1; i < m->n; ++i) same &= memcmp(&m->s[i].x, &m->s[0].x, sizeof m->s[0].x) == 0;
    if (same) m->n = 1;
    for (int i = 0; i < m->n; ++i) {
        xf_sample *s = &m->s[i];
        s->d = xf_decompose(&s->x);
        s->theta = 0;
        memset(s->qperp, 0, sizeof s->qperp);
        if (i > 0) {
            const float *p = m->s[i - 1].d.q;
            float c = p[0] * s->d.q[0] + p[1] * s->d.q[1] + p[2] * s->d.q[2] + p[3] * s->d.q[3];
            if (c < 0)
                for (int k = 0; k < 4; ++k) s->d.q[k] = -s->d.q[k];
        }
    }
    for (int i = 0; i + 1 < m->n; ++i) {
        xf_sample *s = &m->s[i];
        const float *a = s->d.q, *b = m->s[i + 1].d.q;
        float c = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
        if (c > SLERP_NLERP_COS) continue; /* theta 0: nlerp */
        s->theta = acosf(c > 1 ? 1 : c);
        float l = 0;
        for (int k = 0; k < 4; ++k) s->qperp[k] = b[k] - c * a[k], l += s->qperp[k] * s->qperp[k];
        l = 1.0f / sqrtf(l);
        for (int k = 0; k < 4; ++k) s->qperp[k] *= l;
    }
    for (int i = 0; i < m->n; ++i) m->s[i].ready = 1;
}

void motion_range(const motion *m, float *t0, float *t1) {
    if (m->n < 2) {
        *t0 = *t1 = 0;
        return;
    }
    *t0 = m->s[0].time;
    *t1 = m->s[m->n - 1].time;
}

/* The segment [s[i], s[i + 1]] holding time (with u in it), or -1 when time is at or
   beyond an end (or the motion static), with the sample that holds there in *k. */
static int segment_of(const motion *m, float time, float *u, int *k) {
    if (m->n < 2 || !(time > m->s[0].time)) {
        *k = 0;
        return -1;
    }
    if (!(time < m->s[m->n - 1].time)) {
        *k = m->n - 1;
        return -1;
    }
    int i = 0;
    while (i + 2 < m->n && !(time < m->s[i + 1].time)) ++i;
    *u = (time - m->s[i].time) / (m->s[i + 1].time - m->s[i].time);
    *k = i;
    return i;
}

/* Sample k's decomposition: the prepared one, or decomposed into *tmp. */
static const xf_trs *sample_trs(const motion *m, int k, xf_trs *tmp) {
    if (m->s[k].ready) return &m->s[k].d;
    *tmp = xf_decompose(&m->s[k].x);
    return tmp;
}

static void trs_at(const motion *m, float time, xf_trs *d) {
    if (m->n < 1) {
        xform id = xf_identity();
        *d = xf_decompose(&id);
        return;
    }
    float u = 0;
    int k, i = segment_of(m, time, &u, &k);
    xf_trs ta, tb;
    if (i < 0) {
        *d = *sample_trs(m, k, &ta);
        return;
    }
    const xf_sample *s = &m->s[i];
    if (!s->ready || !m->s[i + 1].ready) {
        *d = xf_trs_lerp(sample_trs(m, i, &ta), sample_trs(m, i + 1, &tb), u);
        return;
    }
    lerp_tu(&s->d, &m->s[i + 1].d, u, d);
    if (s->theta == 0) {
        nlerp4(s->d.q, m->s[i + 1].d.q, u, d->q);
    } else {
        float ph = u * s->theta, c = cosf(ph), sn = sinf(ph);
        for (int q = 0; q < 4; ++q) d->q[q] = c * s->d.q[q] + sn * s->qperp[q];
    }
}

xf_trs motion_trs_at(const motion *m, float time) {
    xf_trs d;
    trs_at(m, time, &d);
    return d;
}

xform motion_at(const motion *m, float time) {
    if (m->n < 1) return xf_identity();
    float u = 0;
    int k, i = segment_of(m, time, &u, &k);
    if (i < 0) return m->s[k].x;
    if (u == 0) return m->s[i].x;
    xf_trs d;
    trs_at(m, time, &d);
    return xf_compose(&d);
}

vec3 motion_to_local(const motion *m, float time, vec3 p) {
    if (m->n < 1) return p;
    xf_trs d;
    trs_at(m, time, &d);
    vec3 y = quat_rotate(d.q, v3_sub(p, d.t), 1);
    const float *u = d.u;
    float z2 = y.z / u[5];
    float z1 = (y.y - u[4] * z2) / u[3];
    float z0 = (y.x - u[1] * z1 - u[2] * z2) / u[0];
    return v3(z0, z1, z2);
}

xform motion_frame_at(const motion *m, float time) {
    if (m->n < 1) return xf_identity();
    xf_trs d;
    trs_at(m, time, &d);
    float r[3][3];
    rot_of(d.q, r);
    xform x;
    for (int i = 0; i < 3; ++i) {
        x.m[i * 4 + 0] = r[0][i];
        x.m[i * 4 + 1] = r[1][i];
        x.m[i * 4 + 2] = r[2][i];
        x.m[i * 4 + 3] = -(r[0][i] * d.t.x + r[1][i] * d.t.y + r[2][i] * d.t.z);
    }
    return x;
}

/* ---------------------------------------------------------------- swept bounds */

/* How fast a motion moves on a piece [a, b] that no sample time cuts: translation velocity
   v, world angular velocity w (the slerp turns about a fixed axis at a constant rate), the
   rate of U (Frobenius), the largest |U|, and the translation at both ends. */
typedef struct rate { vec3 v, w; float udot, umax; vec3 ta, tb; } rate;

static float frob6(const float u[6]) {
    float s = 0;
    for (int k = 0; k < 6; ++k) s += u[k] * u[k];
    return sqrtf(s);
}

static void rate_of(const motion *m, float a, float b, rate *r) {
    memset(r, 0, sizeof *r);
    if (!m) return;
    if (m->n < 1) {
        r->umax = sqrtf(3.0f);
        return;
    }
    float u;
    int k, i = segment_of(m, 0.5f * (a + b), &u, &k);
    xf_trs t0, t1;
    if (i < 0) {
        const xf_trs *d = sample_trs(m, k, &t0);
        r->umax = frob6(d->u);
        r->ta = r->tb = d->t;
        return;
    }
    const xf_trs *d0 = sample_trs(m, i, &t0), *d1 = sample_trs(m, i + 1, &t1);
    float dt = m->s[i + 1].time - m->s[i].time;
    r->v = v3_scale(v3_sub(d1->t, d0->t), 1.0f / dt);
    /* rot = q1 q0*: its axis is the world axis the slerp turns about, its angle the turn */
    const float *p = d0->q, *q = d1->q;
    float rw = q[0] * p[0] + q[1] * p[1] + q[2] * p[2] + q[3] * p[3];
    vec3 rv = v3(-q[0] * p[1] + q[1] * p[0] - q[2] * p[3] + q[3] * p[2],
                 -q[0] * p[2] + q[1] * p[3] + q[2] * p[0] - q[3] * p[1],
                 -q[0] * p[3] - q[1] * p[2] + q[2] * p[1] + q[3] * p[0]);
    if (rw < 0) rw = -rw, rv = v3_scale(rv, -1);
    float sl = v3_len(rv);
    if (sl > 0) r->w = v3_scale(rv, 2.0f * atan2f(sl, rw) / sl / dt);
    float du[6];
    for (int c = 0; c < 6; ++c) du[c] = d1->u[c] - d0->u[c];
    r->udot = frob6(du) / dt;
    r->umax = fmaxf(frob6(d0->u), frob6(d1->u));
    float ua = (a - m->s[i].time) / dt, ub = (b - m->s[i].time) / dt;
    r->ta = v3_add(d0->t, v3_scale(v3_sub(d1->t, d0->t), ua));
    r->tb = v3_add(d0->t, v3_scale(v3_sub(d1->t, d0->t), ub));
}

/* Speed bound |d/dτ F(τ)⁻¹·M(τ)·x| <= A + B·|x| on a piece, with F rigid:
   A = |w_f|·max|T_m − T_f| + |v_m − v_f|, B = |w_m − w_f|·max|U| + |U'|. The angular terms
   carry 1% for the normalised lerp, whose speed is not quite constant. */
static void speed_of(const rate *rm, const rate *rf, float *A, float *B, float *tmag) {
    float wf = v3_len(rf->w), wm = v3_len(rm->w);
    float dmax = fmaxf(v3_len(v3_sub(rm->ta, rf->ta)), v3_len(v3_sub(rm->tb, rf->tb)));
    *A = 1.01f * wf * dmax + v3_len(v3_sub(rm->v, rf->v));
    *B = (v3_len(v3_sub(rm->w, rf->w)) + 0.01f * (wm + wf)) * rm->umax + rm->udot;
    *tmag = fmaxf(fmaxf(v3_len(rm->ta), v3_len(rm->tb)), fmaxf(v3_len(rf->ta), v3_len(rf->tb)));
}

/* t0, the sample times of m and f strictly inside (t0, t1), and t1, increasing. */
static int breakpoints(const motion *m, const motion *f, float t0, float t1, float *bp) {
    int n = 0;
    bp[n++] = t0;
    for (int pass = 0; pass < 2; ++pass) {
        const motion *x = pass ? f : m;
        if (!x || x->n < 2) continue;
        for (int i = 0; i < x->n; ++i) {
            float t = x->s[i].time;
            if (!(t > t0 && t < t1)) continue;
            int j = n;
            while (j > 1 && bp[j - 1] > t) --j;
            if (bp[j - 1] == t) continue;
            memmove(bp + j + 1, bp + j, (size_t)(n - j) * sizeof *bp);
            bp[j] = t;
            ++n;
        }
    }
    bp[n++] = t1;
    return n;
}

static float maxabs3(box3 b) {
    return maxf(maxf(maxf(fabsf(b.lo.x), fabsf(b.hi.x)), maxf(fabsf(b.lo.y), fabsf(b.hi.y))),
                maxf(fabsf(b.lo.z), fabsf(b.hi.z)));
}

/* the largest |x| over the box (at a corner) */
static float far_norm(box3 b) {
    vec3 f = v3(maxf(fabsf(b.lo.x), fabsf(b.hi.x)), maxf(fabsf(b.lo.y), fabsf(b.hi.y)),
                maxf(fabsf(b.lo.z), fabsf(b.hi.z)));
    return v3_len(f);
}

static box3 dilate(box3 b, float d) {
    box3 r = {v3_sub(b.lo, v3s(d)), v3_add(b.hi, v3s(d))};
    return r;
}

/* F(τ)⁻¹·M(τ) */
static xform placed_at(const motion *m, const motion *f, float t) {
    xform x = motion_at(m, t);
    if (!f) return x;
    return xf_mul(motion_frame_at(f, t), x);
}

enum { SWEEP_MAX_STEPS = 64 }; /* sub-intervals of one piece, at most */

/* Sub-intervals for a piece so that each dilation is at most 1/16 of the box's diagonal. */
static int steps_for(float travel, box3 at_mid) {
    if (!(travel > 0)) return 1;
    float tol = box_diag(at_mid) / 16 + 1e-6f * maxabs3(at_mid) + 1e-30f;
    float k = ceilf(travel / tol);
    return k < 1 ? 1 : (k > SWEEP_MAX_STEPS ? SWEEP_MAX_STEPS : (int)k);
}

box3 motion_sweep(const motion *m, const motion *frame, box3 b, float t0, float t1) {
    float bp[2 * HZ_MAX_MOTION + 2];
    if (t1 < t0) { float x = t0; t0 = t1; t1 = x; }
    int nb = breakpoints(m, frame, t0, t1, bp);
    float r = far_norm(b);
    box3 out = box_empty();
    for (int p = 0; p + 1 < nb; ++p) {
        float a = bp[p], c = bp[p + 1];
        rate rm, rf;
        rate_of(m, a, c, &rm);
        rate_of(frame, a, c, &rf);
        float A, B, tmag;
        speed_of(&rm, &rf, &A, &B, &tmag);
        float speed = A + B * r;
        xform g = placed_at(m, frame, 0.5f * (a + c));
        int k = steps_for(speed * (c - a), xf_box(&g, b));
        for (int j = 0; j < k; ++j) {
            float ta = a + (c - a) * (float)j / (float)k, tb = j + 1 == k ? c : a + (c - a) * (float)(j + 1) / (float)k;
            xform x = placed_at(m, frame, 0.5f * (ta + tb));
            box3 bx = xf_box(&x, b);
            /* float rounding of the point maps that trackers and walks evaluate */
            float pad = 2e-5f * (maxabs3(bx) + tmag) + 1e-30f;
            out = box_union(out, dilate(bx, speed * 0.5f * (tb - ta) * 1.0001f + pad));
        }
    }
    return out;
}

/* A lower bound of the smallest singular value of U: 1 / |U⁻¹|_F. */
static float sigma_min_lb(const float u[6]) {
    if (!(u[0] != 0 && u[3] != 0 && u[5] != 0)) return 0;
    double a = u[0], b = u[1], c = u[2], d = u[3], e = u[4], f = u[5];
    double i00 = 1 / a, i11 = 1 / d, i22 = 1 / f, i01 = -b / (a * d), i12 = -e / (d * f);
    double i02 = (b * e - c * d) / (a * d * f);
    double n = sqrt(i00 * i00 + i11 * i11 + i22 * i22 + i01 * i01 + i12 * i12 + i02 * i02);
    return (float)(1 / n) * (1 - 1e-5f);
}

int motion_inverse_bound(const motion *m, const motion *frame, float t0, float t1, xf_inv_bound *out) {
    float bp[2 * HZ_MAX_MOTION + 2];
    if (t1 < t0) { float x = t0; t0 = t1; t1 = x; }
    int nb = breakpoints(m, frame, t0, t1, bp);
    float A = 0, B = 0, tmag = 0, udot = 0;
    for (int p = 0; p + 1 < nb; ++p) {
        rate rm, rf;
        rate_of(m, bp[p], bp[p + 1], &rm);
        rate_of(frame, bp[p], bp[p + 1], &rf);
        float a, b, tm;
        speed_of(&rm, &rf, &a, &b, &tm);
        A = maxf(A, a), B = maxf(B, b), tmag = maxf(tmag, tm), udot = maxf(udot, rm.udot);
    }
    float tm = 0.5f * (t0 + t1);
    out->half = 0.5f * (t1 - t0) * 1.0001f;
    out->A = A, out->B = B, out->tmag = tmag;
    out->ok = 0;
    xform g = placed_at(m, frame, tm);
    if (!xf_inverse(g, &out->h)) return 0;
    xf_trs d;
    trs_at(m, tm, &d);
    float sig = sigma_min_lb(d.u) - udot * out->half;
    if (!(sig > 0)) return 0;
    out->K = 1.0f / sig;
    out->ok = 1;
    return 1;
}

box3 xf_inv_bound_box(const xf_inv_bound *ib, box3 b) {
    box3 lb = xf_box(&ib->h, b);
    float disp = ib->K * (ib->A + ib->B * far_norm(lb)) * ib->half;
    /* float rounding of the point maps, amplified by |U⁻¹| */
    float pad = 2e-5f * (maxabs3(lb) + ib->K * (maxabs3(b) + ib->tmag)) + 1e-30f;
    return dilate(lb, disp + pad);
}

/* One sub-interval [ta, tb]: the preimage of b at its middle, dilated by how far it can
   move over the sub-interval (*disp, for sizing). Returns 0 when no bound holds. */
static int inverse_step(const motion *m, const motion *frame, box3 b, float ta, float tb, box3 *out, float *disp) {
    xf_inv_bound ib;
    if (!motion_inverse_bound(m, frame, ta, tb, &ib)) return 0;
    *out = xf_inv_bound_box(&ib, b);
    *disp = 0.5f * box_diag(*out) - 0.5f * box_diag(xf_box(&ib.h, b));
    return 1;
}

int motion_sweep_inverse(const motion *m, const motion *frame, box3 b, float t0, float t1, box3 *out) {
    float bp[2 * HZ_MAX_MOTION + 2];
    if (t1 < t0) { float x = t0; t0 = t1; t1 = x; }
    int nb = breakpoints(m, frame, t0, t1, bp);
    box3 acc = box_empty();
    for (int p = 0; p + 1 < nb; ++p) {
        float a = bp[p], c = bp[p + 1], disp;
        box3 lb;
        /* the whole piece as one step sizes the sub-intervals */
        int k = inverse_step(m, frame, b, a, c, &lb, &disp) ? steps_for(2 * disp, lb) : SWEEP_MAX_STEPS;
        if (k == 1) {
            acc = box_union(acc, lb);
            continue;
        }
        for (int j = 0; j < k; ++j) {
            float ta = a + (c - a) * (float)j / (float)k, tb = j + 1 == k ? c : a + (c - a) * (float)(j + 1) / (float)k;
            if (!inverse_step(m, frame, b, ta, tb, &lb, &disp)) return 0;
            acc = box_union(acc, lb);
        }
    }
    *out = acc;
    return 1;
}
