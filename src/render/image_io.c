/* image_io: writes the film as a float EXR (OpenEXRCore) and an sRGB PNG preview (libpng, a
   row at a time), and reads EXR channels back. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <openexr.h>
#include <png.h>

#include "mem.h"
#include "exrio.h"
#include "film.h"
#include "outfile.h"
#include "scene.h"

/* The writers' contexts allocate on the counter (a frame's peak includes them); the readers'
   still use malloc, as their out-of-memory reports are not all told apart from I/O errors. */
static void *exr_alloc(size_t n) { return mem_alloc(n); }
static void exr_free(void *p) { mem_free(p); }

static exr_context_initializer_t write_context_init(void) {
    exr_context_initializer_t init = exrio_context_init();
    init.alloc_fn = exr_alloc;
    init.free_fn = exr_free;
    return init;
}

/* OpenEXRCore writes through this (it seeks back to fill in the chunk offsets), into the
   outfile: the temporary, or memory for a device or FIFO. */
static int64_t exr_write_cb(exr_const_context_t ctxt, void *user, const void *buffer, uint64_t size,
                            uint64_t offset, exr_stream_error_func_ptr_t error_cb) {
    outfile *o = user;
    if (outfile_pwrite(o, buffer, (size_t)size, offset)) return (int64_t)size;
    if (error_cb) error_cb(ctxt, EXR_ERR_WRITE_IO, "%s", strerror(o->error));
    return -1;
}

/* The film read a band of tiles at a time: FILM_TILE rows of every output channel, each
   tile copied under its lock, so that an image written while workers fold their passes
   (a preview) holds every tile as of one pass boundary, whole. */
typedef struct band {
    film *f;
    int y0;       /* first row held, -1 for none */
    float *v;     /* [channel][row within the band][x] */
} band;

static int band_open(band *b, film *f) {
    b->f = f;
    b->y0 = -1;
    b->v = mem_alloc(sizeof *b->v * (size_t)f->nchannels * FILM_TILE * (size_t)f->width);
    return b->v != NULL;
}

static void band_close(band *b) { mem_free(b->v); }

/* Row y of channel c. */
static const float *band_row(band *b, int y, int c) {
    film *f = b->f;
    size_t w = (size_t)f->width;
    if (b->y0 < 0 || y < b->y0 || y >= b->y0 + FILM_TILE) {
        b->y0 = y / FILM_TILE * FILM_TILE;
        int y1 = b->y0 + FILM_TILE < f->height ? b->y0 + FILM_TILE : f->height;
        for (int x0 = 0; x0 < f->width; x0 += FILM_TILE) {
            int x1 = x0 + FILM_TILE < f->width ? x0 + FILM_TILE : f->width;
            pthread_mutex_t *lock = film_lock(f, x0, b->y0);
            pthread_mutex_lock(lock);
            for (int yy = b->y0; yy < y1; ++yy)
                for (int x = x0; x < x1; ++x) {
                    size_t p = (size_t)yy * w + (size_t)x, at = (size_t)(yy - b->y0) * w + (size_t)x;
                    for (int k = 0; k < f->nchannels; ++k)
                        b->v[(size_t)k * FILM_TILE * w + at] = (float)film_value(f, p, k);
                }
            pthread_mutex_unlock(lock);
        }
    }
    return b->v + ((size_t)c * FILM_TILE + (size_t)(y - b->y0)) * w;
}

/* Colour channels (R, G, B, A and the RGB of AOV layers) may be written as half; depth,
   counts and spp keep float, whose integers and distances half would round. */
static int colour_channel(const char *name) {
    const char *dot = strrchr(name, '.');
    const char *last = dot ? dot + 1 : name;
    return (!strcmp(last, "R") || !strcmp(last, "G") || !strcmp(last, "B") || !strcmp(last, "A"));
}

static const exr_compression_t compression_of[EXRIO_COMPRESSIONS] = {
    EXR_COMPRESSION_ZIP,  EXR_COMPRESSION_NONE,  EXR_COMPRESSION_RLE, EXR_COMPRESSION_ZIPS, EXR_COMPRESSION_PIZ,
    EXR_COMPRESSION_PXR24, EXR_COMPRESSION_B44, EXR_COMPRESSION_B44A, EXR_COMPRESSION_DWAA, EXR_COMPRESSION_DWAB,
};

hz_status film_write_exr(film *f, const image_meta *m, const char *path, hz_error *err) {
    outfile out;
    hz_status st = outfile_open(&out, path, "EXR", err);
    if (st != HZ_OK) return st;
    char name[2200];
    outfile_name(&out, name, sizeof name);
    exr_context_initializer_t init = write_context_init();
    init.user_data = &out;
    init.write_fn = exr_write_cb;
    exr_context_t ctx = NULL;
    exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
    int have_enc = 0;
    float *planes = NULL;
    band bd = {f, -1, NULL};
    st = HZ_ERR_IO;
    const char *stage = "starting the file";
    int part = 0;
    int half = m && m->exr_type == EXRIO_HALF;
    int comp = m && m->compression >= 0 && m->compression < EXRIO_COMPRESSIONS ? m->compression : EXRIO_ZIP;

    exr_result_t rv = exr_start_write(&ctx, path, EXR_WRITE_FILE_DIRECTLY, &init);
    if (rv != EXR_ERR_SUCCESS) {
        ctx = NULL;
        goto exr_fail;
    }

    stage = "setting up the header";
    rv = exr_add_part(ctx, NULL, EXR_STORAGE_SCANLINE, &part);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_initialize_required_attr_simple(ctx, part, f->width, f->height, compression_of[comp]);
    /* exr_add_channel keeps the channel list sorted by name, as the file format requires */
    for (int c = 0; rv == EXR_ERR_SUCCESS && c < f->nchannels; ++c)
        if (c != FILM_A || f->alpha)
            rv = exr_add_channel(ctx, part, f->names[c], half && colour_channel(f->names[c]) ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT,
                                 EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
    /* linear Rec.709 / sRGB primaries with a D65 white: what haze's RGB means */
    static const exr_attr_chromaticities_t rec709 = {0.64f, 0.33f, 0.30f, 0.60f, 0.15f, 0.06f, 0.3127f, 0.3290f};
    if (rv == EXR_ERR_SUCCESS) rv = exr_attr_set_chromaticities(ctx, part, "chromaticities", &rec709);
    if (rv == EXR_ERR_SUCCESS) rv = exr_attr_set_string(ctx, part, "software", "haze " HZ_VERSION_STRING);
    if (m) {
        char seed[32];
        snprintf(seed, sizeof seed, "%llu", m->seed);
        if (rv == EXR_ERR_SUCCESS && m->scene)
            rv = exr_attr_set_string(ctx, part, "haze:scene", m->scene);
        /* a string: the seed is 64-bit and an EXR int attribute is 32-bit */
        if (rv == EXR_ERR_SUCCESS) rv = exr_attr_set_string(ctx, part, "haze:seed", seed);
        if (rv == EXR_ERR_SUCCESS) rv = exr_attr_set_int(ctx, part, "haze:spp", m->spp);
        /* a render stopped early (a signal, --time-limit) says so: --frames redoes it */
        if (rv == EXR_ERR_SUCCESS && m->spp_target > 0)
            rv = exr_attr_set_int(ctx, part, "haze:spp_target", m->spp_target);
        if (rv == EXR_ERR_SUCCESS && m->spp_target > 0)
            rv = exr_attr_set_int(ctx, part, "haze:complete", !m->stopped && (m->spp >= m->spp_target || m->noise_target > 0));
        if (rv == EXR_ERR_SUCCESS && m->noise_target > 0)
            rv = exr_attr_set_double(ctx, part, "haze:noise_target", m->noise_target);
        if (rv == EXR_ERR_SUCCESS)
            rv = exr_attr_set_double(ctx, part, "haze:render_seconds", m->render_seconds);
    }
    if (rv != EXR_ERR_SUCCESS) goto exr_fail;

    stage = "writing the header";
    rv = exr_write_header(ctx);
    if (rv != EXR_ERR_SUCCESS) goto exr_fail;

    int32_t lines = 0;
    stage = "writing the pixels";
    rv = exr_get_scanlines_per_chunk(ctx, part, &lines);
    if (rv != EXR_ERR_SUCCESS) goto exr_fail;
    if (lines < 1) lines = 1;

    /* one plane of floats per channel for the scanlines of one chunk */
    size_t plane = (size_t)f->width * (size_t)lines;
    planes = mem_alloc(plane * (size_t)f->nchannels * sizeof *planes);
    if (!planes || !band_open(&bd, f)) {
        st = HZ_ERR_NOMEM;
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory writing the EXR", name);
        goto fail;
    }

    for (int y0 = 0; y0 < f->height; y0 += lines) {
        exr_chunk_info_t cinfo;
        rv = exr_write_scanline_chunk_info(ctx, part, y0, &cinfo);
        if (rv != EXR_ERR_SUCCESS) goto exr_fail;
        if (!have_enc) {
            rv = exr_encoding_initialize(ctx, part, &cinfo, &enc);
            if (rv != EXR_ERR_SUCCESS) goto exr_fail;
            have_enc = 1;
        } else {
            rv = exr_encoding_update(ctx, part, &cinfo, &enc);
            if (rv != EXR_ERR_SUCCESS) goto exr_fail;
        }

        for (int y = y0; y < y0 + cinfo.height; ++y)
            for (int c = 0; c < f->nchannels; ++c)
                memcpy(planes + (size_t)c * plane + (size_t)(y - y0) * f->width, band_row(&bd, y, c),
                       sizeof *planes * (size_t)f->width);
        for (int k = 0; k < enc.channel_count; ++k) {
            exr_coding_channel_info_t *ch = &enc.channels[k];
            int c = film_channel(f, ch->channel_name);
            if (c < 0) {
                st = HZ_ERR_INTERNAL;
                hz_errorf(err, HZ_ERR_INTERNAL, "%s: the EXR encoder lists unknown channel '%s'",
                          name, ch->channel_name);
                goto fail;
            }
            ch->encode_from_ptr = (const uint8_t *)(planes + (size_t)c * plane);
            ch->user_data_type = EXR_PIXEL_FLOAT;
            ch->user_bytes_per_element = (int16_t)sizeof(float);
            ch->user_pixel_stride = (int32_t)sizeof(float);
            ch->user_line_stride = (int32_t)(sizeof(float) * (size_t)f->width);
        }
        if (y0 == 0) {
            rv = exr_encoding_choose_default_routines(ctx, part, &enc);
            if (rv != EXR_ERR_SUCCESS) goto exr_fail;
        }
        rv = exr_encoding_run(ctx, part, &enc);
        if (rv != EXR_ERR_SUCCESS) goto exr_fail;
    }

    exr_encoding_destroy(ctx, &enc);
    have_enc = 0;
    mem_free(planes);
    planes = NULL;
    band_close(&bd);
    bd.v = NULL;
    stage = "finishing the file";
    rv = exr_finish(&ctx);
    ctx = NULL;
    if (rv != EXR_ERR_SUCCESS) goto exr_fail;

    return outfile_commit(&out, err);

exr_fail:
    st = rv == EXR_ERR_OUT_OF_MEMORY ? HZ_ERR_NOMEM : HZ_ERR_IO;
    hz_errorf(err, st, "%s: cannot write EXR: %s: %s", name, stage,
              out.error ? strerror(out.error) : exrio_problem(rv));
fail:
    if (have_enc) exr_encoding_destroy(ctx, &enc);
    if (ctx) exr_finish(&ctx);
    mem_free(planes);
    band_close(&bd);
    outfile_abort(&out);
    return st;
}

hz_status film_write_deep_exr(const film *f, const image_meta *m, const char *path, hz_error *err) {
    outfile out;
    hz_status st = outfile_open(&out, path, "deep EXR", err);
    if (st != HZ_OK) return st;
    char name[2200];
    outfile_name(&out, name, sizeof name);
    exr_context_initializer_t init = write_context_init();
    init.user_data = &out;
    init.write_fn = exr_write_cb;
    exr_context_t ctx = NULL;
    int32_t *counts = NULL;
    float (*px)[6] = NULL, *data = NULL;
    st = HZ_ERR_IO;
    const char *stage = "starting the file";
    int part = 0;
    size_t w = (size_t)f->width, most = (size_t)f->deep + 1;
    exr_result_t rv = exr_start_write(&ctx, path, EXR_WRITE_FILE_DIRECTLY, &init);
    if (rv != EXR_ERR_SUCCESS) {
        ctx = NULL;
        goto exr_fail;
    }
    stage = "setting up the header";
    rv = exr_add_part(ctx, NULL, EXR_STORAGE_DEEP_SCANLINE, &part);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_initialize_required_attr_simple(ctx, part, f->width, f->height, EXR_COMPRESSION_NONE);
    /* the file's channel order is by name: A, B, G, R, Z, ZBack */
    static const char *const names[6] = {"A", "B", "G", "R", "Z", "ZBack"};
    static const int field[6] = {0, 3, 2, 1, 4, 5}; /* of film_deep_samples' [A, R, G, B, Z, ZBack] */
    for (int c = 0; rv == EXR_ERR_SUCCESS && c < 6; ++c)
        rv = exr_add_channel(ctx, part, names[c], EXR_PIXEL_FLOAT, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
    static const exr_attr_chromaticities_t rec709 = {0.64f, 0.33f, 0.30f, 0.60f, 0.15f, 0.06f, 0.3127f, 0.3290f};
    if (rv == EXR_ERR_SUCCESS) rv = exr_attr_set_chromaticities(ctx, part, "chromaticities", &rec709);
    if (rv == EXR_ERR_SUCCESS) rv = exr_attr_set_string(ctx, part, "software", "haze " HZ_VERSION_STRING);
    if (m) {
        char seed[32];
        snprintf(seed, sizeof seed, "%llu", m->seed);
        if (rv == EXR_ERR_SUCCESS && m->scene) rv = exr_attr_set_string(ctx, part, "haze:scene", m->scene);
        if (rv == EXR_ERR_SUCCESS) rv = exr_attr_set_string(ctx, part, "haze:seed", seed);
        if (rv == EXR_ERR_SUCCESS) rv = exr_attr_set_int(ctx, part, "haze:spp", m->spp);
        if (rv == EXR_ERR_SUCCESS && m->spp_target > 0)
            rv = exr_attr_set_int(ctx, part, "haze:complete", !m->stopped && (m->spp >= m->spp_target || m->noise_target > 0));
    }
    if (rv == EXR_ERR_SUCCESS) rv = exr_attr_set_int(ctx, part, "haze:deep_samples", f->deep);
    if (rv != EXR_ERR_SUCCESS) goto exr_fail;
    stage = "writing the header";
    rv = exr_write_header(ctx);
    if (rv != EXR_ERR_SUCCESS) goto exr_fail;

    stage = "writing the pixels";
    counts = mem_alloc(sizeof *counts * w);
    px = mem_alloc(sizeof *px * w * most);
    data = mem_alloc(sizeof *data * w * most * 6);
    if (!counts || !px || !data) {
        st = HZ_ERR_NOMEM;
        hz_errorf(err, st, "%s: out of memory writing the deep EXR", name);
        goto fail;
    }
    for (int y = 0; y < f->height; ++y) {
        /* per scanline: the cumulative sample counts, then each channel's samples of every
           pixel in turn (uncompressed, little-endian: the file's own layout) */
        size_t total = 0;
        for (size_t x = 0; x < w; ++x) {
            int k = film_deep_samples(f, (size_t)y * w + x, px + total);
            total += (size_t)k;
            counts[x] = (int32_t)total;
        }
        for (int c = 0; c < 6; ++c)
            for (size_t i = 0; i < total; ++i) data[(size_t)c * total + i] = px[i][field[c]];
        uint64_t bytes = (uint64_t)total * 6 * sizeof(float);
        rv = exr_write_deep_scanline_chunk(ctx, part, y, data, bytes, bytes, counts, sizeof *counts * w);
        if (rv != EXR_ERR_SUCCESS) goto exr_fail;
    }
    mem_free(counts);
    mem_free(px);
    mem_free(data);
    counts = NULL;
    px = NULL;
    data = NULL;
    stage = "finishing the file";
    rv = exr_finish(&ctx);
    ctx = NULL;
    if (rv != EXR_ERR_SUCCESS) goto exr_fail;
    return outfile_commit(&out, err);

exr_fail:
    st = rv == EXR_ERR_OUT_OF_MEMORY ? HZ_ERR_NOMEM : HZ_ERR_IO;
    hz_errorf(err, st, "%s: cannot write deep EXR: %s: %s", name, stage, out.error ? strerror(out.error) : exrio_problem(rv));
fail:
    if (ctx) exr_finish(&ctx);
    mem_free(counts);
    mem_free(px);
    mem_free(data);
    outfile_abort(&out);
    return st;
}

/* Linear value to an 8-bit sRGB code: clamp to [0, 1] (NaN to 0), the exact piecewise
   transfer function, round to nearest. */
static unsigned char srgb8(double v) {
    if (!(v > 0.0)) v = 0.0;
    if (v > 1.0) v = 1.0;
    double s = v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
    long q = lround(s * 255.0);
    return (unsigned char)(q < 0 ? 0 : q > 255 ? 255 : q);
}

/* The PNG is an opaque RGB preview: the colour is premultiplied by coverage (the background
   contributes black), and a preview whose transparency hides the background is confusing, so
   alpha is not written; the EXR holds A. libpng encodes it a row at a time, its buffers on the
   memory counter, so an 8K preview costs one 8-bit row and libpng's and zlib's state rather
   than the whole 8-bit image and its compressed copy. */

typedef struct png_job {
    outfile *out;
    char message[256]; /* libpng's error, when it raised one */
} png_job;

static png_voidp png_alloc_cb(png_structp p, png_alloc_size_t n) {
    (void)p;
    return mem_alloc(n);
}
static void png_free_cb(png_structp p, png_voidp q) {
    (void)p;
    mem_free(q);
}
static void png_write_cb(png_structp p, png_bytep data, size_t n) {
    png_job *job = png_get_io_ptr(p);
    if (!outfile_write(job->out, data, n)) png_error(p, "write failed");
}
static void png_flush_cb(png_structp p) { (void)p; }
static void png_error_cb(png_structp p, png_const_charp msg) {
    png_job *job = png_get_error_ptr(p);
    snprintf(job->message, sizeof job->message, "%s", msg);
    png_longjmp(p, 1);
}
static void png_warning_cb(png_structp p, png_const_charp msg) {
    (void)p;
    (void)msg;
}

hz_status film_write_png(film *f, const char *path, hz_error *err) {
    size_t row = (size_t)f->width * 3;
    unsigned char *line = mem_alloc(row);
    band bd = {f, -1, NULL};
    if (!line || !band_open(&bd, f)) {
        mem_free(line);
        band_close(&bd);
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory writing the PNG", path);
        return HZ_ERR_NOMEM;
    }
    outfile out;
    hz_status st = outfile_open(&out, path, "PNG", err);
    if (st != HZ_OK) {
        mem_free(line);
        band_close(&bd);
        return st;
    }
    png_job job = {&out, ""};
    png_structp png = png_create_write_struct_2(PNG_LIBPNG_VER_STRING, &job, png_error_cb, png_warning_cb, NULL,
                                                png_alloc_cb, png_free_cb);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    int ok = png && info;
    if (ok && setjmp(png_jmpbuf(png))) {
        ok = 0; /* libpng raised an error (png_error_cb): the message is in job */
    } else if (ok) {
        png_set_write_fn(png, &job, png_write_cb, png_flush_cb);
        png_set_IHDR(png, info, (png_uint_32)f->width, (png_uint_32)f->height, 8, PNG_COLOR_TYPE_RGB,
                     PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
        png_write_info(png, info);
        for (int y = 0; y < f->height; ++y) {
            for (int c = 0; c < 3; ++c) {
                const float *v = band_row(&bd, y, c);
                for (int x = 0; x < f->width; ++x) line[(size_t)x * 3 + (size_t)c] = srgb8(v[x]);
            }
            png_write_row(png, line);
        }
        png_write_end(png, NULL);
    }
    if (png) png_destroy_write_struct(&png, info ? &info : NULL);
    mem_free(line);
    band_close(&bd);
    if (!ok && !out.error) {
        char name[2200];
        int nomem = !job.message[0] || strstr(job.message, "memory");
        hz_errorf(err, nomem ? HZ_ERR_NOMEM : HZ_ERR_INTERNAL, "%s: cannot write PNG: %s",
                  outfile_name(&out, name, sizeof name), job.message[0] ? job.message : "out of memory");
        outfile_abort(&out);
        return nomem ? HZ_ERR_NOMEM : HZ_ERR_INTERNAL;
    }
    return outfile_commit(&out, err); /* fails, leaving no file, when a write failed */
}
