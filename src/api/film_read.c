/* film_read: the film in bulk for callers (hz_film_read, hz_film_read_samples): channel
   names, and means, variances of the mean and sample counts as float32 (uint32) rows with a
   stride, computed as hz_film_pixel and the EXR writer compute them. */
#include <math.h>
#include <string.h>
#include "api.h"
#include "film.h"

static hz_status film_of(const hz_scene *s, const char *call, const film **f, hz_error *err) {
    if (s && s->film) {
        *f = s->film;
        return HZ_OK;
    }
    if (!s) hz_errorf(err, HZ_ERR_INVALID, "%s: the scene is NULL", call);
    else hz_errorf(err, HZ_ERR_INVALID, "%s: %s: the scene is not committed yet (hz_scene_commit)", s->path, call);
    return ctx_fail(s ? s->ctx : NULL, HZ_ERR_INVALID, err);
}

int hz_film_channel_count(const hz_scene *s) { return s && s->film ? s->film->nchannels : 0; }

const char *hz_film_channel_name(const hz_scene *s, int channel) {
    if (!s || !s->film || channel < 0 || channel >= s->film->nchannels) return NULL;
    return s->film->names[channel];
}

int hz_film_channel_index(const hz_scene *s, const char *name) {
    return s && s->film && name ? film_channel(s->film, name) : -1;
}

/* The row pitch in bytes for rows of `row` bytes: stride 0 packs them. */
static hz_status pitch(const hz_scene *s, const char *call, size_t stride, size_t row, size_t *out, hz_error *err) {
    if (stride == 0) stride = row;
    if (stride < row || stride % 4) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: %s: row_stride %zu must be 0 or at least %zu and a multiple of 4", s->path,
                  call, stride, row);
        return ctx_fail(s->ctx, HZ_ERR_INVALID, err);
    }
    *out = stride;
    return HZ_OK;
}

hz_status hz_film_read(const hz_scene *s, int first, int count, hz_film_quantity what, float *dst,
                       size_t row_stride, hz_error *err) {
    API_ERR(err);
    const film *f = NULL;
    hz_status st = film_of(s, "hz_film_read", &f, err);
    if (st != HZ_OK) return st;
    if (first < 0 || count < 1 || first > f->nchannels - count) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_film_read: channels [%d, %d) are not in the film's [0, %d)", s->path,
                  first, first + count, f->nchannels);
        return ctx_fail(s->ctx, HZ_ERR_INVALID, err);
    }
    if (what != HZ_FILM_MEAN && what != HZ_FILM_VARIANCE) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_film_read: unknown quantity %d", s->path, (int)what);
        return ctx_fail(s->ctx, HZ_ERR_INVALID, err);
    }
    if (what == HZ_FILM_VARIANCE && first + count > FILM_RGBA) {
        hz_errorf(err, HZ_ERR_INVALID,
                  "%s: hz_film_read: variances are kept for R, G, B and A only (channels 0 to 3), not channel %d (%s)",
                  s->path, first + count - 1, f->names[first + count - 1]);
        return ctx_fail(s->ctx, HZ_ERR_INVALID, err);
    }
    if (!dst) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_film_read: dst is NULL", s->path);
        return ctx_fail(s->ctx, HZ_ERR_INVALID, err);
    }
    size_t stride = 0;
    if ((st = pitch(s, "hz_film_read", row_stride, (size_t)f->width * (size_t)count * sizeof(float), &stride, err)) != HZ_OK)
        return st;
    for (int y = 0; y < f->height; ++y) {
        float *row = (float *)((char *)dst + (size_t)y * stride);
        for (int x = 0; x < f->width; ++x) {
            size_t p = (size_t)y * (size_t)f->width + (size_t)x;
            float *out = row + (size_t)x * (size_t)count;
            for (int k = 0; k < count; ++k) {
                int c = first + k;
                /* the mean as the EXR writer rounds it; the variance as hz_film_pixel's */
                out[k] = what == HZ_FILM_MEAN ? (float)film_mean(f, x, y, c) : (float)film_var_of_mean(f, p, c);
            }
        }
    }
    return HZ_OK;
}

hz_status hz_film_read_samples(const hz_scene *s, uint32_t *dst, size_t row_stride, hz_error *err) {
    API_ERR(err);
    const film *f = NULL;
    hz_status st = film_of(s, "hz_film_read_samples", &f, err);
    if (st != HZ_OK) return st;
    if (!dst) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: hz_film_read_samples: dst is NULL", s->path);
        return ctx_fail(s->ctx, HZ_ERR_INVALID, err);
    }
    size_t stride = 0;
    if ((st = pitch(s, "hz_film_read_samples", row_stride, (size_t)f->width * sizeof(uint32_t), &stride, err)) != HZ_OK)
        return st;
    for (int y = 0; y < f->height; ++y) {
        uint32_t *row = (uint32_t *)((char *)dst + (size_t)y * stride);
        for (int x = 0; x < f->width; ++x) row[x] = film_samples(f, (size_t)y * (size_t)f->width + (size_t)x);
    }
    return HZ_OK;
}
