/* checkpoint: saves the film of a render stopped early (its sums, spreads and the samples
   of every pixel) with what is needed to load the same scene again and write the
   same files, and puts them back so that the render goes on with exactly the samples that
   are missing.

   File layout (native little-endian numbers):
     "HZCKPT1\n"
     u64 n, then n bytes of JSON: format ("haze-checkpoint-4"), byte_order, scene (absolute
       path), scene_given (as the first run was given it), scene_fnv1a (of the scene file's
       bytes), output (absolute), width, height, spp, seed, channels (the summed ones),
       spp_reached, render_seconds, png (bool), stats (absolute path or null), compression
       ("zlib"), deep_samples (0: no deep image), and frame (the frame that filled the
       scene's frame patterns; absent when none did)
     the payload, the values u32 count[width·height], f32 sum[width·height·channels],
       bf16 m2[width·height·4] (the film's spreads, 2 bytes each), and with deep_samples
       D > 0 (render.deep) u32
       deep_n[width·height], f32 deep_bins[width·height·D·6], f32 deep_bg[width·height·3],
       one after the other, cut into blocks of at most 4 MiB; each
       block is u32 raw bytes, u32 stored bytes, then its bytes shuffled into four planes
       (every value's first byte, then every second byte, ...: the exponents and counts then
       compress) and deflated (zlib, level 1)
     u64 FNV-1a of every byte before it
   Format 3 (before the spread was bfloat16) stored f32 sums of squares, sumsq[width·height·4],
   where format 4 has m2; it still reads, each converted to M2 = sumsq − sum²/n
   (film_set_sumsq: the variance as that film had it, rounded to bfloat16). Formats 1 and 2
   (before the film was float) stored u32 counts and raw f64 sums and sums of squares; they
   still read, their doubles rounded to float and converted the same way. Format 1, written
   before png, stats and scene_given were kept, reads as no PNG, no statistics and the
   absolute scene path. A checkpoint is written as every output file is (outfile.h), so one on disk is
   always whole. */
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <jansson.h>
#include <zlib.h>

#include "film.h"
#include "mem.h"
#include "outfile.h"
#include "scene.h"

#define CKPT_MAGIC "HZCKPT1\n"
#define CKPT_FORMAT "haze-checkpoint-4"
#define CKPT_FORMAT_3 "haze-checkpoint-3" /* f32 sums of squares: still read */
#define CKPT_FORMAT_2 "haze-checkpoint-2" /* raw doubles: still read */
#define CKPT_FORMAT_1 "haze-checkpoint-1" /* raw doubles, without png, stats and scene_given: still read */
#define CKPT_BLOCK ((size_t)1 << 22)      /* payload bytes per compressed block */

struct hz_checkpoint {
    char *path;
    FILE *file;       /* positioned at the payload */
    json_t *header;
    uint64_t hash;    /* FNV-1a of the magic, the length and the header */
    char *scene, *output;                  /* absolute (point into header) */
    const char *scene_given, *stats;       /* as given; stats NULL when none (into header) */
    int png;                               /* the run wrote a PNG preview */
    int version;                           /* 1, 2 (doubles), 3 (compressed floats) or 4 (bfloat16
                                              spreads) */
    int width, height, spp, nchannels, spp_reached;
    long long seed;
    double render_seconds;
    int frame;                             /* its scene's frame, or -1 */
};

static const uint64_t fnv_basis = 1469598103934665603ull;

static uint64_t fnv1a(uint64_t h, const void *data, size_t n) {
    const unsigned char *p = data;
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
    return h;
}

static int little_endian(void) {
    const uint16_t one = 1;
    unsigned char b;
    memcpy(&b, &one, 1);
    return b == 1;
}

/* FNV-1a of a file's bytes; 0 on success. */
static int hash_file(const char *path, uint64_t *out) {
    FILE *f = fopen(path, "rb");
    if (!f) return -1;
    uint64_t h = fnv_basis;
    unsigned char buf[65536];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0) h = fnv1a(h, buf, n);
    int bad = ferror(f);
    fclose(f);
    *out = h;
    return bad ? -1 : 0;
}

/* path made absolute against the working folder; caller frees. */
static char *absolute(const char *path) {
    if (path[0] == '/') return mem_strdup(path);
    char cwd[4096];
    if (!getcwd(cwd, sizeof cwd)) return NULL;
    size_t a = strlen(cwd), b = strlen(path);
    char *out = mem_alloc(a + b + 2);
    if (!out) return NULL;
    memcpy(out, cwd, a);
    out[a] = '/';
    memcpy(out + a + 1, path, b + 1);
    return out;
}

static int put(outfile *o, uint64_t *h, const void *data, size_t n) {
    *h = fnv1a(*h, data, n);
    return outfile_write(o, data, n);
}

/* The payload: arrays of 4-byte values (and the 2-byte spreads, a whole number of 4-byte
   words), one after the other. */
typedef struct segment {
    unsigned char *p;
    size_t bytes;
} segment;

/* The film's segments; with sumsq (format 3) that array in place of the spreads. */
static int film_segments(const film *f, segment seg[6], float *sumsq) {
    size_t npix = (size_t)f->width * (size_t)f->height;
    seg[0] = (segment){(unsigned char *)f->count, npix * sizeof *f->count};
    seg[1] = (segment){(unsigned char *)f->sum, npix * (size_t)f->nsums * sizeof *f->sum};
    seg[2] = sumsq ? (segment){(unsigned char *)sumsq, npix * FILM_RGBA * sizeof *sumsq}
                   : (segment){(unsigned char *)f->m2, npix * FILM_RGBA * sizeof *f->m2};
    if (!f->deep) return 3;
    seg[3] = (segment){(unsigned char *)f->deep_n, npix * sizeof *f->deep_n};
    seg[4] = (segment){(unsigned char *)f->deep_bins, npix * (size_t)f->deep * FILM_DEEP_FIELDS * sizeof *f->deep_bins};
    seg[5] = (segment){(unsigned char *)f->deep_bg, npix * 3 * sizeof *f->deep_bg};
    return 6;
}

/* Copies n bytes between the segments, from byte `at` of their concatenation, and buf. */
static void segments_copy(const segment *seg, int nseg, size_t at, unsigned char *buf, size_t n, int to_buf) {
    for (int i = 0; i < nseg && n > 0; ++i) {
        if (at >= seg[i].bytes) {
            at -= seg[i].bytes;
            continue;
        }
        size_t k = seg[i].bytes - at < n ? seg[i].bytes - at : n;
        if (to_buf) memcpy(buf, seg[i].p + at, k);
        else memcpy(seg[i].p + at, buf, k);
        buf += k;
        n -= k;
        at = 0;
    }
}

/* Byte planes of n bytes of 4-byte values (n a multiple of 4), and back. */
static void shuffle(const unsigned char *in, unsigned char *out, size_t n) {
    size_t m = n / 4;
    for (size_t i = 0; i < m; ++i)
        for (int b = 0; b < 4; ++b) out[(size_t)b * m + i] = in[i * 4 + (size_t)b];
}
static void unshuffle(const unsigned char *in, unsigned char *out, size_t n) {
    size_t m = n / 4;
    for (size_t i = 0; i < m; ++i)
        for (int b = 0; b < 4; ++b) out[i * 4 + (size_t)b] = in[(size_t)b * m + i];
}

/* Writes the payload as compressed blocks; 0 on failure (out of memory, a write). */
static int put_payload(outfile *o, uint64_t *h, const segment *seg, int nseg, int *nomem) {
    size_t total = 0;
    for (int i = 0; i < nseg; ++i) total += seg[i].bytes;
    uLong bound = compressBound((uLong)CKPT_BLOCK);
    unsigned char *raw = mem_alloc(CKPT_BLOCK), *planes = mem_alloc(CKPT_BLOCK), *packed = mem_alloc(bound);
    int ok = raw && planes && packed;
    *nomem = !ok;
    for (size_t at = 0; ok && at < total; at += CKPT_BLOCK) {
        size_t n = total - at < CKPT_BLOCK ? total - at : CKPT_BLOCK;
        segments_copy(seg, nseg, at, raw, n, 1);
        shuffle(raw, planes, n);
        uLongf len = bound;
        if (compress2(packed, &len, planes, (uLong)n, 1) != Z_OK) {
            ok = 0;
            *nomem = 1;
            break;
        }
        uint32_t sizes[2] = {(uint32_t)n, (uint32_t)len};
        ok = put(o, h, sizes, sizeof sizes) && put(o, h, packed, (size_t)len);
    }
    mem_free(raw);
    mem_free(planes);
    mem_free(packed);
    return ok;
}

static hz_status write_checkpoint(const hz_scene *s, const char *path, const hz_checkpoint_extra *extra,
                                  hz_error *err);

/* Both run on the scene's memory account (its context's). */
hz_status hz_checkpoint_write(const hz_scene *s, const char *path, const hz_checkpoint_extra *extra,
                              hz_error *err) {
    mem_account *prev = mem_enter(s->account);
    hz_status st = write_checkpoint(s, path, extra, err);
    mem_enter(prev);
    return st;
}

static hz_status resume_checkpoint(hz_scene *s, const hz_checkpoint *ck, hz_error *err);

hz_status hz_checkpoint_resume(hz_scene *s, const hz_checkpoint *ck, hz_error *err) {
    mem_account *prev = mem_enter(s->account);
    hz_status st = resume_checkpoint(s, ck, err);
    mem_enter(prev);
    return st;
}

static hz_status write_checkpoint(const hz_scene *s, const char *path, const hz_checkpoint_extra *extra,
                                  hz_error *err) {
    const film *f = s->film;
    uint64_t scene_hash = 0;
    if (hash_file(s->path, &scene_hash) != 0) {
        hz_errorf(err, HZ_ERR_IO, "%s: cannot read the scene to write checkpoint %s: %s", s->path, path,
                  strerror(errno));
        return HZ_ERR_IO;
    }
    char *scene = absolute(s->path), *output = absolute(s->render.output);
    char *stats = extra && extra->stats ? absolute(extra->stats) : NULL;
    json_t *names = json_array();
    for (int c = 0; names && c < f->nsums; ++c) json_array_append_new(names, json_string(f->names[c]));
    char hash_hex[17];
    snprintf(hash_hex, sizeof hash_hex, "%016llx", (unsigned long long)scene_hash);
    int ok = scene && output && names && (!extra || !extra->stats || stats);
    json_t *hdr = ok ? json_pack("{s:s, s:s, s:s, s:s, s:s, s:s, s:i, s:i, s:i, s:I, s:o, s:i, s:f, s:b, s:o, s:s, s:i}",
                                 "format", CKPT_FORMAT, "byte_order", "little", "scene", scene, "scene_given",
                                 s->given_path ? s->given_path : s->path, "scene_fnv1a", hash_hex, "output",
                                 output, "width", f->width, "height", f->height, "spp", s->render.spp, "seed",
                                 (json_int_t)s->render.seed, "channels", names, "spp_reached", f->spp,
                                 "render_seconds", s->last_render_seconds, "png", extra && extra->png,
                                 "stats", stats ? json_string(stats) : json_null(), "compression", "zlib",
                                 "deep_samples", f->deep)
                     : NULL;
    if (!hdr && !ok) json_decref(names);
    if (hdr && s->frame >= 0 && json_object_set_new(hdr, "frame", json_integer(s->frame)) != 0) {
        json_decref(hdr);
        hdr = NULL;
    }
    char *text = hdr ? json_dumps(hdr, JSON_COMPACT | JSON_PRESERVE_ORDER) : NULL;
    json_decref(hdr);
    mem_free(scene);
    mem_free(output);
    mem_free(stats);
    if (!text) {
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory writing the checkpoint", path);
        return HZ_ERR_NOMEM;
    }
    outfile out;
    hz_status st = outfile_open(&out, path, "checkpoint", err);
    if (st != HZ_OK) {
        free(text); /* jansson's */
        return st;
    }
    uint64_t h = fnv_basis, n = strlen(text);
    ok = put(&out, &h, CKPT_MAGIC, 8) && put(&out, &h, &n, 8) && put(&out, &h, text, (size_t)n);
    free(text);
    segment seg[6];
    int nseg = film_segments(f, seg, NULL), nomem = 0;
    ok = ok && put_payload(&out, &h, seg, nseg, &nomem);
    if (!ok && nomem) {
        outfile_abort(&out);
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory writing the checkpoint", path);
        return HZ_ERR_NOMEM;
    }
    uint64_t final = h;
    if (ok) outfile_write(&out, &final, 8);
    return outfile_commit(&out, err); /* fails, leaving no file, when any write failed */
}

void hz_checkpoint_close(hz_checkpoint *ck) {
    if (!ck) return;
    if (ck->file) fclose(ck->file);
    json_decref(ck->header);
    mem_free(ck->path);
    mem_free(ck);
}

static hz_status bad_ckpt(hz_checkpoint *ck, const char *path, hz_error *err, const char *why) {
    hz_errorf(err, HZ_ERR_INVALID, "%s: not a usable haze checkpoint: %s", path, why);
    hz_checkpoint_close(ck);
    return HZ_ERR_INVALID;
}

hz_status hz_checkpoint_open(const char *path, hz_checkpoint **out, const char **scene_path, hz_overrides *ov,
                             hz_error *err) {
    *out = NULL;
    hz_checkpoint *ck = mem_calloc(1, sizeof *ck);
    if (!ck || !(ck->path = mem_strdup(path))) {
        mem_free(ck);
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory reading the checkpoint", path);
        return HZ_ERR_NOMEM;
    }
    ck->file = fopen(path, "rb");
    if (!ck->file) {
        hz_errorf(err, HZ_ERR_IO, "%s: cannot read the checkpoint: %s", path, strerror(errno));
        hz_checkpoint_close(ck);
        return HZ_ERR_IO;
    }
    char magic[8];
    uint64_t n = 0;
    if (fread(magic, 1, 8, ck->file) != 8 || memcmp(magic, CKPT_MAGIC, 8) != 0)
        return bad_ckpt(ck, path, err, "it does not start with the checkpoint signature");
    if (fread(&n, 8, 1, ck->file) != 1 || n == 0 || n > (1u << 20))
        return bad_ckpt(ck, path, err, "truncated or damaged header");
    char *text = mem_alloc((size_t)n + 1);
    if (!text) return bad_ckpt(ck, path, err, "out of memory");
    if (fread(text, 1, (size_t)n, ck->file) != (size_t)n) {
        mem_free(text);
        return bad_ckpt(ck, path, err, "truncated header");
    }
    text[n] = 0;
    ck->hash = fnv1a(fnv1a(fnv1a(fnv_basis, CKPT_MAGIC, 8), &n, 8), text, (size_t)n);
    json_error_t je;
    ck->header = json_loadb(text, (size_t)n, 0, &je);
    mem_free(text);
    const char *format = NULL, *order = NULL;
    json_t *chans = NULL;
    json_int_t seed = 0;
    if (!ck->header || json_unpack(ck->header, "{s:s}", "format", &format) != 0)
        return bad_ckpt(ck, path, err, "damaged header");
    int v1 = strcmp(format, CKPT_FORMAT_1) == 0;
    ck->version = v1                                 ? 1
                  : strcmp(format, CKPT_FORMAT_2) == 0 ? 2
                  : strcmp(format, CKPT_FORMAT_3) == 0 ? 3
                  : strcmp(format, CKPT_FORMAT) == 0   ? 4
                                                       : 0;
    if (!ck->version) {
        hz_errorf(err, HZ_ERR_UNSUPPORTED,
                  "%s: a checkpoint of format \"%.64s\", which this haze does not read (it reads %s, %s, %s and %s)",
                  path, format, CKPT_FORMAT_1, CKPT_FORMAT_2, CKPT_FORMAT_3, CKPT_FORMAT);
        hz_checkpoint_close(ck);
        return HZ_ERR_UNSUPPORTED;
    }
    const char *compression = NULL;
    if (ck->version >= 3 && (json_unpack(ck->header, "{s:s}", "compression", &compression) != 0 ||
                             strcmp(compression, "zlib") != 0))
        return bad_ckpt(ck, path, err, "damaged header (unknown compression)");
    json_t *stats = NULL;
    int png = 0;
    if (json_unpack(ck->header, "{s:s, s:s, s:s, s:i, s:i, s:i, s:I, s:o, s:i, s:F}", "byte_order", &order,
                    "scene", &ck->scene, "output", &ck->output, "width", &ck->width, "height", &ck->height,
                    "spp", &ck->spp, "seed", &seed, "channels", &chans, "spp_reached", &ck->spp_reached,
                    "render_seconds", &ck->render_seconds) != 0 ||
        !json_is_array(chans) ||
        (!v1 && (json_unpack(ck->header, "{s:s, s:b, s:o}", "scene_given", &ck->scene_given, "png", &png, "stats",
                             &stats) != 0 ||
                 !(json_is_null(stats) || json_is_string(stats)))))
        return bad_ckpt(ck, path, err, "damaged header");
    ck->png = png;
    ck->stats = json_is_string(stats) ? json_string_value(stats) : NULL;
    if (!ck->scene_given) ck->scene_given = ck->scene;
    if (strcmp(order, "little") != 0 || !little_endian())
        return bad_ckpt(ck, path, err, "written on a machine of another byte order");
    ck->seed = (long long)seed;
    ck->nchannels = (int)json_array_size(chans);
    if (ck->width < 1 || ck->height < 1 || ck->spp < 1 || ck->seed < 0 || ck->nchannels < 4 ||
        ck->nchannels > FILM_MAX_CHANNELS)
        return bad_ckpt(ck, path, err, "damaged header");
    json_t *frame = json_object_get(ck->header, "frame");
    if (frame && (!json_is_integer(frame) || json_integer_value(frame) < 0 ||
                  json_integer_value(frame) > HZ_MAX_FRAME))
        return bad_ckpt(ck, path, err, "damaged header");
    *scene_path = ck->scene;
    ck->frame = frame ? (int)json_integer_value(frame) : -1;
    ov->size = sizeof *ov;
    ov->output = ck->output;
    ov->spp = ck->spp;
    ov->seed = ck->seed;
    ov->width = ck->width;
    ov->height = ck->height;
    *out = ck;
    return HZ_OK;
}

static int get(FILE *f, uint64_t *h, void *data, size_t n) {
    if (fread(data, 1, n, f) != n) return 0;
    *h = fnv1a(*h, data, n);
    return 1;
}

enum { PAYLOAD_OK = 0, PAYLOAD_TRUNCATED, PAYLOAD_DAMAGED, PAYLOAD_NOMEM };

/* Format 3: the compressed blocks, into the segments. */
static int get_blocks(FILE *file, uint64_t *h, const segment *seg, int nseg) {
    size_t total = 0;
    for (int i = 0; i < nseg; ++i) total += seg[i].bytes;
    uLong bound = compressBound((uLong)CKPT_BLOCK);
    unsigned char *raw = mem_alloc(CKPT_BLOCK), *planes = mem_alloc(CKPT_BLOCK), *packed = mem_alloc(bound);
    int rc = raw && planes && packed ? PAYLOAD_OK : PAYLOAD_NOMEM;
    for (size_t at = 0; rc == PAYLOAD_OK && at < total;) {
        uint32_t sizes[2];
        size_t want = total - at < CKPT_BLOCK ? total - at : CKPT_BLOCK;
        if (!get(file, h, sizes, sizeof sizes)) {
            rc = PAYLOAD_TRUNCATED;
        } else if (sizes[0] != want || sizes[1] > bound) {
            rc = PAYLOAD_DAMAGED;
        } else if (!get(file, h, packed, sizes[1])) {
            rc = PAYLOAD_TRUNCATED;
        } else {
            uLongf len = (uLongf)want;
            if (uncompress(planes, &len, packed, sizes[1]) != Z_OK || len != want) {
                rc = PAYLOAD_DAMAGED;
            } else {
                unshuffle(planes, raw, want);
                segments_copy(seg, nseg, at, raw, want, 0);
                at += want;
            }
        }
    }
    mem_free(raw);
    mem_free(planes);
    mem_free(packed);
    return rc;
}

/* Formats 1 and 2: n raw doubles, rounded into floats (out NULL: dropped). */
static int get_doubles(FILE *file, uint64_t *h, float *out, size_t n) {
    double buf[1024];
    for (size_t at = 0; at < n; at += 1024) {
        size_t k = n - at < 1024 ? n - at : 1024;
        if (!get(file, h, buf, k * sizeof *buf)) return PAYLOAD_TRUNCATED;
        for (size_t i = 0; out && i < k; ++i) out[at + i] = (float)buf[i];
    }
    return PAYLOAD_OK;
}

/* After a payload that did not decode: the rest of the file, hashed but for its last 8
   bytes, which must be that hash. 1 when they are (the file is as written, but not as this
   haze reads it). */
static int rest_checks_out(FILE *file, uint64_t h) {
    unsigned char last[8], buf[65536];
    size_t have = 0, n;
    while ((n = fread(buf, 1, sizeof buf, file)) > 0) {
        /* the 8 bytes held back so far are not the end: hash them, hold the newest 8 */
        unsigned char all[8 + sizeof buf];
        memcpy(all, last, have);
        memcpy(all + have, buf, n);
        size_t total = have + n, keep = total < 8 ? total : 8;
        h = fnv1a(h, all, total - keep);
        memcpy(last, all + total - keep, keep);
        have = keep;
    }
    uint64_t want;
    if (have != 8) return 0;
    memcpy(&want, last, 8);
    return want == h;
}

static hz_status resume_checkpoint(hz_scene *s, const hz_checkpoint *ck, hz_error *err) {
    film *f = s->film;
    const char *path = ck->path;
    json_t *chans = json_object_get(ck->header, "channels");
    json_t *deep = json_object_get(ck->header, "deep_samples");
    int ck_deep = json_is_integer(deep) ? (int)json_integer_value(deep) : 0;
    int same = f->width == ck->width && f->height == ck->height && f->nsums == ck->nchannels &&
               s->render.seed == (uint64_t)ck->seed && f->deep == ck_deep;
    for (int c = 0; same && c < f->nsums; ++c) {
        const char *name = json_string_value(json_array_get(chans, (size_t)c));
        same = name && strcmp(name, f->names[c]) == 0;
    }
    if (!same) {
        hz_errorf(err, HZ_ERR_INVALID,
                  "%s: the checkpoint's frame (%dx%d, %d channels, seed %lld, %d deep bins) is not the scene's "
                  "(%dx%d, %d channels, seed %lld, %d deep bins)",
                  path, ck->width, ck->height, ck->nchannels, ck->seed, ck_deep, f->width, f->height, f->nsums,
                  (long long)s->render.seed, f->deep);
        return HZ_ERR_INVALID;
    }
    uint64_t scene_hash = 0;
    char hex[17];
    if (hash_file(s->path, &scene_hash) != 0) {
        hz_errorf(err, HZ_ERR_IO, "%s: cannot read the scene: %s", s->path, strerror(errno));
        return HZ_ERR_IO;
    }
    snprintf(hex, sizeof hex, "%016llx", (unsigned long long)scene_hash);
    const char *want = json_string_value(json_object_get(ck->header, "scene_fnv1a"));
    if (!want || strcmp(want, hex) != 0) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: the scene %s changed since the checkpoint was written: render it afresh",
                  path, s->path);
        return HZ_ERR_INVALID;
    }
    size_t npix = (size_t)f->width * (size_t)f->height;
    uint64_t h = ck->hash, final = 0;
    int rc;
    /* formats before 4 hold sums of squares, read aside and converted once counts and sums
       are in */
    float *sumsq = ck->version < 4 ? mem_alloc(npix * FILM_RGBA * sizeof *sumsq) : NULL;
    if (ck->version < 4 && !sumsq) {
        rc = PAYLOAD_NOMEM;
    } else if (ck->version >= 3) {
        segment seg[6];
        int nseg = film_segments(f, seg, sumsq);
        rc = get_blocks(ck->file, &h, seg, nseg);
    } else {
        rc = get(ck->file, &h, f->count, npix * sizeof *f->count) ? PAYLOAD_OK : PAYLOAD_TRUNCATED;
        if (rc == PAYLOAD_OK) rc = get_doubles(ck->file, &h, f->sum, npix * (size_t)f->nsums);
        if (rc == PAYLOAD_OK) rc = get_doubles(ck->file, &h, sumsq, npix * FILM_RGBA);
    }
    if (rc == PAYLOAD_OK && sumsq)
        for (size_t p = 0; p < npix; ++p)
            for (int c = 0; c < FILM_RGBA; ++c) film_set_sumsq(f, p, c, sumsq[p * FILM_RGBA + (size_t)c]);
    mem_free(sumsq);
    const char *why = NULL;
    char extra;
    if (rc == PAYLOAD_NOMEM) {
        film_reset(f);
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory reading the checkpoint", path);
        return HZ_ERR_NOMEM;
    }
    if (rc == PAYLOAD_TRUNCATED) why = "truncated";
    else if (rc == PAYLOAD_DAMAGED)
        why = rest_checks_out(ck->file, h) ? "its data does not decode (damaged)" : "its checksum does not match (damaged)";
    else if (fread(&final, 8, 1, ck->file) != 1) why = "truncated";
    else if (final != h || fread(&extra, 1, 1, ck->file) != 0) why = "its checksum does not match (damaged)";
    if (why) {
        film_reset(f);
        hz_errorf(err, HZ_ERR_INVALID, "%s: not a usable haze checkpoint: %s", path, why);
        return HZ_ERR_INVALID;
    }
    uint32_t fewest = UINT32_MAX, most = 0;
    for (size_t p = 0; p < npix; ++p) {
        if (f->count[p] < fewest) fewest = f->count[p];
        if (f->count[p] > most) most = f->count[p];
    }
    if (most > (uint32_t)s->render.spp) {
        film_reset(f);
        hz_errorf(err, HZ_ERR_INVALID, "%s: pixels of the checkpoint have %u samples, more than the %d asked for",
                  path, most, s->render.spp);
        return HZ_ERR_INVALID;
    }
    char *given = mem_strdup(ck->scene_given);
    if (!given) {
        film_reset(f);
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory reading the checkpoint", path);
        return HZ_ERR_NOMEM;
    }
    mem_free(s->given_path);
    s->given_path = given;
    f->spp = (int)fewest;
    f->complete = 0;
    s->film_resumed = 1;
    s->resumed_seconds = ck->render_seconds;
    return HZ_OK;
}

int hz_checkpoint_frame(const hz_checkpoint *ck) { return ck ? ck->frame : -1; }

void hz_checkpoint_extra_of(const hz_checkpoint *ck, hz_checkpoint_extra *extra) {
    extra->png = ck->png;
    extra->stats = ck->stats;
}
