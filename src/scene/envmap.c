/* envmap: equirectangular environment maps with importance sampling by luminance·solid angle. */
#include "mem.h"
#include "envmap.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "exrio.h"
#include "sampling.h"
#include "scene.h"

/* Least probability of an entry with non-zero weight, relative to its distribution. Float
   CDF entries in [0, 1] are at most 6e-8 apart, so a step of 1e-6 always survives rounding,
   and with it every texel that has radiance keeps a non-zero pdf. A row of 4096 texels
   spends at most 0.4% of its probability on floors. */
#define CDF_FLOOR 1e-6

static const double PI_D = 3.14159265358979323846;

/* ---------------------------------------------------------------------------------------
   Building
   --------------------------------------------------------------------------------------- */

/* cdf[0..n] of the non-negative weights w[0..n): floored as above, cdf[0] = 0, cdf[n] = 1;
   an entry of zero weight gets exactly zero width. All-zero weights give a uniform CDF
   (its rows are never chosen: their marginal probability is zero). */
static void make_cdf(const double *w, int n, float *cdf) {
    double sum = 0;
    for (int k = 0; k < n; ++k) sum += w[k];
    cdf[0] = 0;
    if (!(sum > 0)) {
        for (int k = 1; k <= n; ++k) cdf[k] = (float)((double)k / n);
        return;
    }
    double fsum = 0;
    for (int k = 0; k < n; ++k) fsum += w[k] > 0 ? fmax(w[k] / sum, CDF_FLOOR) : 0.0;
    double acc = 0;
    for (int k = 0; k < n; ++k) {
        acc += w[k] > 0 ? fmax(w[k] / sum, CDF_FLOOR) / fsum : 0.0;
        cdf[k + 1] = (float)fmin(acc, 1.0);
    }
    cdf[n] = 1.0f;
}

/* Takes rgb (width·height·3, freed by env_free or here on failure). */
static hz_status build(env_map **out, int w, int h, float *rgb, float scale, const xform *to_world,
                       const char *what, hz_error *err) {
    *out = NULL;
    env_map *m = mem_calloc(1, sizeof *m);
    size_t npix = (size_t)w * (size_t)h;
    double *tmp = mem_alloc(sizeof *tmp * (size_t)(w > h ? w : h));
    if (m) {
        m->rgb = rgb;
        m->row_cdf = mem_alloc(sizeof *m->row_cdf * ((size_t)h + 1));
        m->col_cdf = mem_alloc(sizeof *m->col_cdf * (size_t)h * ((size_t)w + 1));
        m->row_omega = mem_alloc(sizeof *m->row_omega * (size_t)h);
    }
    if (!m || !tmp || !m->row_cdf || !m->col_cdf || !m->row_omega) {
        if (m) env_free(m);
        else mem_free(rgb);
        mem_free(tmp);
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory for a %dx%d environment map", what, w, h);
        return HZ_ERR_NOMEM;
    }
    m->width = w;
    m->height = h;
    m->to_world = m->to_local = xf_identity();
    m->det_local = 1;
    if (to_world) {
        xform inv;
        if (!xf_inverse(*to_world, &inv)) {
            env_free(m);
            mem_free(tmp);
            hz_errorf(err, HZ_ERR_INVALID, "%s: the environment transform is singular", what);
            return HZ_ERR_INVALID;
        }
        const float *a = inv.m;
        double det = (double)a[0] * ((double)a[5] * a[10] - (double)a[6] * a[9]) -
                     (double)a[1] * ((double)a[4] * a[10] - (double)a[6] * a[8]) +
                     (double)a[2] * ((double)a[4] * a[9] - (double)a[5] * a[8]);
        m->has_xf = 1;
        m->to_world = *to_world;
        m->to_local = inv;
        m->det_local = (float)fabs(det);
    }

    for (size_t k = 0; k < npix * 3; ++k) {
        float c = rgb[k] * scale;
        if (!isfinite(c)) {
            size_t p = k / 3;
            env_free(m);
            mem_free(tmp);
            hz_errorf(err, HZ_ERR_INVALID, "%s: texel (%zu, %zu) is not finite", what, p % (size_t)w,
                      p / (size_t)w);
            return HZ_ERR_INVALID;
        }
        rgb[k] = fmaxf(c, 0.0f); /* negative radiance (filtering ringing) is clamped away */
    }

    /* per row: the conditional CDF over columns, then the row's weight for the marginal */
    double *row_w = mem_alloc(sizeof *row_w * (size_t)h);
    if (!row_w) {
        env_free(m);
        mem_free(tmp);
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory for a %dx%d environment map", what, w, h);
        return HZ_ERR_NOMEM;
    }
    double power = 0;
    for (int j = 0; j < h; ++j) {
        /* cos θj − cos θj+1 = 2 sin(θ mid) sin(Δθ/2), exact near the poles too */
        double omega = 2.0 * PI_D / w * 2.0 * sin(PI_D * (2.0 * j + 1.0) / (2.0 * h)) * sin(PI_D / (2.0 * h));
        m->row_omega[j] = (float)omega;
        double sum = 0;
        for (int i = 0; i < w; ++i) {
            const float *c = rgb + ((size_t)j * w + i) * 3;
            tmp[i] = v3_lum(v3(c[0], c[1], c[2]));
            sum += tmp[i];
        }
        make_cdf(tmp, w, m->col_cdf + (size_t)j * ((size_t)w + 1));
        row_w[j] = sum * omega;
        power += row_w[j];
    }
    make_cdf(row_w, h, m->row_cdf);
    m->power = power;
    mem_free(row_w);
    mem_free(tmp);
    *out = m;
    return HZ_OK;
}

hz_status env_load(env_map **out, const char *path, float scale, const xform *to_world, hz_error *err) {
    static const char *const names[] = {"R", "G", "B"};
    int w, h;
    float *rgb;
    *out = NULL;
    hz_status st = exrio_read(path, names, 3, &w, &h, &rgb, err);
    if (st != HZ_OK) return st;
    return build(out, w, h, rgb, scale, to_world, path, err);
}

hz_status env_from_texels(env_map **out, int width, int height, const float *rgb, float scale,
                          const xform *to_world, hz_error *err) {
    *out = NULL;
    if (width < 1 || height < 1) {
        hz_errorf(err, HZ_ERR_INVALID, "environment texels: invalid size %dx%d", width, height);
        return HZ_ERR_INVALID;
    }
    size_t n = (size_t)width * (size_t)height * 3;
    float *copy = mem_alloc(sizeof *copy * n);
    if (!copy) {
        hz_errorf(err, HZ_ERR_NOMEM, "environment texels: out of memory for %dx%d", width, height);
        return HZ_ERR_NOMEM;
    }
    memcpy(copy, rgb, sizeof *copy * n);
    return build(out, width, height, copy, scale, to_world, "environment texels", err);
}

void env_free(env_map *m) {
    if (!m) return;
    mem_free(m->rgb);
    mem_free(m->row_cdf);
    mem_free(m->col_cdf);
    mem_free(m->row_omega);
    mem_free(m);
}

/* ---------------------------------------------------------------------------------------
   Lookup and sampling
   --------------------------------------------------------------------------------------- */

void env_dir_to_uv(vec3 d, float *u, float *v) {
    /* atan2 rather than acos(d.y): accurate near the poles and for any length */
    float uu = 0.5f + atan2f(d.x, -d.z) * (0.5f / HZ_PI);
    float vv = atan2f(sqrtf(d.x * d.x + d.z * d.z), d.y) * (1.0f / HZ_PI);
    *u = fminf(fmaxf(uu, 0.0f), 1.0f);
    *v = fminf(fmaxf(vv, 0.0f), 1.0f);
}

vec3 env_uv_to_dir(float u, float v) {
    float phi = 2.0f * HZ_PI * (u - 0.5f), theta = HZ_PI * v;
    float st = sinf(theta);
    return v3(st * sinf(phi), cosf(theta), -st * cosf(phi));
}

/* The texel that world direction d (any length) falls in, and the solid-angle Jacobian
   dω_light / dω_world = |det M⁻¹| / |M⁻¹ d̂|³ of the transform at d (1 without one). */
static size_t locate(const env_map *m, vec3 d, int *row, float *jac) {
    vec3 dl = d;
    *jac = 1.0f;
    if (m->has_xf) {
        dl = xf_vector(&m->to_local, d);
        float ratio = v3_len(d) / v3_len(dl);
        *jac = m->det_local * ratio * ratio * ratio;
    }
    float u, v;
    env_dir_to_uv(dl, &u, &v);
    int i = (int)(u * (float)m->width), j = (int)(v * (float)m->height);
    i = i < 0 ? 0 : (i >= m->width ? m->width - 1 : i);
    j = j < 0 ? 0 : (j >= m->height ? m->height - 1 : j);
    *row = j;
    return (size_t)j * (size_t)m->width + (size_t)i;
}

/* Solid-angle pdf of texel k in row j, in light space. */
static float texel_pdf(const env_map *m, size_t k, int j) {
    size_t i = k - (size_t)j * (size_t)m->width;
    const float *cc = m->col_cdf + (size_t)j * ((size_t)m->width + 1);
    float pm = m->row_cdf[j + 1] - m->row_cdf[j];
    float pc = cc[i + 1] - cc[i];
    return pm * pc / m->row_omega[j];
}

static vec3 texel_rgb(const env_map *m, size_t k) {
    const float *c = m->rgb + k * 3;
    return v3(c[0], c[1], c[2]);
}

vec3 env_eval(const env_map *m, vec3 dir) {
    int j;
    float jac;
    return texel_rgb(m, locate(m, dir, &j, &jac));
}

float env_pdf(const env_map *m, vec3 dir) {
    if (!(m->power > 0)) return 0.0f;
    int j;
    float jac;
    size_t k = locate(m, dir, &j, &jac);
    return texel_pdf(m, k, j) * jac;
}

/* Largest k in [0, n) with cdf[k] <= u (so cdf[k + 1] > u for u < 1), and u's place in
   [cdf[k], cdf[k + 1]) rescaled to [0, 1). */
static int search(const float *cdf, int n, float u, float *frac) {
    int lo = 0, hi = n;
    while (hi - lo > 1) {
        int mid = lo + (hi - lo) / 2;
        if (cdf[mid] <= u) lo = mid;
        else hi = mid;
    }
    float f = (u - cdf[lo]) / (cdf[lo + 1] - cdf[lo]);
    *frac = fminf(fmaxf(f, 0.0f), 0x1.fffffep-1f);
    return lo;
}

vec3 env_sample(const env_map *m, float u1, float u2, vec3 *dir, float *pdf) {
    if (!(m->power > 0)) {
        *dir = v3(0, 0, -1);
        *pdf = 0;
        return v3s(0);
    }
    const float below1 = 0x1.fffffep-1f;
    float fv, fu;
    int j = search(m->row_cdf, m->height, fminf(fmaxf(u1, 0.0f), below1), &fv);
    int i = search(m->col_cdf + (size_t)j * ((size_t)m->width + 1), m->width, fminf(fmaxf(u2, 0.0f), below1), &fu);
    /* uniform in the texel's solid angle: φ uniform, cos θ uniform between its rows' edges */
    double c0 = cos(PI_D * j / m->height), c1 = cos(PI_D * (j + 1.0) / m->height);
    double z = c0 - fv * (c0 - c1);
    double st = sqrt(fmax(0.0, (1.0 - z) * (1.0 + z)));
    double phi = 2.0 * PI_D * ((i + fu) / m->width - 0.5);
    vec3 d = v3((float)(st * sin(phi)), (float)z, (float)(-st * cos(phi)));
    if (m->has_xf) d = v3_norm(xf_vector(&m->to_world, d));
    /* pdf and radiance from the texel the direction lands in, exactly as env_pdf/env_eval
       see it (float rounding may move a sample on a texel edge to its neighbour) */
    int row;
    float jac;
    size_t k = locate(m, d, &row, &jac);
    *dir = d;
    *pdf = texel_pdf(m, k, row) * jac;
    return texel_rgb(m, k);
}
