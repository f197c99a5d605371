/* test_image_io: film channels, EXR write/read round trips with metadata, PNG sRGB output,
   and errors for missing folders and damaged files. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <sys/stat.h>

#include <OpenEXR/openexr.h> /* the test target does not get the OpenEXR include folder */
#include <stb/stb_image.h>

#include "film.h"
#include "scene.h"
#include "testlib.h"

static int file_exists(const char *path) {
    struct stat st;
    return stat(path, &st) == 0;
}

/* Whether a temporary of the file at path (path + ".tmp-PID", see outfile.h) is left. */
static int temporary_left(const char *path) {
    char dir[1024], base[512];
    const char *slash = strrchr(path, '/');
    snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
    snprintf(base, sizeof base, "%s.tmp", slash + 1);
    DIR *d = opendir(dir);
    int left = 0;
    for (struct dirent *e; d && (e = readdir(d));) left |= strncmp(e->d_name, base, strlen(base)) == 0;
    if (d) closedir(d);
    return left;
}

static char *read_all(const char *path, long *len) {
    FILE *fp = fopen(path, "rb");
    if (!fp) return NULL;
    fseek(fp, 0, SEEK_END);
    *len = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    char *buf = malloc((size_t)*len + 1);
    if (buf && fread(buf, 1, (size_t)*len, fp) != (size_t)*len) {
        free(buf);
        buf = NULL;
    }
    fclose(fp);
    return buf;
}

static void write_bytes(const char *path, const void *data, size_t n) {
    FILE *fp = fopen(path, "wb");
    if (!fp) { perror(path); exit(1); }
    if (n) fwrite(data, 1, n, fp);
    fclose(fp);
}

static double known_sum(int x, int y, int c) {
    return 0.1 * x + 0.37 * y + 1.7 * c - 0.25 + (c == 3 ? 1.0 / 3.0 : 0.0);
}

static void test_film_channels(void) {
    film *f = NULL;
    hz_error err;
    CHECK(film_create(&f, 7, 5, AOV_ALBEDO | AOV_DEPTH, &err) == HZ_OK, "%s", err.message);
    if (!f) return;
    static const char *want[] = {"R", "G", "B", "A", "albedo.R", "albedo.G", "albedo.B", "depth.Z"};
    CHECK(f->nchannels == 8, "nchannels %d", f->nchannels);
    for (int c = 0; c < 8 && c < f->nchannels; ++c) {
        CHECK(strcmp(f->names[c], want[c]) == 0, "channel %d is '%s'", c, f->names[c]);
        CHECK(film_channel(f, want[c]) == c, "film_channel(%s)", want[c]);
    }
    CHECK(film_channel(f, "emission.R") == -1, "absent channel");
    CHECK(f->spp == 0 && f->width == 7 && f->height == 5, "fields");
    int zero = 1;
    for (size_t i = 0; i < (size_t)7 * 5 * 8; ++i) zero &= f->sum[i] == 0.0;
    for (size_t i = 0; i < (size_t)7 * 5 * 4; ++i) zero &= f->m2[i] == 0;
    CHECK(zero, "film is zeroed");
    CHECK(film_mean(f, 3, 2, 0) == 0.0, "mean with spp 0");
    film_free(f);

    unsigned all = AOV_ALBEDO | AOV_DEPTH | AOV_EMISSION | AOV_DIRECT | AOV_INDIRECT |
                   AOV_DENSITY_EVALS;
    CHECK(film_create(&f, 2, 2, all, &err) == HZ_OK, "%s", err.message);
    if (f) {
        CHECK(f->nchannels == 18, "all AOVs: %d channels", f->nchannels);
        CHECK(film_channel(f, "depth.Z") == 7, "depth.Z");
        CHECK(film_channel(f, "emission.B") == 10, "emission.B");
        CHECK(film_channel(f, "direct.R") == 11, "direct.R");
        CHECK(film_channel(f, "indirect.G") == 15, "indirect.G");
        CHECK(film_channel(f, "density_evals.Y") == 17, "density_evals.Y");
        film_free(f);
    }
    f = NULL;
    CHECK(film_create(&f, 0, 5, 0, &err) != HZ_OK && !f, "zero width rejected");
    CHECK(film_create(&f, 1 << 30, 1 << 30, all, &err) == HZ_ERR_NOMEM && !f,
          "huge film: %s", err.message);
    film_free(NULL);
}

static void test_exr_roundtrip(void) {
    film *f = NULL;
    hz_error err;
    if (film_create(&f, 7, 5, AOV_ALBEDO | AOV_DEPTH, &err) != HZ_OK) {
        CHECK(0, "%s", err.message);
        return;
    }
    film_set_samples(f, 4);
    for (int y = 0; y < 5; ++y)
        for (int x = 0; x < 7; ++x)
            for (int c = 0; c < f->nchannels; ++c)
                f->sum[((size_t)y * 7 + x) * f->nsums + c] = (float)known_sum(x, y, c);

    const char *path = HZ_BUILD_DIR "/test_image_io_rt.exr";
    remove(path);
    image_meta m = {.scene = "scenes/smoke.json", .seed = 18446744073709551615ull, .spp = 4, .render_seconds = 1.25};
    CHECK(film_write_exr(f, &m, path, &err) == HZ_OK, "%s", err.message);
    CHECK(file_exists(path), "EXR written");
    CHECK(!temporary_left(path), "no temporary file left");

    /* every channel, in film order */
    const char *names[FILM_MAX_CHANNELS];
    for (int c = 0; c < f->nchannels; ++c) names[c] = f->names[c];
    int w = 0, h = 0;
    float *px = NULL;
    CHECK(exrio_read(path, names, f->nchannels, &w, &h, &px, &err) == HZ_OK, "%s", err.message);
    CHECK(w == 7 && h == 5, "size %dx%d", w, h);
    if (px && w == 7 && h == 5) {
        int bad = 0;
        for (int y = 0; y < 5; ++y)
            for (int x = 0; x < 7; ++x)
                for (int c = 0; c < f->nchannels; ++c) {
                    float want = (float)((double)(float)known_sum(x, y, c) / 4);
                    float got = px[((size_t)y * 7 + x) * f->nchannels + c];
                    if (got != want && bad++ < 5)
                        CHECK(got == want, "(%d,%d) %s: %.9g != %.9g", x, y, names[c], got, want);
                }
        CHECK(bad == 0, "%d values differ", bad);
    }
    free(px);

    /* a subset in another order, and a repeated channel */
    const char *some[] = {"depth.Z", "R", "albedo.G", "R"};
    px = NULL;
    CHECK(exrio_read(path, some, 4, &w, &h, &px, &err) == HZ_OK, "%s", err.message);
    if (px) {
        CHECK(px[(2 * 7 + 3) * 4 + 0] == (float)(known_sum(3, 2, 7) / 4), "depth.Z");
        CHECK(px[(2 * 7 + 3) * 4 + 1] == (float)(known_sum(3, 2, 0) / 4), "R");
        CHECK(px[(2 * 7 + 3) * 4 + 2] == (float)(known_sum(3, 2, 5) / 4), "albedo.G");
        CHECK(px[(2 * 7 + 3) * 4 + 3] == (float)(known_sum(3, 2, 0) / 4), "R again");
    }
    free(px);

    /* a missing channel names the channel and the file */
    const char *missing[] = {"R", "emission.R"};
    px = NULL;
    hz_status st = exrio_read(path, missing, 2, &w, &h, &px, &err);
    CHECK(st == HZ_ERR_INVALID, "missing channel: %s", hz_status_name(st));
    CHECK(strstr(err.message, "emission.R") && strstr(err.message, path), "%s", err.message);
    CHECK(px == NULL, "no pixels on error");

    /* the header: channels sorted and float, ZIP, metadata */
    exr_context_t ctx = NULL;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    CHECK(exr_start_read(&ctx, path, &init) == EXR_ERR_SUCCESS, "reopen");
    if (ctx) {
        const exr_attr_chlist_t *cl = NULL;
        CHECK(exr_get_channels(ctx, 0, &cl) == EXR_ERR_SUCCESS && cl, "channels");
        if (cl) {
            CHECK(cl->num_channels == 8, "%d channels", cl->num_channels);
            for (int i = 0; i < cl->num_channels; ++i) {
                CHECK(cl->entries[i].pixel_type == EXR_PIXEL_FLOAT, "%s is float",
                      cl->entries[i].name.str);
                if (i > 0)
                    CHECK(strcmp(cl->entries[i - 1].name.str, cl->entries[i].name.str) < 0,
                          "sorted: %s, %s", cl->entries[i - 1].name.str, cl->entries[i].name.str);
            }
        }
        exr_compression_t comp = EXR_COMPRESSION_NONE;
        CHECK(exr_get_compression(ctx, 0, &comp) == EXR_ERR_SUCCESS && comp == EXR_COMPRESSION_ZIP,
              "ZIP");
        exr_storage_t sto = EXR_STORAGE_TILED;
        CHECK(exr_get_storage(ctx, 0, &sto) == EXR_ERR_SUCCESS && sto == EXR_STORAGE_SCANLINE,
              "scanline");
        const exr_attribute_t *a = NULL;
        CHECK(exr_get_attribute_by_name(ctx, 0, "haze:scene", &a) == EXR_ERR_SUCCESS && a &&
                  a->type == EXR_ATTR_STRING,
              "haze:scene present");
        int32_t len = 0;
        const char *s = NULL;
        CHECK(exr_attr_get_string(ctx, 0, "haze:scene", &len, &s) == EXR_ERR_SUCCESS && s &&
                  strcmp(s, "scenes/smoke.json") == 0,
              "haze:scene = %s", s ? s : "(null)");
        s = NULL;
        CHECK(exr_attr_get_string(ctx, 0, "haze:seed", &len, &s) == EXR_ERR_SUCCESS && s &&
                  strcmp(s, "18446744073709551615") == 0,
              "haze:seed = %s", s ? s : "(null)");
        s = NULL;
        CHECK(exr_attr_get_string(ctx, 0, "software", &len, &s) == EXR_ERR_SUCCESS && s &&
                  strcmp(s, "haze " HZ_VERSION_STRING) == 0,
              "software = %s", s ? s : "(null)");
        int32_t spp = 0;
        CHECK(exr_attr_get_int(ctx, 0, "haze:spp", &spp) == EXR_ERR_SUCCESS && spp == 4,
              "haze:spp = %d", spp);
        double secs = 0;
        CHECK(exr_attr_get_double(ctx, 0, "haze:render_seconds", &secs) == EXR_ERR_SUCCESS &&
                  secs == 1.25,
              "haze:render_seconds = %g", secs);
        exr_finish(&ctx);
    }

    /* overwriting an existing file works (rename replaces it) */
    f->sum[0] = 8.0;
    CHECK(film_write_exr(f, &m, path, &err) == HZ_OK, "overwrite: %s", err.message);
    const char *r[] = {"R"};
    px = NULL;
    CHECK(exrio_read(path, r, 1, &w, &h, &px, &err) == HZ_OK && px && px[0] == 2.0f,
          "overwritten value");
    free(px);

    /* spp 0 writes zeros; a NULL meta writes no haze attributes */
    film_set_samples(f, 0);
    const char *path0 = HZ_BUILD_DIR "/test_image_io_spp0.exr";
    CHECK(film_write_exr(f, NULL, path0, &err) == HZ_OK, "%s", err.message);
    px = NULL;
    CHECK(exrio_read(path0, names, f->nchannels, &w, &h, &px, &err) == HZ_OK, "%s",
          err.message);
    if (px) {
        int nz = 0;
        for (int i = 0; i < 7 * 5 * 8; ++i) nz += px[i] != 0.0f;
        CHECK(nz == 0, "spp 0: %d nonzero values", nz);
    }
    free(px);
    remove(path0);

    /* a folder that does not exist: HZ_ERR_IO naming the path, and no file at all */
    const char *bad = HZ_BUILD_DIR "/no_such_dir_for_image_io/out.exr";
    film_set_samples(f, 4);
    st = film_write_exr(f, &m, bad, &err);
    CHECK(st == HZ_ERR_IO, "missing folder: %s", hz_status_name(st));
    CHECK(strstr(err.message, bad) && strstr(err.message, "does not exist"), "%s", err.message);
    CHECK(strchr(err.message, '\n') == NULL, "one line");
    CHECK(!file_exists(bad) && !file_exists(HZ_BUILD_DIR "/no_such_dir_for_image_io"), "no file left");
    film_free(f);
}

/* Damaged files give an error, never a crash. */
static void test_exr_damaged(void) {
    const char *path = HZ_BUILD_DIR "/test_image_io_rt.exr";
    const char *cut = HZ_BUILD_DIR "/test_image_io_cut.exr";
    const char *names[] = {"R", "G", "B", "A"};
    long len = 0;
    char *data = read_all(path, &len);
    CHECK(data && len > 100, "read back the EXR bytes");
    if (!data) return;
    long cuts[] = {0, 4, 8, 40, len / 3, len / 2, len - 200, len - 16, len - 1};
    for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; ++i) {
        if (cuts[i] < 0 || cuts[i] >= len) continue;
        write_bytes(cut, data, (size_t)cuts[i]);
        hz_error err;
        err.message[0] = '\0';
        int w, h;
        float *px = NULL;
        hz_status st = exrio_read(cut, names, 4, &w, &h, &px, &err);
        CHECK(st == HZ_ERR_IO, "truncated to %ld of %ld bytes: %s (%s)", cuts[i], len,
              hz_status_name(st), err.message);
        CHECK(st == HZ_OK || (px == NULL && err.message[0] && strstr(err.message, cut)),
              "error message: %s", err.message);
        free(px);
    }

    /* chunk data overwritten with garbage, the header kept */
    srand(12345);
    for (int trial = 0; trial < 8; ++trial) {
        char *copy = malloc((size_t)len);
        memcpy(copy, data, (size_t)len);
        long from = len / 2 - 50 + trial * 7;
        for (long k = from; k < len; ++k) copy[k] = (char)(rand() & 0xff);
        write_bytes(cut, copy, (size_t)len);
        free(copy);
        hz_error err;
        int w, h;
        float *px = NULL;
        hz_status st = exrio_read(cut, names, 4, &w, &h, &px, &err);
        CHECK(st != HZ_OK || px != NULL, "garbage chunks %d: no crash", trial);
        free(px);
    }
    free(data);

    /* garbage, an EXR magic number followed by garbage, an empty file, no file */
    unsigned char junk[4096];
    for (size_t i = 0; i < sizeof junk; ++i) junk[i] = (unsigned char)(rand() & 0xff);
    const char *gpath = HZ_BUILD_DIR "/test_image_io_garbage.exr";
    for (int v = 0; v < 3; ++v) {
        if (v == 1) { junk[0] = 0x76; junk[1] = 0x2f; junk[2] = 0x31; junk[3] = 0x01; }
        if (v == 2) { junk[4] = 2; junk[5] = 0; junk[6] = 0; junk[7] = 0; }
        write_bytes(gpath, junk, sizeof junk);
        hz_error err;
        int w, h;
        float *px = NULL;
        hz_status st = exrio_read(gpath, names, 4, &w, &h, &px, &err);
        CHECK(st == HZ_ERR_IO, "garbage %d: %s (%s)", v, hz_status_name(st), err.message);
        CHECK(px == NULL, "no pixels");
        free(px);
    }
    write_bytes(gpath, junk, 0);
    hz_error err;
    int w, h;
    float *px = NULL;
    CHECK(exrio_read(gpath, names, 4, &w, &h, &px, &err) == HZ_ERR_IO, "empty file");
    CHECK(exrio_read(HZ_BUILD_DIR "/no_such_file.exr", names, 4, &w, &h, &px, &err) ==
              HZ_ERR_IO,
          "no file");
    CHECK(strstr(err.message, "no_such_file.exr") != NULL, "%s", err.message);
    remove(gpath);
    remove(cut);
}

/* float to half bits, for values that are exactly representable normal halves (or 0) */
static uint16_t half_bits(float v) {
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    if ((u & 0x7fffffffu) == 0) return (uint16_t)(u >> 16);
    uint32_t sign = (u >> 16) & 0x8000u;
    int32_t e = (int32_t)((u >> 23) & 0xff) - 127 + 15;
    return (uint16_t)(sign | ((uint32_t)e << 10) | ((u >> 13) & 0x3ffu));
}

/* Writes an image with OpenEXRCore directly: channels "B", "G", "R" as half and "Z" as float,
   data window corner (x0, y0), scanline or 4x4 tiles. */
static int write_core_exr(const char *path, exr_storage_t storage, exr_compression_t comp, int w,
                          int h, int x0, int y0, const uint16_t *rgb_half, const float *z) {
    exr_context_t ctx = NULL;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    int part = 0;
    if (exr_start_write(&ctx, path, EXR_WRITE_FILE_DIRECTLY, &init)) return 0;
    exr_result_t rv = exr_add_part(ctx, NULL, storage, &part);
    if (!rv) rv = exr_initialize_required_attr_simple(ctx, part, w, h, comp);
    exr_attr_box2i_t dw;
    dw.min.x = x0;
    dw.min.y = y0;
    dw.max.x = x0 + w - 1;
    dw.max.y = y0 + h - 1;
    if (!rv) rv = exr_set_data_window(ctx, part, &dw);
    if (!rv && storage == EXR_STORAGE_TILED)
        rv = exr_set_tile_descriptor(ctx, part, 4, 4, EXR_TILE_ONE_LEVEL, EXR_TILE_ROUND_DOWN);
    const char *cn[] = {"R", "G", "B"};
    for (int c = 0; !rv && c < 3; ++c)
        rv = exr_add_channel(ctx, part, cn[c], EXR_PIXEL_HALF, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
    if (!rv) rv = exr_add_channel(ctx, part, "Z", EXR_PIXEL_FLOAT, EXR_PERCEPTUALLY_LINEAR, 1, 1);
    if (!rv) rv = exr_write_header(ctx);
    exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
    int first = 1;
    int32_t lines = 1;
    if (!rv && storage == EXR_STORAGE_SCANLINE) rv = exr_get_scanlines_per_chunk(ctx, part, &lines);
    int ntx = storage == EXR_STORAGE_TILED ? (w + 3) / 4 : 1;
    int nty = storage == EXR_STORAGE_TILED ? (h + 3) / 4 : (h + lines - 1) / lines;
    for (int ty = 0; !rv && ty < nty; ++ty)
        for (int tx = 0; !rv && tx < ntx; ++tx) {
            exr_chunk_info_t ci;
            int px0, py0;
            if (storage == EXR_STORAGE_TILED) {
                rv = exr_write_tile_chunk_info(ctx, part, tx, ty, 0, 0, &ci);
                px0 = tx * 4;
                py0 = ty * 4;
            } else {
                rv = exr_write_scanline_chunk_info(ctx, part, y0 + ty * lines, &ci);
                px0 = 0;
                py0 = ty * lines;
            }
            if (rv) break;
            rv = first ? exr_encoding_initialize(ctx, part, &ci, &enc)
                       : exr_encoding_update(ctx, part, &ci, &enc);
            if (rv) break;
            for (int k = 0; k < enc.channel_count; ++k) {
                exr_coding_channel_info_t *ch = &enc.channels[k];
                size_t off = (size_t)py0 * w + px0;
                if (strcmp(ch->channel_name, "Z") == 0) {
                    ch->encode_from_ptr = (const uint8_t *)(z + off);
                    ch->user_pixel_stride = 4;
                    ch->user_line_stride = 4 * w;
                } else {
                    int c = ch->channel_name[0] == 'R' ? 0 : ch->channel_name[0] == 'G' ? 1 : 2;
                    ch->encode_from_ptr = (const uint8_t *)(rgb_half + (size_t)c * w * h + off);
                    ch->user_pixel_stride = 2;
                    ch->user_line_stride = 2 * w;
                }
            }
            if (first) rv = exr_encoding_choose_default_routines(ctx, part, &enc);
            first = 0;
            if (!rv) rv = exr_encoding_run(ctx, part, &enc);
        }
    if (!first) exr_encoding_destroy(ctx, &enc);
    exr_result_t frv = exr_finish(&ctx);
    return rv == EXR_ERR_SUCCESS && frv == EXR_ERR_SUCCESS;
}

/* Half channels, tiles, and data windows off the origin read back exactly. */
static void test_exr_read_half_tiled(void) {
    enum { W = 11, H = 9 };
    uint16_t *rgb = malloc(sizeof *rgb * 3 * W * H);
    float *z = malloc(sizeof *z * W * H);
    float (*want)[3] = malloc(sizeof *want * W * H);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            size_t i = (size_t)y * W + x;
            for (int c = 0; c < 3; ++c) {
                want[i][c] = (float)(x + 16 * y + 200 * c) / 8.0f - 20.0f;
                rgb[(size_t)c * W * H + i] = half_bits(want[i][c]);
            }
            z[i] = 0.1f * (float)x + 3.3f * (float)y;
        }
    struct { exr_storage_t s; exr_compression_t c; const char *what; } cases[] = {
        {EXR_STORAGE_SCANLINE, EXR_COMPRESSION_NONE, "scanline none"},
        {EXR_STORAGE_SCANLINE, EXR_COMPRESSION_ZIP, "scanline zip"},
        {EXR_STORAGE_SCANLINE, EXR_COMPRESSION_PIZ, "scanline piz"},
        {EXR_STORAGE_TILED, EXR_COMPRESSION_NONE, "tiled none"},
        {EXR_STORAGE_TILED, EXR_COMPRESSION_ZIPS, "tiled zips"},
    };
    const char *path = HZ_BUILD_DIR "/test_image_io_half.exr";
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        int ok = write_core_exr(path, cases[k].s, cases[k].c, W, H, -3, 5, rgb, z);
        CHECK(ok, "%s: wrote the test file", cases[k].what);
        if (!ok) continue;
        const char *names[] = {"R", "G", "B", "Z"};
        int w = 0, h = 0;
        float *px = NULL;
        hz_error err;
        CHECK(exrio_read(path, names, 4, &w, &h, &px, &err) == HZ_OK, "%s: %s",
              cases[k].what, err.message);
        CHECK(w == W && h == H, "%s: size %dx%d", cases[k].what, w, h);
        if (!px || w != W || h != H) { free(px); continue; }
        int bad = 0;
        for (int i = 0; i < W * H; ++i) {
            for (int c = 0; c < 3; ++c) bad += px[i * 4 + c] != want[i][c];
            bad += px[i * 4 + 3] != z[i];
        }
        CHECK(bad == 0, "%s: %d values differ (e.g. pixel 1: %g %g %g %g)", cases[k].what, bad,
              px[4], px[5], px[6], px[7]);
        free(px);
    }
    remove(path);
    free(rgb);
    free(z);
    free(want);
}

static void test_png(void) {
    film *f = NULL;
    hz_error err;
    if (film_create(&f, 3, 2, 0, &err) != HZ_OK) {
        CHECK(0, "%s", err.message);
        return;
    }
    film_set_samples(f, 4);
    /* (linear mean, expected 8-bit sRGB) */
    static const double lin[6][3] = {{0.5, 0.0, 1.5},     {0.002, 1.0, -0.5}, {0.0031308, 0.18, 0.9},
                                     {0.25, 0.75, 0.001}, {2.0, 0.04, 0.01},  {0.5, 0.5, 0.5}};
    static const int want[6][3] = {{188, 0, 255}, {7, 255, 0},  {10, 118, 243},
                                   {137, 225, 3}, {255, 56, 25}, {188, 188, 188}};
    for (int i = 0; i < 6; ++i) {
        for (int c = 0; c < 3; ++c) f->sum[i * 4 + c] = lin[i][c] * 4;
        f->sum[i * 4 + 3] = 4.0 * (i % 2);
    }
    f->sum[1 * 4 + 2] = NAN;
    const char *path = HZ_BUILD_DIR "/test_image_io.png";
    remove(path);
    CHECK(film_write_png(f, path, &err) == HZ_OK, "%s", err.message);
    CHECK(!temporary_left(path), "no temporary file left");
    int w = 0, h = 0, comp = 0;
    unsigned char *img = stbi_load(path, &w, &h, &comp, 0);
    CHECK(img != NULL, "stbi_load");
    if (img) {
        CHECK(w == 3 && h == 2 && comp == 3, "%dx%d, %d components", w, h, comp);
        for (int i = 0; i < 6 && comp == 3; ++i)
            for (int c = 0; c < 3; ++c)
                CHECK(img[i * 3 + c] == want[i][c], "pixel %d channel %d: %d != %d", i, c,
                      img[i * 3 + c], want[i][c]);
        stbi_image_free(img);
    }
    const char *bad = HZ_BUILD_DIR "/no_such_dir_for_image_io/out.png";
    hz_status st = film_write_png(f, bad, &err);
    CHECK(st == HZ_ERR_IO, "missing folder: %s", hz_status_name(st));
    CHECK(strstr(err.message, bad) && strstr(err.message, "does not exist"), "%s", err.message);
    CHECK(!file_exists(bad), "no file");
    film_free(f);
    remove(path);
}

int main(void) {
    test_film_channels();
    test_exr_roundtrip();
    test_exr_damaged();
    test_exr_read_half_tiled();
    test_png();
    remove(HZ_BUILD_DIR "/test_image_io_rt.exr");
    return tl_finish("test_image_io");
}
