/* vlight: emissive volumes as light sources — per-volume power tables over local cells, with
   the optional precomputed visibility term, and point sampling with its exact pdf. */
#include "mem.h"
#include "vlight.h"
#include <stdlib.h>
#include <string.h>
#include "light_select.h"
#include "volume.h"

static vec3 absorb(const volume *v) {
    return v3(maxf(0.0f, 1 - v->albedo.x), maxf(0.0f, 1 - v->albedo.y), maxf(0.0f, 1 - v->albedo.z));
}

/* σa·Le at local point q: extinction · (1 − albedo) · Le. */
static vec3 source_local(const volume *v, vec3 q) {
    float sigma = vol_extinction_local(v, q);
    if (!(sigma > 0)) return v3s(0);
    return v3_scale(v3_mul(absorb(v), vol_emission_local(v, q)), sigma);
}

/* Conservative upper bound of lum(σa·Le) over the local box b. */
static float source_max(const volume *v, box3 b) {
    float lo, smax;
    vol_range_local(v, b, &lo, &smax);
    if (!(smax > 0)) return 0.0f;
    float w = smax * vol_emission_bound_local(v, b, absorb(v));
    return isfinite(w) && w > 0 ? w : 0.0f;
}

/* Transmittance from local point c out of the volume's bounds along the local unit direction
   d, through the volume's own density, by midpoint ray marching in steps of h (local). */
static float escape_transmittance(const volume *v, vec3 c, vec3 d, float h) {
    float world_step = v3_len(xf_vector(&v->to_world, d)) * h, tau = 0;
    for (int k = 0; k < 4096; ++k) {
        vec3 q = v3_madd(c, d, (k + 0.5f) * h);
        if (!box_inside(vol_local_bounds(v), q)) break;
        tau += vol_extinction_local(v, q) * world_step;
        if (tau > 30) return 0.0f;
    }
    return expf(-tau);
}

static float visibility(const volume *v, vec3 c, float h) {
    static const float dirs[14][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1},
                                      {0, 0, -1}, {1, 1, 1}, {1, 1, -1}, {1, -1, 1}, {1, -1, -1},
                                      {-1, 1, 1}, {-1, 1, -1}, {-1, -1, 1}, {-1, -1, -1}};
    float sum = 0;
    for (int i = 0; i < 14; ++i) sum += escape_transmittance(v, c, v3_norm(v3(dirs[i][0], dirs[i][1], dirs[i][2])), h);
    return sum / 14;
}

static float det3(const xform *x) {
    const float *m = x->m;
    return m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) +
           m[2] * (m[4] * m[9] - m[5] * m[8]);
}

/* Not with chromatic media anywhere: the emission ray's collision estimator stops at the first
   collision with the channel maximum σ̄, which in a chromatic volume is partly null matter of
   the other channels (spectral.h); emission is then the collision estimator's alone. */
static int coverable(const hz_scene *s, const volume *v) {
    return v->emit.type != EMIT_NONE && !v->matte && (v->visibility & VIS_INDIRECT) &&
           (v->visibility & VIS_SHADOW) && vol_is_static(v) && !s->any_chroma && !s->any_links &&
           (v->emit.type == EMIT_COLOR || v->emit_grid) && !box_is_empty(vol_local_bounds(v));
}

/* Fills table t for volume v; returns 0 on no memory. t->power is 0 when nothing emits. */
static int build_table(const hz_scene *s, const volume *v, int vi, vl_table *t) {
    memset(t, 0, sizeof *t);
    t->volume = vi;
    t->local = vol_local_bounds(v);
    vec3 size = box_size(t->local);
    float longest = v3_maxc(size);
    int n = s->render.volume_light_resolution > 0 ? s->render.volume_light_resolution : 16;
    for (int a = 0; a < 3; ++a) {
        float e = v3_idx(size, a);
        int r = longest > 0 ? (int)ceilf(n * e / longest - 1e-3f) : 1;
        t->res[a] = r < 1 ? 1 : (r > n ? n : r);
    }
    t->cell = v3(size.x / t->res[0], size.y / t->res[1], size.z / t->res[2]);
    size_t ncells = (size_t)t->res[0] * t->res[1] * t->res[2];
    t->cdf = mem_alloc(sizeof *t->cdf * ncells);
    if (!t->cdf) return 0;
    float cell_world = fabsf(det3(&v->to_world)) * t->cell.x * t->cell.y * t->cell.z;
    t->inv_cell_world = cell_world > 0 ? 1.0f / cell_world : 0.0f;
    /* the visibility term marches 14 rays out of every cell: steps of half a cell, but no
       finer than 64 across the longest side, so that its cost grows as the cells (resolution³),
       not as resolution⁴; at the default 16 (and up to 32) the steps are half a cell */
    float hstep = maxf(0.5f * minf(t->cell.x, minf(t->cell.y, t->cell.z)), longest / 64.0f);
    int vis = s->render.volume_light_sampling == VLIGHTS_VISIBILITY;
    double total = 0;
    size_t i = 0;
    for (int z = 0; z < t->res[2]; ++z)
        for (int y = 0; y < t->res[1]; ++y)
            for (int x = 0; x < t->res[0]; ++x, ++i) {
                vec3 lo = v3_add(t->local.lo, v3(x * t->cell.x, y * t->cell.y, z * t->cell.z));
                box3 b = {lo, v3_add(lo, t->cell)};
                float w = source_max(v, b);
                if (w > 0) {
                    /* the mean of 8 point values, floored by a share of the maximum: the
                       weight follows the emission yet stays positive wherever it may be */
                    float mean = 0;
                    for (int k = 0; k < 8; ++k) {
                        vec3 q = v3_add(lo, v3_mul(t->cell, v3(k & 1 ? 0.75f : 0.25f, k & 2 ? 0.75f : 0.25f,
                                                            k & 4 ? 0.75f : 0.25f)));
                        mean += v3_lum(source_local(v, q)) / 8;
                    }
                    w = maxf(mean, VL_MAX_SHARE * w);
                    if (vis) w *= maxf(visibility(v, box_center(b), hstep), VL_VIS_FLOOR);
                }
                total += w;
                t->cdf[i] = (float)total;
            }
    if (!(total > 0)) return 1;
    for (i = 0; i < ncells; ++i) t->cdf[i] = (float)(t->cdf[i] / total);
    t->cdf[ncells - 1] = 1.0f;
    t->power = (float)(total * cell_world);
    return 1;
}

hz_status vl_prepare(hz_scene *s, hz_error *err) {
    vl_free(s);
    if (s->render.volume_light_sampling == VLIGHTS_COLLISION) return HZ_OK;
    int n = 0;
    for (int i = 0; i < s->nvolumes; ++i) n += coverable(s, &s->volumes[i]);
    if (!n) return HZ_OK;
    s->vlights = mem_calloc((size_t)n, sizeof *s->vlights);
    if (!s->vlights) goto nomem;
    double total = 0;
    for (int i = 0; i < s->nvolumes; ++i) {
        const volume *v = &s->volumes[i];
        if (!coverable(s, v)) continue;
        vl_table *t = &s->vlights[s->nvlights];
        if (!build_table(s, v, i, t)) {
            mem_free(t->cdf);
            goto nomem;
        }
        if (!(t->power > 0) || !(t->inv_cell_world > 0)) { /* emits nothing: nothing to sample */
            mem_free(t->cdf);
            continue;
        }
        total += t->power;
        ++s->nvlights;
    }
    for (int k = 0; k < s->nvlights; ++k) {
        vl_table *t = &s->vlights[k];
        t->select = (float)(t->power / total);
        s->volumes[t->volume].vlight = t;
    }
    return HZ_OK;
nomem:
    vl_free(s);
    hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory building volume lights", s->path ? s->path : "scene");
    return HZ_ERR_NOMEM;
}

void vl_free(hz_scene *s) {
    for (int k = 0; k < s->nvlights; ++k) mem_free(s->vlights[k].cdf);
    mem_free(s->vlights);
    s->vlights = NULL;
    s->nvlights = 0;
    for (int i = 0; s->volumes && i < s->nvolumes; ++i) s->volumes[i].vlight = NULL;
}

static size_t ncells(const vl_table *t) { return (size_t)t->res[0] * t->res[1] * t->res[2]; }

static float cell_prob(const vl_table *t, size_t i) { return t->cdf[i] - (i ? t->cdf[i - 1] : 0.0f); }

int vl_sample_point(const hz_scene *s, float u0, float u1, float u2, float u3, float u4, vl_sample *out) {
    if (s->nvlights <= 0) return 0;
    const vl_table *t = &s->vlights[lsel_vlight(s, u0)];
    /* the first cell whose cumulative probability passes u1 (cells of probability 0 never) */
    size_t lo = 0, hi = ncells(t) - 1;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (t->cdf[mid] > u1)
            hi = mid;
        else
            lo = mid + 1;
    }
    int x = (int)(lo % (size_t)t->res[0]), y = (int)(lo / (size_t)t->res[0] % (size_t)t->res[1]);
    int z = (int)(lo / ((size_t)t->res[0] * t->res[1]));
    vec3 q = v3_add(t->local.lo, v3_mul(t->cell, v3(x + u2, y + u3, z + u4)));
    const volume *v = &s->volumes[t->volume];
    out->p = xf_point(&v->to_world, q);
    out->pdf = t->select * cell_prob(t, lo) * t->inv_cell_world;
    out->t = t;
    return out->pdf > 0;
}

float vl_pdf(const hz_scene *s, const vl_table *t, vec3 p) {
    const volume *v = &s->volumes[t->volume];
    vec3 q = xf_point(&v->to_local, p);
    if (!box_inside(t->local, q)) return 0.0f;
    int c[3];
    for (int a = 0; a < 3; ++a) {
        int k = (int)floorf((v3_idx(q, a) - v3_idx(t->local.lo, a)) / v3_idx(t->cell, a));
        c[a] = k < 0 ? 0 : (k >= t->res[a] ? t->res[a] - 1 : k);
    }
    size_t i = ((size_t)c[2] * t->res[1] + c[1]) * t->res[0] + c[0];
    return t->select * cell_prob(t, i) * t->inv_cell_world;
}

/* ∫ pdf_V(o + w·t) t² dt over t >= 0 for table t: a 3D DDA through its cells (Amanatides &
   Woo) in local space, where the ray is o_l + d_l·t with the same parameter t as in the world
   (the transform is affine), so the chord of each cell is exact. */
static float dir_pdf_table(const hz_scene *s, const vl_table *t, vec3 o, vec3 w) {
    const volume *v = &s->volumes[t->volume];
    vec3 ol = xf_point(&v->to_local, o), dl = xf_vector(&v->to_local, w);
    float t0 = 0, t1 = INFINITY;
    if (!box_clip_ray(t->local, ol, v3_inv(dl), &t0, &t1) || !(t1 > t0)) return 0.0f;
    float o3[3] = {ol.x, ol.y, ol.z}, d3[3] = {dl.x, dl.y, dl.z};
    float lo3[3] = {t->local.lo.x, t->local.lo.y, t->local.lo.z}, c3[3] = {t->cell.x, t->cell.y, t->cell.z};
    int idx[3], step[3];
    float tnext[3], tdelta[3];
    float tm = 0.5f * (t0 + minf(t1, t0 + 1e-4f * (t1 - t0) + 1e-7f)); /* just inside, to find the first cell */
    for (int a = 0; a < 3; ++a) {
        int k = (int)floorf((o3[a] + d3[a] * tm - lo3[a]) / c3[a]);
        idx[a] = k < 0 ? 0 : (k >= t->res[a] ? t->res[a] - 1 : k);
        if (d3[a] > 0) {
            step[a] = 1;
            tnext[a] = (lo3[a] + (idx[a] + 1) * c3[a] - o3[a]) / d3[a];
            tdelta[a] = c3[a] / d3[a];
        } else if (d3[a] < 0) {
            step[a] = -1;
            tnext[a] = (lo3[a] + idx[a] * c3[a] - o3[a]) / d3[a];
            tdelta[a] = -c3[a] / d3[a];
        } else {
            step[a] = 0;
            tnext[a] = INFINITY;
            tdelta[a] = INFINITY;
        }
    }
    double sum = 0, ta = t0;
    for (int guard = 0; guard < 3 * 1024 + 8; ++guard) {
        int a = tnext[0] < tnext[1] ? (tnext[0] < tnext[2] ? 0 : 2) : (tnext[1] < tnext[2] ? 1 : 2);
        double tb = tnext[a] < t1 ? tnext[a] : t1;
        if (tb > ta) {
            size_t i = ((size_t)idx[2] * t->res[1] + idx[1]) * t->res[0] + idx[0];
            sum += cell_prob(t, i) * (tb * tb * tb - ta * ta * ta) / 3.0;
            ta = tb;
        }
        if (tnext[a] >= t1) break;
        idx[a] += step[a];
        if (idx[a] < 0 || idx[a] >= t->res[a]) break;
        tnext[a] += tdelta[a];
    }
    return (float)(sum * t->select * t->inv_cell_world);
}

float vl_dir_pdf(const hz_scene *s, vec3 o, vec3 w) {
    float pdf = 0;
    for (int k = 0; k < s->nvlights; ++k) pdf += dir_pdf_table(s, &s->vlights[k], o, w);
    return pdf;
}
