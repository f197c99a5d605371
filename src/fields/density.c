/* density: the constant, sphere, dense-grid and procedural-noise fields, and the grid-file
   fields (nanovdb, openvdb: nanovdb.c samples both), with conservative range queries (dense
   grids through a min/max pyramid, noise through a Lipschitz bound). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "mem.h"
#include "density.h"
#include "nanovdb.h"
#include "error.h"
#include "trilinear.h"

/* ---------------------------------------------------------------- noise */

static float lattice(int ix, int iy, int iz, uint32_t seed) {
    uint32_t h = (uint32_t)ix * 0x8da6b343u ^ (uint32_t)iy * 0xd8163841u ^ (uint32_t)iz * 0xcb1ab31fu ^
                 seed * 0x9e3779b9u;
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return (float)(h >> 8) * (2.0f / 16777215.0f) - 1.0f; /* [-1, 1] */
}

/* quintic fade; its derivative peaks at 15/8, which the Lipschitz bound below uses */
static inline float fade(float t) { return t * t * t * (t * (t * 6 - 15) + 10); }
#define FADE_SLOPE 1.875f

/* Lattice coordinates are clamped to +-2^30 before they become ints (a float beyond int's
   range, or NaN, converted to int is undefined): far out the noise is constant along the
   clamped axis, and octave_range clamps its box the same way, so its bound still holds. */
#define LATTICE_MAX 1073741824.0f
static inline float lattice_clamp(float x) { return x < LATTICE_MAX ? (x > -LATTICE_MAX ? x : -LATTICE_MAX) : LATTICE_MAX; }

static float value_noise(vec3 p, uint32_t seed) {
    p = v3(lattice_clamp(p.x), lattice_clamp(p.y), lattice_clamp(p.z));
    float fx = floorf(p.x), fy = floorf(p.y), fz = floorf(p.z);
    int ix = (int)fx, iy = (int)fy, iz = (int)fz;
    float u = fade(p.x - fx), v = fade(p.y - fy), w = fade(p.z - fz);
    float c[8];
    for (int n = 0; n < 8; ++n) c[n] = lattice(ix + (n & 1), iy + (n >> 1 & 1), iz + (n >> 2), seed);
    return trilinear(c, u, v, w);
}

float dens_fbm(const dens_field *f, vec3 p) {
    float sum = 0, amp = 1, norm = 0, freq = f->frequency;
    for (int o = 0; o < f->octaves; ++o) {
        /* each octave gets its own offset so the lattices do not line up at the origin */
        vec3 q = v3(p.x * freq + 17.3f * (float)o, p.y * freq - 9.1f * (float)o, p.z * freq + 4.7f * (float)o);
        sum += amp * value_noise(q, f->seed + (uint32_t)o * 1013u);
        norm += amp;
        amp *= 0.5f;
        freq *= 2.0f;
    }
    return sum / norm;
}

/* Shape term: 1 at the centre of the bounds, 0 on the inscribed ellipsoid. */
static inline float noise_shape(const dens_field *f, vec3 p) {
    vec3 c = box_center(f->bounds), h = v3_scale(box_size(f->bounds), 0.5f);
    vec3 q = v3((p.x - c.x) / h.x, (p.y - c.y) / h.y, (p.z - c.z) / h.z);
    return 1.0f - v3_dot(q, q);
}

/* Range of one octave's value noise over the lattice-space box [a, b]: the interpolation
   weights are convex, so inside a lattice cell the noise lies between its corner values;
   boxes spanning many cells fall back to the value at the centre plus the slope bound. */
static void octave_range(vec3 a, vec3 b, uint32_t seed, float *lo, float *hi) {
    a = v3(lattice_clamp(a.x), lattice_clamp(a.y), lattice_clamp(a.z));
    b = v3(lattice_clamp(b.x), lattice_clamp(b.y), lattice_clamp(b.z));
    int x0 = (int)floorf(a.x), y0 = (int)floorf(a.y), z0 = (int)floorf(a.z);
    int x1 = (int)floorf(b.x) + 1, y1 = (int)floorf(b.y) + 1, z1 = (int)floorf(b.z) + 1;
    double cells = ((double)x1 - x0) * ((double)y1 - y0) * ((double)z1 - z0);
    if (cells <= 64) {
        float mn = 1, mx = -1;
        for (int k = z0; k <= z1; ++k)
            for (int j = y0; j <= y1; ++j)
                for (int i = x0; i <= x1; ++i) {
                    float v = lattice(i, j, k, seed);
                    mn = v < mn ? v : mn;
                    mx = v > mx ? v : mx;
                }
        *lo = mn;
        *hi = mx;
        return;
    }
    *lo = -1;
    *hi = 1;
}

/* Conservative range of dens_fbm over a local box: per octave the tighter of the lattice
   corner bound and the Lipschitz bound about the box centre. */
static void fbm_range(const dens_field *f, box3 b, float *lo, float *hi) {
    float amp = 1, norm = 0, freq = f->frequency, slo = 0, shi = 0;
    float half = 0.5f * box_diag(b);
    for (int o = 0; o < f->octaves; ++o) {
        vec3 off = v3(17.3f * (float)o, -9.1f * (float)o, 4.7f * (float)o);
        vec3 qa = v3_add(v3_scale(b.lo, freq), off), qb = v3_add(v3_scale(b.hi, freq), off);
        uint32_t seed = f->seed + (uint32_t)o * 1013u;
        float olo, ohi;
        octave_range(qa, qb, seed, &olo, &ohi);
        float r = 2.0f * FADE_SLOPE * 1.7320508f * freq * half * 1.001f;
        if (r < ohi - olo) {
            float c = value_noise(v3_scale(v3_add(qa, qb), 0.5f), seed);
            olo = fmaxf(olo, c - r);
            ohi = fminf(ohi, c + r);
        }
        slo += amp * olo;
        shi += amp * ohi;
        norm += amp;
        amp *= 0.5f;
        freq *= 2.0f;
    }
    *lo = slo / norm;
    *hi = shi / norm;
}

static inline float noise_density(const dens_field *f, float shape, float fbm) {
    float v = f->sharpness * (shape + 0.5f * fbm - (1.0f - f->coverage));
    return v <= 0 ? 0 : (v >= 1 ? 1 : v);
}

/* ---------------------------------------------------------------- dense grids */

static inline float cell(const dens_field *f, int i, int j, int k) {
    if (i < 0 || j < 0 || k < 0 || i >= f->res[0] || j >= f->res[1] || k >= f->res[2]) return 0.0f;
    return f->values[((size_t)k * f->res[1] + j) * f->res[0] + i];
}

static float dense_eval(const dens_field *f, vec3 p) {
    vec3 sz = box_size(f->bounds);
    float u = (p.x - f->bounds.lo.x) / sz.x * (float)f->res[0] - 0.5f;
    float v = (p.y - f->bounds.lo.y) / sz.y * (float)f->res[1] - 0.5f;
    float w = (p.z - f->bounds.lo.z) / sz.z * (float)f->res[2] - 0.5f;
    float fu = floorf(u), fv = floorf(v), fw = floorf(w);
    int i = (int)fu, j = (int)fv, k = (int)fw;
    float c[8];
    for (int n = 0; n < 8; ++n) c[n] = cell(f, i + (n & 1), j + (n >> 1 & 1), k + (n >> 2));
    float r = trilinear(c, u - fu, v - fv, w - fw);
    return r > 0 ? r : 0; /* values are non-negative; guard against rounding below 0 */
}

static hz_status build_pyramid(dens_field *f, hz_error *err) {
    dens_pyramid *p = &f->pyr;
    memset(p, 0, sizeof *p);
    /* level 0 reads the values themselves */
    for (int a = 0; a < 3; ++a) p->res[0][a] = f->res[a];
    p->levels = 1;
    while (p->levels < 24 && (p->res[p->levels - 1][0] > 1 || p->res[p->levels - 1][1] > 1 ||
                              p->res[p->levels - 1][2] > 1)) {
        int l = p->levels;
        for (int a = 0; a < 3; ++a) p->res[l][a] = (p->res[l - 1][a] + 1) / 2;
        size_t n = (size_t)p->res[l][0] * p->res[l][1] * p->res[l][2];
        p->mn[l] = mem_alloc(n * sizeof(float));
        p->mx[l] = mem_alloc(n * sizeof(float));
        if (!p->mn[l] || !p->mx[l]) {
            hz_errorf(err, HZ_ERR_NOMEM, "out of memory building the min/max pyramid of a %dx%dx%d grid",
                      f->res[0], f->res[1], f->res[2]);
            mem_free(p->mn[l]);
            mem_free(p->mx[l]);
            p->mn[l] = p->mx[l] = NULL;
            return HZ_ERR_NOMEM;
        }
        const int *pr = p->res[l - 1];
        for (int k = 0; k < p->res[l][2]; ++k)
            for (int j = 0; j < p->res[l][1]; ++j)
                for (int i = 0; i < p->res[l][0]; ++i) {
                    float mn = FLT_MAX, mx = -FLT_MAX;
                    for (int dk = 0; dk < 2; ++dk)
                        for (int dj = 0; dj < 2; ++dj)
                            for (int di = 0; di < 2; ++di) {
                                int ci = 2 * i + di, cj = 2 * j + dj, ck = 2 * k + dk;
                                if (ci >= pr[0] || cj >= pr[1] || ck >= pr[2]) continue;
                                size_t idx = ((size_t)ck * pr[1] + cj) * pr[0] + ci;
                                float lo = l == 1 ? f->values[idx] : p->mn[l - 1][idx];
                                float hi = l == 1 ? f->values[idx] : p->mx[l - 1][idx];
                                mn = fminf(mn, lo);
                                mx = fmaxf(mx, hi);
                            }
                    size_t o = ((size_t)k * p->res[l][1] + j) * p->res[l][0] + i;
                    p->mn[l][o] = mn;
                    p->mx[l][o] = mx;
                }
        ++p->levels;
    }
    return HZ_OK;
}

/* min/max of cells [i0, i1] (inclusive, clamped to the grid) through the pyramid */
static void cells_range(const dens_field *f, const int i0[3], const int i1[3], float *lo, float *hi) {
    const dens_pyramid *p = &f->pyr;
    int l = 0;
    while (l + 1 < p->levels && ((i1[0] >> l) - (i0[0] >> l) > 1 || (i1[1] >> l) - (i0[1] >> l) > 1 ||
                                 (i1[2] >> l) - (i0[2] >> l) > 1))
        ++l;
    float mn = FLT_MAX, mx = -FLT_MAX;
    const int *r = p->res[l];
    for (int k = i0[2] >> l; k <= (i1[2] >> l); ++k)
        for (int j = i0[1] >> l; j <= (i1[1] >> l); ++j)
            for (int i = i0[0] >> l; i <= (i1[0] >> l); ++i) {
                size_t idx = ((size_t)k * r[1] + j) * r[0] + i;
                float a = l == 0 ? f->values[idx] : p->mn[l][idx];
                float b = l == 0 ? f->values[idx] : p->mx[l][idx];
                mn = fminf(mn, a);
                mx = fmaxf(mx, b);
            }
    *lo = mn;
    *hi = mx;
}

static void dense_range(const dens_field *f, box3 b, float *lo, float *hi) {
    vec3 sz = box_size(f->bounds);
    int i0[3], i1[3], outside = 0;
    float blo[3] = {b.lo.x, b.lo.y, b.lo.z}, bhi[3] = {b.hi.x, b.hi.y, b.hi.z};
    float glo[3] = {f->bounds.lo.x, f->bounds.lo.y, f->bounds.lo.z}, gs[3] = {sz.x, sz.y, sz.z};
    for (int a = 0; a < 3; ++a) {
        /* cells whose centres lie within one cell of the box take part in its interpolation */
        double u0 = ((double)blo[a] - glo[a]) / gs[a] * f->res[a] - 0.5;
        double u1 = ((double)bhi[a] - glo[a]) / gs[a] * f->res[a] - 0.5;
        long a0 = (long)floor(u0), a1 = (long)floor(u1) + 1;
        if (a0 < 0) { a0 = 0; outside = 1; }
        if (a1 > f->res[a] - 1) { a1 = f->res[a] - 1; outside = 1; }
        if (a0 > a1) { *lo = *hi = 0; return; }
        i0[a] = (int)a0;
        i1[a] = (int)a1;
    }
    cells_range(f, i0, i1, lo, hi);
    if (outside) *lo = 0; /* cells beyond the grid read 0 */
}

/* ---------------------------------------------------------------- velocity */

/* Relative pad on velocity bounds: the trilinear weights' rounding can carry a sampled
   vector a few ulps past the largest corner, and the displacement's product rounds too. */
#define VEL_PAD 1e-5f

vec3 dens_advect(const dens_field *f, vec3 q, float time) {
    float k = f->vel_scale * (time - f->vel_time);
    if (!f->vel || k == 0) return q;
    return v3_madd(q, nvdb_grid_sample_vec3(f->vel, q), -k);
}

static box3 grow(box3 b, vec3 d) { return (box3){v3_sub(b.lo, d), v3_add(b.hi, d)}; }

/* The displacement vel_scale·v(q)·(t − vel_time) of the points q of local box b, per axis,
   over the window: |v(q)| is bounded by both the grid's per-axis maximum and the largest |v|
   near b (the velocity grid's range of |v| over b bounds every corner a sample in b
   interpolates). vel_reach: b grown by it, where the density that the advected field shows
   over b during the window can come from. */
vec3 dens_vel_reach(const dens_field *f, box3 b) {
    if (!f->vel || !(f->vel_dt > 0)) return v3s(0);
    float vlo, vhi;
    nvdb_grid_range(f->vel, b, &vlo, &vhi);
    float local = vhi * fabsf(f->vel_scale) * (1 + VEL_PAD);
    return v3_scale(v3_min(f->vel_max, v3s(local)), f->vel_dt);
}

static box3 vel_reach(const dens_field *f, box3 b) {
    if (!(f->vel_dt > 0)) return b;
    return grow(b, dens_vel_reach(f, b));
}

void dens_set_window(dens_field *f, float t0, float t1) {
    f->vel_window[0] = t0;
    f->vel_window[1] = t1;
    if (!f->vel) return;
    f->vel_dt = fmaxf(fabsf(t0 - f->vel_time), fabsf(t1 - f->vel_time)) * (1 + VEL_PAD);
    f->bounds = grow(f->vel_support, v3_scale(f->vel_max, f->vel_dt));
}

hz_status dens_open_grid(const dens_field *f, const char *name, int kind, nvdb_grid **out, hz_error *err) {
    int fmt = f->type == DENS_OPENVDB ? NVDB_FMT_OPENVDB : NVDB_FMT_NANOVDB;
    return nvdb_grid_open_ex(f->file ? f->file : "", name, kind, fmt, f->level_set_fog ? NVDB_LEVEL_SET_TO_FOG : 0, out,
                             NULL, err);
}

/* Opens the velocity grid of a grid field (its density grid already open). */
static hz_status open_velocity(dens_field *f, hz_error *err) {
    nvdb_grid *g;
    hz_status st = dens_open_grid(f, f->vel_grid, NVDB_VEC3, &g, err);
    if (st != HZ_OK) {
        char msg[sizeof err->message];
        snprintf(msg, sizeof msg, "%s", err->message);
        hz_errorf(err, st, "density.velocity.grid: %s", msg);
        return st;
    }
    nvdb_grid_close(f->vel);
    f->vel = g;
    vec3 m = v3_scale(nvdb_grid_vec_absmax(g), fabsf(f->vel_scale) * (1 + VEL_PAD));
    f->vel_max = m;
    f->vel_support = f->bounds;
    dens_set_window(f, f->vel_window[0], f->vel_window[1]);
    box3 grown = f->bounds;
    if (!isfinite(v3_maxc(m)) || !isfinite(grown.lo.x + grown.lo.y + grown.lo.z + grown.hi.x + grown.hi.y + grown.hi.z)) {
        hz_errorf(err, HZ_ERR_INVALID,
                  "density.velocity: %s: velocity x scale x time is not finite (largest |v| %g, scale %g, time span %g)",
                  f->file ? f->file : "", (double)v3_maxc(nvdb_grid_vec_absmax(g)), (double)f->vel_scale, (double)f->vel_dt);
        return HZ_ERR_INVALID;
    }
    return HZ_OK;
}

/* ---------------------------------------------------------------- callbacks */

/* The caller's density: a NaN, infinite or negative value reads as 0, so that a bad value
   cannot break the trackers (the caller's duties: docs/api.md). Kept out of line: inlined,
   they cost the other types' dispatch (callgrind, the demo's octree build). */
#if defined(__GNUC__)
#define COLD __attribute__((noinline, cold))
#else
#define COLD
#endif
static COLD float callback_eval(const dens_field *f, vec3 p) {
    float q[3] = {p.x, p.y, p.z};
    float v = f->cb_value(f->cb_user, q);
    return v > 0 && v <= FLT_MAX ? v : 0.0f;
}

static COLD void callback_range(const dens_field *f, box3 b, float *lo, float *hi) {
    float a[3] = {b.lo.x, b.lo.y, b.lo.z}, c[3] = {b.hi.x, b.hi.y, b.hi.z};
    float mn = 0, mx = 0;
    f->cb_range(f->cb_user, a, c, &mn, &mx);
    *hi = mx > 0 && mx <= FLT_MAX ? mx : 0.0f;
    *lo = mn > 0 && mn <= *hi ? mn : 0.0f;
}

/* ---------------------------------------------------------------- dispatch */

float dens_eval(const dens_field *f, vec3 p) {
    switch (f->type) {
    case DENS_CONSTANT: return box_inside(f->bounds, p) ? f->value : 0.0f;
    case DENS_SPHERE: {
        float r = v3_len(p);
        if (f->falloff <= 0) return r <= f->radius ? f->value : 0.0f;
        float s = (f->radius - r) / f->falloff;
        return f->value * (s <= 0 ? 0 : (s >= 1 ? 1 : s));
    }
    case DENS_DENSE: return box_inside(f->bounds, p) ? dense_eval(f, p) : 0.0f;
    case DENS_NANOVDB:
    case DENS_OPENVDB: return nvdb_grid_sample(f->vdb, p);
    case DENS_NOISE:
        if (!box_inside(f->bounds, p)) return 0.0f;
        return noise_density(f, noise_shape(f, p), dens_fbm(f, p));
    case DENS_CALLBACK: return box_inside(f->bounds, p) ? callback_eval(f, p) : 0.0f;
    default: return 0.0f;
    }
}

static float sphere_at(const dens_field *f, float r) {
    if (f->falloff <= 0) return r <= f->radius ? f->value : 0.0f;
    float s = (f->radius - r) / f->falloff;
    return f->value * (s <= 0 ? 0 : (s >= 1 ? 1 : s));
}

/* The built-in types' ranges (dens_range less the callback type, which stays out of this
   function: a case of its own here costs the others about 25 instructions a call in the
   octree build, callgrind on the demo). */
static void builtin_range(const dens_field *f, box3 b, float *lo, float *hi) {
    box3 in = box_intersect(b, f->bounds);
    if (box_is_empty(in)) { *lo = *hi = 0; return; }
    int covered = box_contains(f->bounds, b);
    switch (f->type) {
    case DENS_CONSTANT:
        *hi = f->value;
        *lo = covered ? f->value : 0.0f;
        return;
    case DENS_SPHERE: {
        /* density falls with the distance r to the origin: nearest point gives the max */
        vec3 near = v3_max(in.lo, v3_min(v3s(0), in.hi));
        vec3 far = v3(fmaxf(fabsf(b.lo.x), fabsf(b.hi.x)), fmaxf(fabsf(b.lo.y), fabsf(b.hi.y)),
                      fmaxf(fabsf(b.lo.z), fabsf(b.hi.z)));
        float rn = v3_len(near), rf = v3_len(far);
        *hi = sphere_at(f, rn * (1 - 1e-6f));
        *lo = sphere_at(f, rf * (1 + 1e-6f) + 1e-30f);
        return;
    }
    case DENS_DENSE:
        dense_range(f, in, lo, hi);
        if (!covered) *lo = 0;
        return;
    case DENS_NANOVDB:
    case DENS_OPENVDB:
        nvdb_grid_range(f->vdb, f->vel ? vel_reach(f, in) : in, lo, hi);
        if (!covered) *lo = 0;
        return;
    case DENS_NOISE: {
        /* exact range of the shape term over the box, plus |fbm(p) - fbm(c)| <= L·|p - c| */
        vec3 c = box_center(f->bounds), h = v3_scale(box_size(f->bounds), 0.5f);
        float smin = 0, smax = 0;
        float bl[3] = {in.lo.x, in.lo.y, in.lo.z}, bh[3] = {in.hi.x, in.hi.y, in.hi.z};
        float cc[3] = {c.x, c.y, c.z}, hh[3] = {h.x, h.y, h.z};
        for (int a = 0; a < 3; ++a) {
            float q0 = (bl[a] - cc[a]) / hh[a], q1 = (bh[a] - cc[a]) / hh[a];
            float nearq = q0 > 0 ? q0 : (q1 < 0 ? q1 : 0);
            smin += nearq * nearq;
            smax += fmaxf(q0 * q0, q1 * q1);
        }
        float shape_hi = 1 - smin, shape_lo = 1 - smax;
        float nlo, nhi;
        fbm_range(f, in, &nlo, &nhi);
        const float eps = 1e-4f; /* float rounding of the evaluations */
        *hi = noise_density(f, shape_hi + eps, nhi + eps);
        *lo = covered ? noise_density(f, shape_lo - eps, nlo - eps) : 0.0f;
        return;
    }
    default: *lo = 0; *hi = 0; return;
    }
}

void dens_range(const dens_field *f, box3 b, float *lo, float *hi) {
    if (f->type != DENS_CALLBACK) {
        builtin_range(f, b, lo, hi);
        return;
    }
    box3 in = box_intersect(b, f->bounds);
    if (box_is_empty(in)) {
        *lo = *hi = 0;
        return;
    }
    callback_range(f, in, lo, hi);
    if (!box_contains(f->bounds, b)) *lo = 0;
}

hz_status dens_prepare(dens_field *f, hz_error *err) {
    if (f->type == DENS_DENSE) return build_pyramid(f, err);
    if (dens_is_grid(f)) {
        hz_status st = nvdb_dens_open(f, err);
        if (st == HZ_OK && f->vel_grid[0]) st = open_velocity(f, err);
        return st;
    }
    return HZ_OK;
}

void dens_free(dens_field *f) {
    if (dens_is_grid(f)) nvdb_dens_close(f);
    nvdb_grid_close(f->vel);
    f->vel = NULL;
    mem_free(f->values);
    f->values = NULL;
    for (int l = 1; l < 24; ++l) {
        mem_free(f->pyr.mn[l]);
        mem_free(f->pyr.mx[l]);
        f->pyr.mn[l] = f->pyr.mx[l] = NULL;
    }
    mem_free(f->file);
    f->file = NULL;
}
