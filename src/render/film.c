/* film: allocation of the per-pixel sample accumulators and their channel names, the fold
   of a pass into them (sums and Chan's merge of the spread), the noise target, and the sum
   of films rendered apart. */
#include "mem.h"
#include "film.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "scene.h"

_Static_assert(FILM_DEEP_MAX == HZ_DEEP_MAX, "render.deep_samples's bound (scene.h) is the film's");

/* The summed AOVs in the order of their bits, with the channel suffixes each one adds. */
static const struct {
    unsigned bit;
    const char *prefix;
    const char *suffixes; /* one letter per channel */
} aov_table[] = {
    {AOV_ALBEDO, "albedo", "RGB"},     {AOV_DEPTH, "depth", "Z"},
    {AOV_EMISSION, "emission", "RGB"}, {AOV_DIRECT, "direct", "RGB"},
    {AOV_INDIRECT, "indirect", "RGB"}, {AOV_DENSITY_EVALS, "density_evals", "Y"},
};

hz_status film_create(film **out, int width, int height, unsigned aovs, hz_error *err) {
    return film_create_layers(out, width, height, aovs, NULL, 0, err);
}

hz_status film_create_layers(film **out, int width, int height, unsigned aovs, const char *const *layers, int nlayers,
                             hz_error *err) {
    *out = NULL;
    if (width <= 0 || height <= 0) {
        hz_errorf(err, HZ_ERR_INVALID, "film: invalid size %dx%d", width, height);
        return HZ_ERR_INVALID;
    }
    unsigned known = AOV_SPP;
    for (size_t i = 0; i < sizeof aov_table / sizeof aov_table[0]; ++i) known |= aov_table[i].bit;
    if (aovs & ~known) {
        hz_errorf(err, HZ_ERR_INTERNAL, "film: unknown AOV bits 0x%x", aovs & ~known);
        return HZ_ERR_INTERNAL;
    }

    film *f = mem_calloc(1, sizeof *f);
    if (!f) {
        hz_errorf(err, HZ_ERR_NOMEM, "film: out of memory allocating the film");
        return HZ_ERR_NOMEM;
    }
    f->width = width;
    f->height = height;
    f->alpha = 1;
    f->spp_channel = -1;
    static const char *rgba[FILM_RGBA] = {"R", "G", "B", "A"};
    for (int c = 0; c < FILM_RGBA; ++c) snprintf(f->names[c], sizeof f->names[c], "%s", rgba[c]);
    int n = FILM_RGBA;
    for (size_t i = 0; i < sizeof aov_table / sizeof aov_table[0]; ++i) {
        if (!(aovs & aov_table[i].bit)) continue;
        for (const char *s = aov_table[i].suffixes; *s; ++s) {
            if (n >= FILM_MAX_CHANNELS) {
                mem_free(f);
                hz_errorf(err, HZ_ERR_INTERNAL, "film: more than %d channels", FILM_MAX_CHANNELS);
                return HZ_ERR_INTERNAL;
            }
            snprintf(f->names[n], sizeof f->names[n], "%s.%c", aov_table[i].prefix, *s);
            ++n;
        }
    }
    for (int l = 0; l < nlayers; ++l) /* light groups: summed RGB, after the AOVs */
        for (int k = 0; k < 3; ++k) {
            if (n >= FILM_MAX_CHANNELS || strlen(layers[l]) + 3 > sizeof f->names[n]) {
                mem_free(f);
                hz_errorf(err, HZ_ERR_INTERNAL, "film: more than %d channels, or layer \"%s\" too long",
                          FILM_MAX_CHANNELS, layers[l]);
                return HZ_ERR_INTERNAL;
            }
            snprintf(f->names[n], sizeof f->names[n], "%s.%c", layers[l], "RGB"[k]);
            ++n;
        }
    f->nsums = n;
    if (aovs & AOV_SPP) { /* derived from the counts: no storage of its own */
        snprintf(f->names[n], sizeof f->names[n], "spp.Y");
        f->spp_channel = n++;
    }
    f->nchannels = n;

    size_t pixels = (size_t)width * (size_t)height, per = film_pixel_bytes(f->nsums);
    if (pixels > SIZE_MAX / per) {
        mem_free(f);
        hz_errorf(err, HZ_ERR_NOMEM, "film: %dx%d pixels with %d channels is too large", width, height, n);
        return HZ_ERR_NOMEM;
    }
    /* the whole film is asked of the memory limit at once, so that a refusal names what the
       film needs rather than what its last array would have added */
    size_t bytes = pixels * per;
    int nsums = f->nsums;
    if (!mem_reserve(bytes)) {
        mem_free(f);
        hz_errorf(err, HZ_ERR_NOMEM,
                  "film: %dx%d pixels with %d channels need %.1f MiB (%zu bytes a pixel: float sums, the spread of R, G, "
                  "B and A and a count)",
                  width, height, nsums, (double)bytes / (1024.0 * 1024.0), per);
        return HZ_ERR_NOMEM;
    }
    mem_release(bytes);
    f->sum = mem_calloc(pixels * (size_t)f->nsums, sizeof *f->sum);
    f->m2 = mem_calloc(pixels * FILM_RGBA, sizeof *f->m2);
    f->count = mem_calloc(pixels, sizeof *f->count);
    for (int i = 0; i < FILM_LOCKS; ++i) pthread_mutex_init(&f->locks[i], NULL);
    if (!f->sum || !f->m2 || !f->count) {
        film_free(f);
        hz_errorf(err, HZ_ERR_NOMEM, "film: out of memory allocating %dx%d pixels with %d channels", width, height, n);
        return HZ_ERR_NOMEM;
    }
    *out = f;
    return HZ_OK;
}

void film_free(film *f) {
    if (!f) return;
    for (int i = 0; i < FILM_LOCKS; ++i) pthread_mutex_destroy(&f->locks[i]);
    mem_free(f->sum);
    mem_free(f->m2);
    mem_free(f->count);
    mem_free(f->deep_bins);
    mem_free(f->deep_n);
    mem_free(f->deep_bg);
    mem_free(f);
}

hz_status film_add_deep(film *f, int bins, hz_error *err) {
    if (bins < 1 || bins > FILM_DEEP_MAX) {
        hz_errorf(err, HZ_ERR_INTERNAL, "film: %d deep bins (1 to %d)", bins, FILM_DEEP_MAX);
        return HZ_ERR_INTERNAL;
    }
    size_t pixels = (size_t)f->width * (size_t)f->height;
    size_t per = ((size_t)bins * FILM_DEEP_FIELDS + 3) * sizeof(float) + sizeof(uint32_t);
    if (pixels > SIZE_MAX / per || !mem_reserve(pixels * per)) {
        hz_errorf(err, HZ_ERR_NOMEM, "film: %dx%d deep pixels of %d bins need %.1f MiB (%zu bytes a pixel)", f->width,
                  f->height, bins, (double)pixels * (double)per / (1024.0 * 1024.0), per);
        return HZ_ERR_NOMEM;
    }
    mem_release(pixels * per);
    f->deep_bins = mem_calloc(pixels * (size_t)bins * FILM_DEEP_FIELDS, sizeof *f->deep_bins);
    f->deep_n = mem_calloc(pixels, sizeof *f->deep_n);
    f->deep_bg = mem_calloc(pixels * 3, sizeof *f->deep_bg);
    if (!f->deep_bins || !f->deep_n || !f->deep_bg) {
        mem_free(f->deep_bins);
        mem_free(f->deep_n);
        mem_free(f->deep_bg);
        f->deep_bins = f->deep_bg = NULL;
        f->deep_n = NULL;
        hz_errorf(err, HZ_ERR_NOMEM, "film: out of memory allocating %dx%d deep pixels", f->width, f->height);
        return HZ_ERR_NOMEM;
    }
    f->deep = bins;
    return HZ_OK;
}

void film_reset(film *f) {
    size_t pixels = (size_t)f->width * (size_t)f->height;
    memset(f->sum, 0, pixels * (size_t)f->nsums * sizeof *f->sum);
    memset(f->m2, 0, pixels * FILM_RGBA * sizeof *f->m2);
    memset(f->count, 0, pixels * sizeof *f->count);
    if (f->deep) {
        memset(f->deep_bins, 0, pixels * (size_t)f->deep * FILM_DEEP_FIELDS * sizeof *f->deep_bins);
        memset(f->deep_n, 0, pixels * sizeof *f->deep_n);
        memset(f->deep_bg, 0, pixels * 3 * sizeof *f->deep_bg);
    }
    f->spp = 0;
    f->complete = 0;
}

void film_set_samples(film *f, uint32_t n) {
    size_t pixels = (size_t)f->width * (size_t)f->height;
    for (size_t p = 0; p < pixels; ++p) f->count[p] = n;
    f->spp = (int)n;
}

int film_channel(const film *f, const char *name) {
    for (int c = 0; c < f->nchannels; ++c)
        if (strcmp(f->names[c], name) == 0) return c;
    return -1;
}

/* Chan's merge of the spread of two sets of samples: a (na samples, sum sa, spread ma) and
   b; exact when either is empty. A shift of the mean within 2^-16 of it is the float sums'
   own rounding (at most 2^-24 a fold, fewer than 256 folds), not a spread: it counts as 0,
   so that samples all equal keep M2 0 (a flat sky has no error, as the noise target and
   the standard errors of tests expect). What that drops is at most 2^-32·mean² a sample,
   and the shift's expected share of M2 is one sample's variance of n in any case. */
static double merge_m2(double na, double sa, double ma, double nb, double sb, double mb) {
    if (na == 0) return mb;
    if (nb == 0) return ma;
    double d = sb / nb - sa / na;
    if (fabs(d) <= 0x1p-16 * fmax(fabs(sa / na), fabs(sb / nb))) d = 0;
    return ma + mb + d * d * (na * nb / (na + nb));
}

void film_fold(film *f, size_t p, const double *sum, const double *sq, uint32_t n) {
    float *s = f->sum + p * (size_t)f->nsums;
    uint16_t *q = f->m2 + p * FILM_RGBA;
    double na = f->count[p], nb = n;
    for (int c = 0; c < FILM_RGBA; ++c) {
        /* the pass's own spread, in double from its sums, where the subtraction keeps far
           more digits than a bfloat16 holds; what lies within its rounding (the sums of nb
           terms, each within (nb + 1)·2^-53 of itself) is 0, as for samples all equal */
        double mb = nb > 0 ? sq[c] - sum[c] * sum[c] / nb : 0.0;
        if (!(mb > 4 * (nb + 1) * 0x1p-53 * sq[c])) mb = 0;
        q[c] = film_bf16(merge_m2(na, s[c], film_from_bf16(q[c]), nb, sum[c], mb));
    }
    for (int c = 0; c < f->nsums; ++c) s[c] = (float)((double)s[c] + sum[c]);
    f->count[p] += n;
}

double film_var_of_mean(const film *f, size_t p, int c) {
    double n = f->count[p];
    if (n < 2) return 0.0;
    return film_from_bf16(f->m2[p * FILM_RGBA + (size_t)c]) / ((n - 1) * n);
}

void film_set_sumsq(film *f, size_t p, int c, double sq) {
    double n = f->count[p], s = f->sum[p * (size_t)f->nsums + (size_t)c];
    f->m2[p * FILM_RGBA + (size_t)c] = film_bf16(n > 0 ? fmax(sq - s * s / n, 0.0) : 0.0);
}

double film_sumsq(const film *f, size_t p, int c) {
    double n = f->count[p], s = f->sum[p * (size_t)f->nsums + (size_t)c];
    return film_from_bf16(f->m2[p * FILM_RGBA + (size_t)c]) + (n > 0 ? s * s / n : 0.0);
}

uint32_t film_fewest(film *f) {
    uint32_t fewest = UINT32_MAX;
    for (int y0 = 0; y0 < f->height; y0 += FILM_TILE)
        for (int x0 = 0; x0 < f->width; x0 += FILM_TILE) {
            pthread_mutex_t *lock = film_lock(f, x0, y0);
            pthread_mutex_lock(lock);
            for (int y = y0; y < y0 + FILM_TILE && y < f->height; ++y)
                for (int x = x0; x < x0 + FILM_TILE && x < f->width; ++x) {
                    uint32_t n = f->count[(size_t)y * (size_t)f->width + (size_t)x];
                    if (n < fewest) fewest = n;
                }
            pthread_mutex_unlock(lock);
        }
    return fewest == UINT32_MAX ? 0 : fewest;
}

int film_converged(const film *f, size_t p, double target, uint32_t min_spp) {
    uint32_t n = f->count[p];
    if (n < min_spp || n < 2) return 0;
    double se2 = 0, mean = 0;
    for (int c = 0; c < 3; ++c) {
        se2 += film_var_of_mean(f, p, c) / 3;
        mean += f->sum[p * (size_t)f->nsums + (size_t)c] / (3.0 * n);
    }
    if (!(sqrt(se2) <= target * fabs(mean))) {
        if (!(se2 == 0)) return 0; /* a NaN-free zero error converges even at mean 0 */
    }
    if (f->alpha && !(sqrt(film_var_of_mean(f, p, FILM_A)) <= target)) return 0;
    return 1;
}

void film_add(film *dst, const film *src) {
    size_t pixels = (size_t)dst->width * (size_t)dst->height;
    for (size_t p = 0; p < pixels; ++p) {
        double na = dst->count[p], nb = src->count[p];
        uint16_t *qa = dst->m2 + p * FILM_RGBA;
        const uint16_t *qb = src->m2 + p * FILM_RGBA;
        const float *sa = dst->sum + p * (size_t)dst->nsums, *sb = src->sum + p * (size_t)src->nsums;
        for (int c = 0; c < FILM_RGBA; ++c)
            if (nb > 0) qa[c] = na > 0 ? film_bf16(merge_m2(na, sa[c], film_from_bf16(qa[c]), nb, sb[c], film_from_bf16(qb[c]))) : qb[c];
    }
    for (size_t i = 0; i < pixels * (size_t)dst->nsums; ++i) dst->sum[i] += src->sum[i];
    for (size_t i = 0; i < pixels; ++i) dst->count[i] += src->count[i];
    /* deep pixels, where one film holds them all and the other zeros (a pixel split) */
    if (dst->deep && dst->deep == src->deep) {
        for (size_t i = 0; i < pixels * (size_t)dst->deep * FILM_DEEP_FIELDS; ++i) dst->deep_bins[i] += src->deep_bins[i];
        for (size_t i = 0; i < pixels; ++i) dst->deep_n[i] += src->deep_n[i];
        for (size_t i = 0; i < pixels * 3; ++i) dst->deep_bg[i] += src->deep_bg[i];
    }
}

/* ---------------------------------------------------------------- deep bins */

enum { DB_A = 0, DB_R, DB_G, DB_B, DB_Z0, DB_Z1 };

void film_deep_insert(double *bins, uint32_t *n, int max, double z0, double z1, const double v[4]) {
    uint32_t k = *n, i = 0;
    while (i < k && bins[i * FILM_DEEP_FIELDS + DB_Z1] < z0) ++i; /* the first bin not before the event */
    uint32_t j = i;
    while (j < k && bins[j * FILM_DEEP_FIELDS + DB_Z0] <= z1) ++j; /* bins i..j-1 overlap it */
    double merged[FILM_DEEP_FIELDS] = {v[0], v[1], v[2], v[3], z0, z1};
    for (uint32_t q = i; q < j; ++q) {
        const double *b = bins + q * FILM_DEEP_FIELDS;
        for (int c = 0; c < 4; ++c) merged[c] += b[c];
        merged[DB_Z0] = fmin(merged[DB_Z0], b[DB_Z0]);
        merged[DB_Z1] = fmax(merged[DB_Z1], b[DB_Z1]);
    }
    /* bins i..j-1 become one: shift the rest to follow it */
    uint32_t removed = j - i, nk = k - removed + 1;
    memmove(bins + (i + 1) * FILM_DEEP_FIELDS, bins + j * FILM_DEEP_FIELDS, sizeof *bins * (k - j) * FILM_DEEP_FIELDS);
    memcpy(bins + i * FILM_DEEP_FIELDS, merged, sizeof merged);
    while (nk > (uint32_t)max) {
        uint32_t best = 0;
        double gap = INFINITY;
        for (uint32_t q = 0; q + 1 < nk; ++q) {
            double g = bins[(q + 1) * FILM_DEEP_FIELDS + DB_Z0] - bins[q * FILM_DEEP_FIELDS + DB_Z1];
            if (g < gap) gap = g, best = q;
        }
        double *a = bins + best * FILM_DEEP_FIELDS, *b = a + FILM_DEEP_FIELDS;
        for (int c = 0; c < 4; ++c) a[c] += b[c];
        a[DB_Z1] = b[DB_Z1];
        memmove(b, b + FILM_DEEP_FIELDS, sizeof *bins * (nk - best - 2) * FILM_DEEP_FIELDS);
        --nk;
    }
    *n = nk;
}

void film_deep_fold(film *f, size_t p, const double *bins, uint32_t n, const double bg[3]) {
    /* the pixel's bins in double (one slot more for the merge in progress), the pass's merged
       in, then rounded back once */
    double tmp[(FILM_DEEP_MAX + 1) * FILM_DEEP_FIELDS];
    float *fb = f->deep_bins + p * (size_t)f->deep * FILM_DEEP_FIELDS;
    uint32_t k = f->deep_n[p];
    for (uint32_t i = 0; i < k * FILM_DEEP_FIELDS; ++i) tmp[i] = fb[i];
    for (uint32_t q = 0; q < n; ++q) {
        const double *b = bins + q * FILM_DEEP_FIELDS;
        film_deep_insert(tmp, &k, f->deep, b[DB_Z0], b[DB_Z1], b);
    }
    for (uint32_t i = 0; i < k * FILM_DEEP_FIELDS; ++i) fb[i] = (float)tmp[i];
    f->deep_n[p] = k;
    float *g = f->deep_bg + p * 3;
    for (int c = 0; c < 3; ++c) g[c] = (float)((double)g[c] + bg[c]);
}

int film_deep_samples(const film *f, size_t p, float (*out)[6]) {
    uint32_t n = f->count[p], k = f->deep_n[p];
    if (n == 0) return 0;
    const float *b = f->deep_bins + p * (size_t)f->deep * FILM_DEEP_FIELDS;
    /* T[i]: the share of samples whose alpha did not end before bin i; the alpha counts are
       whole numbers, so it is exact */
    double T[FILM_DEEP_MAX + 1], col[FILM_DEEP_MAX + 1][3], ended = 0;
    int last = 0; /* the last bin still visible (T > 0); bin 0 always is */
    for (uint32_t i = 0; i < k; ++i) {
        const float *q = b + i * FILM_DEEP_FIELDS;
        T[i] = ((double)n - ended) / (double)n;
        if (T[i] > 0) last = (int)i;
        for (int c = 0; c < 3; ++c) col[i][c] = 0;
        /* colour behind full opacity joins the last bin still visible */
        for (int c = 0; c < 3; ++c) col[last][c] += q[DB_R + c] / ((double)n * T[last]);
        ended += q[DB_A];
    }
    double t_end = ((double)n - ended) / (double)n;
    int m = 0, last_out = -1;
    for (uint32_t i = 0; i < k; ++i) {
        const float *q = b + i * FILM_DEEP_FIELDS;
        double a = T[i] > 0 ? q[DB_A] / ((double)n * T[i]) : 0;
        if (a == 0 && col[i][0] == 0 && col[i][1] == 0 && col[i][2] == 0) continue;
        out[m][0] = (float)(a < 1 ? a : 1);
        for (int c = 0; c < 3; ++c) out[m][1 + c] = (float)col[i][c];
        out[m][4] = q[DB_Z0];
        out[m][5] = q[DB_Z1];
        if ((int)i == last) last_out = m;
        ++m;
    }
    const float *g = f->deep_bg + p * 3;
    if (g[0] != 0 || g[1] != 0 || g[2] != 0) {
        /* what met nothing lies behind everything, a transparent sample; with nothing left
           visible it joins the last visible one */
        if (t_end > 0 || last_out < 0) {
            double tv = t_end > 0 ? t_end : 1;
            out[m][0] = 0;
            for (int c = 0; c < 3; ++c) out[m][1 + c] = (float)(g[c] / ((double)n * tv));
            out[m][4] = out[m][5] = FLT_MAX;
            ++m;
        } else {
            for (int c = 0; c < 3; ++c) out[last_out][1 + c] += (float)(g[c] / ((double)n * T[last]));
        }
    }
    return m;
}
