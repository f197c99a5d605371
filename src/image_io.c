/* image_io: writes the film as a float EXR (OpenEXRCore) and an sRGB PNG preview (zlib, a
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
#include <zlib.h>

#include "mem.h"
#include "film.h"
#include "outfile.h"
#include "scene.h"

/* OpenEXRCore reports details through a callback (by default it prints them); the library
   must not print, so the first message of the current call is kept here, per thread. */
static _Thread_local char exr_message[512];

static void capture_error(exr_const_context_t ctxt, exr_result_t code, const char *msg) {
    (void)ctxt;
    if (exr_message[0]) return; /* the first message is the specific one; later ones cascade */
    snprintf(exr_message, sizeof exr_message, "%s",
             msg && msg[0] ? msg : exr_get_default_error_message(code));
}

static const char *exr_problem(exr_result_t rv) {
    return exr_message[0] ? exr_message : exr_get_default_error_message(rv);
}

/* OpenEXRCore's buffers (a chunk's, compressed and not), on the memory counter */
static void *exr_alloc(size_t n) { return mem_alloc(n); }
static void exr_free(void *p) { mem_free(p); }

static exr_context_initializer_t context_init(void) {
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = capture_error;
    exr_message[0] = '\0';
    return init;
}

/* The writers' contexts allocate on the counter (a frame's peak includes them); the readers'
   still use malloc, as their out-of-memory reports are not all told apart from I/O errors. */
static exr_context_initializer_t write_context_init(void) {
    exr_context_initializer_t init = context_init();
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

static const exr_compression_t compression_of[FILM_COMPRESSIONS] = {
    EXR_COMPRESSION_ZIP,  EXR_COMPRESSION_NONE,  EXR_COMPRESSION_RLE, EXR_COMPRESSION_ZIPS, EXR_COMPRESSION_PIZ,
    EXR_COMPRESSION_PXR24, EXR_COMPRESSION_B44, EXR_COMPRESSION_B44A, EXR_COMPRESSION_DWAA, EXR_COMPRESSION_DWAB,
};

int film_compression_available(int compression, char version[32]) {
    int maj = 0, min = 0, patch = 0;
    const char *extra = NULL;
    exr_get_library_version(&maj, &min, &patch, &extra);
    snprintf(version, 32, "%d.%d.%d", maj, min, patch);
    if (compression != FILM_DWAA && compression != FILM_DWAB) return 1;
    return maj > 3 || (maj == 3 && (min > 1 || (min == 1 && patch >= 10)));
}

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
    int half = m && m->exr_type == FILM_EXR_HALF;
    int comp = m && m->compression >= 0 && m->compression < FILM_COMPRESSIONS ? m->compression : FILM_ZIP;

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
              out.error ? strerror(out.error) : exr_problem(rv));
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
    hz_errorf(err, st, "%s: cannot write deep EXR: %s: %s", name, stage, out.error ? strerror(out.error) : exr_problem(rv));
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
   alpha is not written; the EXR holds A. It is encoded a row at a time (zlib's deflate,
   whose state the memory counter pays for), so an 8K preview costs a few rows and zlib's
   window rather than the whole 8-bit image and its compressed copy. */

/* zlib's allocations, on the memory counter */
static voidpf z_alloc(voidpf opaque, uInt items, uInt size) {
    (void)opaque;
    return size && items > SIZE_MAX / size ? Z_NULL : mem_alloc((size_t)items * size);
}
static void z_free(voidpf opaque, voidpf p) {
    (void)opaque;
    mem_free(p);
}

static void put_be32(unsigned char *b, uint32_t v) {
    b[0] = (unsigned char)(v >> 24);
    b[1] = (unsigned char)(v >> 16);
    b[2] = (unsigned char)(v >> 8);
    b[3] = (unsigned char)v;
}

/* One chunk: length, type, data, the CRC of type and data. */
static int png_chunk(outfile *o, const char *type, const unsigned char *data, size_t n) {
    unsigned char head[8], tail[4];
    put_be32(head, (uint32_t)n);
    memcpy(head + 4, type, 4);
    uLong crc = crc32(crc32(0L, Z_NULL, 0), head + 4, 4);
    if (n) crc = crc32(crc, data, (uInt)n);
    put_be32(tail, (uint32_t)crc);
    return outfile_write(o, head, 8) && (n == 0 || outfile_write(o, data, n)) && outfile_write(o, tail, 4);
}

/* Paeth's predictor (the PNG specification, filter type 4). */
static int paeth(int a, int b, int c) {
    int p = a + b - c, pa = abs(p - a), pb = abs(p - b), pc = abs(p - c);
    return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

/* Filters row cur (prev: the row above, zeros for the first) into out[5][1 + n], one row per
   filter type, and returns the type whose bytes, read as signed, sum smallest in magnitude
   (the specification's suggested heuristic). */
static int png_filter(const unsigned char *cur, const unsigned char *prev, size_t n, unsigned char *out) {
    long best = -1;
    int pick = 0;
    for (int t = 0; t < 5; ++t) {
        unsigned char *o = out + (size_t)t * (n + 1);
        o[0] = (unsigned char)t;
        long cost = 0;
        for (size_t i = 0; i < n; ++i) {
            int a = i >= 3 ? cur[i - 3] : 0, b = prev[i], c = i >= 3 ? prev[i - 3] : 0;
            int pred = t == 0 ? 0 : t == 1 ? a : t == 2 ? b : t == 3 ? (a + b) / 2 : paeth(a, b, c);
            unsigned char v = (unsigned char)(cur[i] - pred);
            o[1 + i] = v;
            cost += v < 128 ? v : 256 - v;
        }
        if (best < 0 || cost < best) best = cost, pick = t;
    }
    return pick;
}

hz_status film_write_png(film *f, const char *path, hz_error *err) {
    size_t row = (size_t)f->width * 3;
    enum { ZOUT = 1 << 16 };
    if (f->width > (int)((UINT32_MAX - 1) / 3)) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: cannot write PNG: %d pixels a row is too wide", path, f->width);
        return HZ_ERR_INVALID;
    }
    /* two rows (this one and the one above), the five filtered versions, deflate's output */
    unsigned char *rows = mem_calloc(2 * row, 1), *filtered = mem_alloc(5 * (row + 1)), *zout = mem_alloc(ZOUT);
    band bd = {f, -1, NULL};
    z_stream z;
    memset(&z, 0, sizeof z);
    z.zalloc = z_alloc;
    z.zfree = z_free;
    int have_z = rows && filtered && zout && band_open(&bd, f) && deflateInit(&z, 6) == Z_OK;
    if (!have_z) {
        mem_free(rows);
        mem_free(filtered);
        mem_free(zout);
        band_close(&bd);
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory writing the PNG", path);
        return HZ_ERR_NOMEM;
    }
    outfile out;
    hz_status st = outfile_open(&out, path, "PNG", err);
    if (st != HZ_OK) {
        deflateEnd(&z);
        mem_free(rows);
        mem_free(filtered);
        mem_free(zout);
        band_close(&bd);
        return st;
    }
    static const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    unsigned char ihdr[13];
    put_be32(ihdr, (uint32_t)f->width);
    put_be32(ihdr + 4, (uint32_t)f->height);
    ihdr[8] = 8;  /* bits a sample */
    ihdr[9] = 2;  /* colour type: RGB */
    ihdr[10] = 0; /* deflate */
    ihdr[11] = 0; /* adaptive filtering */
    ihdr[12] = 0; /* not interlaced */
    int ok = outfile_write(&out, signature, 8) && png_chunk(&out, "IHDR", ihdr, sizeof ihdr);
    int zfail = 0;
    for (int y = 0; ok && !zfail && y <= f->height; ++y) {
        int last = y == f->height, flush = last ? Z_FINISH : Z_NO_FLUSH;
        if (!last) {
            unsigned char *cur = rows + (size_t)(y & 1) * row, *prev = rows + (size_t)((y + 1) & 1) * row;
            for (int c = 0; c < 3; ++c) {
                const float *v = band_row(&bd, y, c);
                for (int x = 0; x < f->width; ++x) cur[(size_t)x * 3 + (size_t)c] = srgb8(v[x]);
            }
            int t = png_filter(cur, prev, row, filtered);
            z.next_in = filtered + (size_t)t * (row + 1);
            z.avail_in = (uInt)(row + 1);
        } else {
            z.next_in = Z_NULL;
            z.avail_in = 0;
        }
        /* deflate until this row is taken in (and, at the end, everything is out); each full
           buffer is one IDAT chunk */
        for (;;) {
            z.next_out = zout;
            z.avail_out = ZOUT;
            int rc = deflate(&z, flush);
            if (rc == Z_STREAM_ERROR) {
                zfail = 1;
                break;
            }
            size_t have = ZOUT - z.avail_out;
            if (have && !(ok = png_chunk(&out, "IDAT", zout, have))) break;
            if (last ? rc == Z_STREAM_END : z.avail_out != 0) break;
        }
    }
    ok = ok && !zfail && png_chunk(&out, "IEND", NULL, 0);
    deflateEnd(&z);
    mem_free(rows);
    mem_free(filtered);
    mem_free(zout);
    band_close(&bd);
    if (zfail) {
        char name[2200];
        hz_errorf(err, HZ_ERR_INTERNAL, "%s: cannot write PNG: the compressor failed", outfile_name(&out, name, sizeof name));
        outfile_abort(&out);
        return HZ_ERR_INTERNAL;
    }
    return outfile_commit(&out, err); /* fails, leaving no file, when a write failed */
}

/* Decodes one chunk whose top-left pixel is (x0, y0) from the data window's corner into the
   per-channel planes (w pixels wide). src[k] is the plane of file channel k, or NULL. */
static exr_result_t decode_chunk(exr_context_t ctx, exr_decode_pipeline_t *dec, int *have_dec,
                                 const exr_chunk_info_t *cinfo, int64_t x0, int64_t y0, int64_t w,
                                 int64_t h, const exr_attr_chlist_t *chlist, float **src) {
    exr_result_t rv;
    if (!*have_dec) {
        rv = exr_decoding_initialize(ctx, 0, cinfo, dec);
        if (rv != EXR_ERR_SUCCESS) return rv;
        *have_dec = 1;
    } else {
        rv = exr_decoding_update(ctx, 0, cinfo, dec);
        if (rv != EXR_ERR_SUCCESS) return rv;
    }
    if (x0 < 0 || y0 < 0 || cinfo->width < 0 || cinfo->height < 0 || x0 + cinfo->width > w ||
        y0 + cinfo->height > h) {
        snprintf(exr_message, sizeof exr_message, "chunk %d lies outside the data window",
                 (int)cinfo->idx);
        return EXR_ERR_CORRUPT_CHUNK;
    }
    for (int k = 0; k < dec->channel_count; ++k) {
        exr_coding_channel_info_t *ch = &dec->channels[k];
        float *plane = NULL;
        for (int j = 0; j < chlist->num_channels; ++j)
            if (src[j] && strcmp(chlist->entries[j].name.str, ch->channel_name) == 0) plane = src[j];
        if (!plane || ch->height == 0 || ch->width == 0) {
            ch->decode_to_ptr = NULL; /* not requested: skipped */
            continue;
        }
        /* separate planes, not interleaved: OpenEXRCore 3.1.5 interleaves half channels wrongly */
        ch->decode_to_ptr = (uint8_t *)(plane + y0 * w + x0);
        ch->user_data_type = ch->data_type == EXR_PIXEL_UINT ? EXR_PIXEL_UINT : EXR_PIXEL_FLOAT;
        ch->user_bytes_per_element = 4;
        ch->user_pixel_stride = 4;
        ch->user_line_stride = (int32_t)(4 * w);
    }
    rv = exr_decoding_choose_default_routines(ctx, 0, dec);
    if (rv != EXR_ERR_SUCCESS) return rv;
    return exr_decoding_run(ctx, 0, dec);
}

hz_status image_read_exr(const char *path, const char *const *names, int nnames, int *width,
                         int *height, float **pixels, hz_error *err) {
    *pixels = NULL;
    *width = *height = 0;
    if (nnames < 1) {
        hz_errorf(err, HZ_ERR_INTERNAL, "%s: reading an EXR with no channels requested", path);
        return HZ_ERR_INTERNAL;
    }
    exr_context_initializer_t init = context_init();
    /* a damaged file is an error, not something to search for salvageable chunks */
    init.flags |= EXR_CONTEXT_FLAG_DISABLE_CHUNK_RECONSTRUCTION;
    exr_context_t ctx = NULL;
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    int have_dec = 0;
    float *planes = NULL, **src = NULL;
    int *chan_of = NULL;
    hz_status st = HZ_ERR_IO;

    exr_result_t rv = exr_start_read(&ctx, path, &init);
    if (rv != EXR_ERR_SUCCESS) {
        hz_errorf(err, HZ_ERR_IO, "%s: cannot read EXR: %s", path, exr_problem(rv));
        return HZ_ERR_IO;
    }

    int nparts = 0;
    exr_storage_t storage = EXR_STORAGE_SCANLINE;
    exr_attr_box2i_t dw;
    const exr_attr_chlist_t *chlist = NULL;
    rv = exr_get_count(ctx, &nparts);
    if (rv == EXR_ERR_SUCCESS && nparts < 1) {
        hz_errorf(err, HZ_ERR_IO, "%s: cannot read EXR: the file has no image part", path);
        goto fail;
    }
    if (rv == EXR_ERR_SUCCESS) rv = exr_get_storage(ctx, 0, &storage);
    if (rv == EXR_ERR_SUCCESS) rv = exr_get_data_window(ctx, 0, &dw);
    if (rv == EXR_ERR_SUCCESS) rv = exr_get_channels(ctx, 0, &chlist);
    if (rv != EXR_ERR_SUCCESS) goto exr_fail;
    if (storage != EXR_STORAGE_SCANLINE && storage != EXR_STORAGE_TILED) {
        st = HZ_ERR_UNSUPPORTED;
        hz_errorf(err, st, "%s: deep EXR images are not supported", path);
        goto fail;
    }
    int64_t w = (int64_t)dw.max.x - dw.min.x + 1, h = (int64_t)dw.max.y - dw.min.y + 1;
    if (w < 1 || h < 1 || w > INT_MAX || h > INT_MAX ||
        (uint64_t)w * (uint64_t)h > SIZE_MAX / sizeof(float) / (size_t)nnames ||
        !chlist) {
        hz_errorf(err, HZ_ERR_IO, "%s: cannot read EXR: invalid data window", path);
        goto fail;
    }

    /* chan_of[i]: the file channel holding names[i] */
    size_t npix = (size_t)w * (size_t)h;
    chan_of = mem_alloc(sizeof *chan_of * (size_t)nnames);
    src = mem_calloc((size_t)chlist->num_channels + 1, sizeof *src);
    planes = mem_calloc(npix * (size_t)nnames, sizeof *planes);
    if (!chan_of || !src || !planes) {
        st = HZ_ERR_NOMEM;
        hz_errorf(err, st, "%s: out of memory reading a %lldx%lld EXR", path, (long long)w,
                  (long long)h);
        goto fail;
    }
    for (int i = 0; i < nnames; ++i) {
        chan_of[i] = -1;
        for (int j = 0; j < chlist->num_channels; ++j)
            if (strcmp(chlist->entries[j].name.str, names[i]) == 0) chan_of[i] = j;
        if (chan_of[i] < 0) {
            st = HZ_ERR_INVALID;
            hz_errorf(err, st, "%s: the EXR has no channel '%s'", path, names[i]);
            goto fail;
        }
        const exr_attr_chlist_entry_t *e = &chlist->entries[chan_of[i]];
        if (e->x_sampling != 1 || e->y_sampling != 1) {
            st = HZ_ERR_UNSUPPORTED;
            hz_errorf(err, st, "%s: channel '%s' is subsampled, which is not supported", path,
                      names[i]);
            goto fail;
        }
        if (!src[chan_of[i]]) src[chan_of[i]] = planes + (size_t)i * npix;
    }

    if (storage == EXR_STORAGE_SCANLINE) {
        int32_t lines = 0;
        rv = exr_get_scanlines_per_chunk(ctx, 0, &lines);
        if (rv != EXR_ERR_SUCCESS) goto exr_fail;
        if (lines < 1) lines = 1;
        for (int64_t y = dw.min.y; y <= dw.max.y; y += lines) {
            exr_chunk_info_t cinfo;
            rv = exr_read_scanline_chunk_info(ctx, 0, (int)y, &cinfo);
            if (rv == EXR_ERR_SUCCESS)
                rv = decode_chunk(ctx, &dec, &have_dec, &cinfo, (int64_t)cinfo.start_x - dw.min.x,
                                  (int64_t)cinfo.start_y - dw.min.y, w, h, chlist, src);
            if (rv != EXR_ERR_SUCCESS) goto exr_fail;
        }
    } else {
        uint32_t tw = 0, th = 0;
        exr_tile_level_mode_t level;
        exr_tile_round_mode_t round;
        rv = exr_get_tile_descriptor(ctx, 0, &tw, &th, &level, &round);
        if (rv != EXR_ERR_SUCCESS) goto exr_fail;
        if (tw == 0 || th == 0) {
            hz_errorf(err, HZ_ERR_IO, "%s: cannot read EXR: invalid tile size", path);
            goto fail;
        }
        int64_t ntx = (w + tw - 1) / tw, nty = (h + th - 1) / th;
        for (int64_t ty = 0; ty < nty; ++ty)
            for (int64_t tx = 0; tx < ntx; ++tx) {
                exr_chunk_info_t cinfo;
                rv = exr_read_tile_chunk_info(ctx, 0, (int)tx, (int)ty, 0, 0, &cinfo);
                if (rv == EXR_ERR_SUCCESS)
                    rv = decode_chunk(ctx, &dec, &have_dec, &cinfo, tx * tw, ty * th, w, h,
                                      chlist, src);
                if (rv != EXR_ERR_SUCCESS) goto exr_fail;
            }
    }
    if (have_dec) exr_decoding_destroy(ctx, &dec);
    have_dec = 0;

    float *out = mem_alloc(npix * (size_t)nnames * sizeof *out);
    if (!out) {
        st = HZ_ERR_NOMEM;
        hz_errorf(err, st, "%s: out of memory reading a %lldx%lld EXR", path, (long long)w,
                  (long long)h);
        goto fail;
    }
    for (int i = 0; i < nnames; ++i) {
        const float *p = src[chan_of[i]];
        int is_uint = chlist->entries[chan_of[i]].pixel_type == EXR_PIXEL_UINT;
        for (size_t q = 0; q < npix; ++q) {
            float v = p[q];
            if (is_uint) {
                uint32_t u;
                memcpy(&u, &p[q], sizeof u);
                v = (float)u;
            }
            out[q * (size_t)nnames + (size_t)i] = v;
        }
    }
    exr_finish(&ctx);
    mem_free(planes);
    mem_free(src);
    mem_free(chan_of);
    *pixels = out;
    *width = (int)w;
    *height = (int)h;
    return HZ_OK;

exr_fail:
    st = rv == EXR_ERR_OUT_OF_MEMORY ? HZ_ERR_NOMEM : HZ_ERR_IO;
    hz_errorf(err, st, "%s: cannot read EXR: %s", path, exr_problem(rv));
fail:
    if (have_dec) exr_decoding_destroy(ctx, &dec);
    exr_finish(&ctx);
    mem_free(planes);
    mem_free(src);
    mem_free(chan_of);
    return st;
}

hz_status image_check_exr(const char *path, hz_error *err) {
    struct stat sb;
    if (stat(path, &sb) != 0) {
        hz_errorf(err, HZ_ERR_IO, "%s: cannot read EXR: %s", path, strerror(errno));
        return HZ_ERR_IO;
    }
    if (!S_ISREG(sb.st_mode)) { /* a FIFO would block, a device holds no image */
        hz_errorf(err, HZ_ERR_INVALID, "%s: not a regular file", path);
        return HZ_ERR_INVALID;
    }
    exr_context_initializer_t init = context_init();
    init.flags |= EXR_CONTEXT_FLAG_DISABLE_CHUNK_RECONSTRUCTION;
    exr_context_t ctx = NULL;
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    int have_dec = 0;
    unsigned char *scratch = NULL;
    size_t scratch_size = 0;
    hz_status st = HZ_ERR_IO;
    exr_result_t rv = exr_start_read(&ctx, path, &init);
    if (rv != EXR_ERR_SUCCESS) {
        hz_errorf(err, HZ_ERR_IO, "%s: cannot read EXR: %s", path, exr_problem(rv));
        return HZ_ERR_IO;
    }
    int nparts = 0;
    exr_storage_t storage = EXR_STORAGE_SCANLINE;
    exr_attr_box2i_t dw;
    const exr_attr_chlist_t *chlist = NULL;
    rv = exr_get_count(ctx, &nparts);
    if (rv == EXR_ERR_SUCCESS && nparts < 1) {
        hz_errorf(err, HZ_ERR_IO, "%s: cannot read EXR: the file has no image part", path);
        goto fail;
    }
    if (rv == EXR_ERR_SUCCESS) rv = exr_get_storage(ctx, 0, &storage);
    if (rv == EXR_ERR_SUCCESS) rv = exr_get_data_window(ctx, 0, &dw);
    if (rv == EXR_ERR_SUCCESS) rv = exr_get_channels(ctx, 0, &chlist);
    if (rv != EXR_ERR_SUCCESS) goto exr_fail;
    if (storage != EXR_STORAGE_SCANLINE && storage != EXR_STORAGE_TILED) {
        st = HZ_ERR_UNSUPPORTED;
        hz_errorf(err, st, "%s: deep EXR images are not supported", path);
        goto fail;
    }
    /* an image has colour; A and the AOV layers are there as the scene asked */
    static const char *const rgb[] = {"R", "G", "B"};
    for (int i = 0; i < 3; ++i) {
        int found = 0;
        for (int j = 0; chlist && j < chlist->num_channels; ++j) found |= strcmp(chlist->entries[j].name.str, rgb[i]) == 0;
        if (!found) {
            st = HZ_ERR_INVALID;
            hz_errorf(err, st, "%s: the EXR has no channel '%s'", path, rgb[i]);
            goto fail;
        }
    }
    int64_t w = (int64_t)dw.max.x - dw.min.x + 1, h = (int64_t)dw.max.y - dw.min.y + 1;
    if (w < 1 || h < 1 || w > INT_MAX || h > INT_MAX) {
        hz_errorf(err, HZ_ERR_IO, "%s: cannot read EXR: invalid data window", path);
        goto fail;
    }
    /* every chunk of every channel decodes, into one chunk's scratch space */
    int32_t lines = 1;
    uint32_t tw = 0, th = 0;
    int64_t nchunks;
    if (storage == EXR_STORAGE_SCANLINE) {
        rv = exr_get_scanlines_per_chunk(ctx, 0, &lines);
        if (rv != EXR_ERR_SUCCESS) goto exr_fail;
        if (lines < 1) lines = 1;
        nchunks = (h + lines - 1) / lines;
    } else {
        exr_tile_level_mode_t level;
        exr_tile_round_mode_t round;
        rv = exr_get_tile_descriptor(ctx, 0, &tw, &th, &level, &round);
        if (rv != EXR_ERR_SUCCESS) goto exr_fail;
        if (tw == 0 || th == 0) {
            hz_errorf(err, HZ_ERR_IO, "%s: cannot read EXR: invalid tile size", path);
            goto fail;
        }
        nchunks = ((w + tw - 1) / tw) * ((h + th - 1) / th);
    }
    for (int64_t k = 0; k < nchunks; ++k) {
        exr_chunk_info_t cinfo;
        if (storage == EXR_STORAGE_SCANLINE)
            rv = exr_read_scanline_chunk_info(ctx, 0, (int)(dw.min.y + k * lines), &cinfo);
        else
            rv = exr_read_tile_chunk_info(ctx, 0, (int)(k % ((w + tw - 1) / tw)), (int)(k / ((w + tw - 1) / tw)), 0,
                                          0, &cinfo);
        if (rv == EXR_ERR_SUCCESS)
            rv = have_dec ? exr_decoding_update(ctx, 0, &cinfo, &dec) : exr_decoding_initialize(ctx, 0, &cinfo, &dec);
        if (rv != EXR_ERR_SUCCESS) goto exr_fail;
        have_dec = 1;
        size_t need = 0;
        for (int c = 0; c < dec.channel_count; ++c)
            need += (size_t)(dec.channels[c].width > 0 ? dec.channels[c].width : 0) *
                    (size_t)(dec.channels[c].height > 0 ? dec.channels[c].height : 0) * 4;
        if (need > scratch_size) {
            mem_free(scratch);
            scratch_size = 0;
            if (!(scratch = mem_alloc(need))) {
                st = HZ_ERR_NOMEM;
                hz_errorf(err, st, "%s: out of memory checking the EXR", path);
                goto fail;
            }
            scratch_size = need;
        }
        size_t at = 0;
        for (int c = 0; c < dec.channel_count; ++c) {
            exr_coding_channel_info_t *ch = &dec.channels[c];
            if (ch->width <= 0 || ch->height <= 0) {
                ch->decode_to_ptr = NULL;
                continue;
            }
            ch->decode_to_ptr = scratch + at;
            ch->user_data_type = ch->data_type == EXR_PIXEL_UINT ? EXR_PIXEL_UINT : EXR_PIXEL_FLOAT;
            ch->user_bytes_per_element = 4;
            ch->user_pixel_stride = 4;
            ch->user_line_stride = 4 * ch->width;
            at += (size_t)ch->width * (size_t)ch->height * 4;
        }
        rv = exr_decoding_choose_default_routines(ctx, 0, &dec);
        if (rv == EXR_ERR_SUCCESS) rv = exr_decoding_run(ctx, 0, &dec);
        if (rv != EXR_ERR_SUCCESS) goto exr_fail;
    }
    if (have_dec) exr_decoding_destroy(ctx, &dec);
    exr_finish(&ctx);
    mem_free(scratch);
    return HZ_OK;

exr_fail:
    st = rv == EXR_ERR_OUT_OF_MEMORY ? HZ_ERR_NOMEM : HZ_ERR_IO;
    hz_errorf(err, st, "%s: cannot read EXR: %s", path, exr_problem(rv));
fail:
    if (have_dec) exr_decoding_destroy(ctx, &dec);
    exr_finish(&ctx);
    mem_free(scratch);
    return st;
}

hz_status image_exr_progress(const char *path, int *spp, int *spp_target, int *complete, hz_error *err) {
    *spp = *spp_target = -1;
    *complete = 1; /* an EXR haze did not write, or wrote before it recorded this, is taken as whole */
    exr_context_initializer_t init = context_init();
    exr_context_t ctx = NULL;
    exr_result_t rv = exr_start_read(&ctx, path, &init);
    if (rv != EXR_ERR_SUCCESS) {
        hz_errorf(err, HZ_ERR_IO, "%s: cannot read EXR: %s", path, exr_problem(rv));
        return HZ_ERR_IO;
    }
    int32_t v = 0;
    if (exr_attr_get_int(ctx, 0, "haze:spp", &v) == EXR_ERR_SUCCESS) *spp = v;
    if (exr_attr_get_int(ctx, 0, "haze:spp_target", &v) == EXR_ERR_SUCCESS) *spp_target = v;
    if (exr_attr_get_int(ctx, 0, "haze:complete", &v) == EXR_ERR_SUCCESS) *complete = v != 0;
    exr_finish(&ctx);
    return HZ_OK;
}
