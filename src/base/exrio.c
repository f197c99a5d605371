/* exrio: OpenEXR files through OpenEXRCore without printing: reading float channels back
   (environment maps, tests), checking that a file decodes, a render's progress from its
   haze attributes, and the compressions the library in use can write. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <openexr.h>

#include "error.h"
#include "exrio.h"
#include "mem.h"

/* OpenEXRCore reports details through a callback (by default it prints them); the library
   must not print, so the first message of the current call is kept here, per thread. */
static _Thread_local char exr_message[512];

static void capture_error(exr_const_context_t ctxt, exr_result_t code, const char *msg) {
    (void)ctxt;
    if (exr_message[0]) return; /* the first message is the specific one; later ones cascade */
    snprintf(exr_message, sizeof exr_message, "%s",
             msg && msg[0] ? msg : exr_get_default_error_message(code));
}

const char *exrio_problem(exr_result_t rv) {
    return exr_message[0] ? exr_message : exr_get_default_error_message(rv);
}

exr_context_initializer_t exrio_context_init(void) {
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = capture_error;
    exr_message[0] = '\0';
    return init;
}

const char *const exrio_compression_names[EXRIO_COMPRESSIONS] = {
    "zip", "none", "rle", "zips", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab",
};

int exrio_compression_available(int compression, char version[32]) {
    int maj = 0, min = 0, patch = 0;
    const char *extra = NULL;
    exr_get_library_version(&maj, &min, &patch, &extra);
    snprintf(version, 32, "%d.%d.%d", maj, min, patch);
    if (compression != EXRIO_DWAA && compression != EXRIO_DWAB) return 1;
    return maj > 3 || (maj == 3 && (min > 1 || (min == 1 && patch >= 10)));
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

hz_status exrio_read(const char *path, const char *const *names, int nnames, int *width,
                         int *height, float **pixels, hz_error *err) {
    *pixels = NULL;
    *width = *height = 0;
    if (nnames < 1) {
        hz_errorf(err, HZ_ERR_INTERNAL, "%s: reading an EXR with no channels requested", path);
        return HZ_ERR_INTERNAL;
    }
    exr_context_initializer_t init = exrio_context_init();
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
        hz_errorf(err, HZ_ERR_IO, "%s: cannot read EXR: %s", path, exrio_problem(rv));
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
    hz_errorf(err, st, "%s: cannot read EXR: %s", path, exrio_problem(rv));
fail:
    if (have_dec) exr_decoding_destroy(ctx, &dec);
    exr_finish(&ctx);
    mem_free(planes);
    mem_free(src);
    mem_free(chan_of);
    return st;
}

hz_status exrio_check(const char *path, hz_error *err) {
    struct stat sb;
    if (stat(path, &sb) != 0) {
        hz_errorf(err, HZ_ERR_IO, "%s: cannot read EXR: %s", path, strerror(errno));
        return HZ_ERR_IO;
    }
    if (!S_ISREG(sb.st_mode)) { /* a FIFO would block, a device holds no image */
        hz_errorf(err, HZ_ERR_INVALID, "%s: not a regular file", path);
        return HZ_ERR_INVALID;
    }
    exr_context_initializer_t init = exrio_context_init();
    init.flags |= EXR_CONTEXT_FLAG_DISABLE_CHUNK_RECONSTRUCTION;
    exr_context_t ctx = NULL;
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    int have_dec = 0;
    unsigned char *scratch = NULL;
    size_t scratch_size = 0;
    hz_status st = HZ_ERR_IO;
    exr_result_t rv = exr_start_read(&ctx, path, &init);
    if (rv != EXR_ERR_SUCCESS) {
        hz_errorf(err, HZ_ERR_IO, "%s: cannot read EXR: %s", path, exrio_problem(rv));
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
    hz_errorf(err, st, "%s: cannot read EXR: %s", path, exrio_problem(rv));
fail:
    if (have_dec) exr_decoding_destroy(ctx, &dec);
    exr_finish(&ctx);
    mem_free(scratch);
    return st;
}

hz_status exrio_progress(const char *path, int *spp, int *spp_target, int *complete, hz_error *err) {
    *spp = *spp_target = -1;
    *complete = 1; /* an EXR haze did not write, or wrote before it recorded this, is taken as whole */
    exr_context_initializer_t init = exrio_context_init();
    exr_context_t ctx = NULL;
    exr_result_t rv = exr_start_read(&ctx, path, &init);
    if (rv != EXR_ERR_SUCCESS) {
        hz_errorf(err, HZ_ERR_IO, "%s: cannot read EXR: %s", path, exrio_problem(rv));
        return HZ_ERR_IO;
    }
    int32_t v = 0;
    if (exr_attr_get_int(ctx, 0, "haze:spp", &v) == EXR_ERR_SUCCESS) *spp = v;
    if (exr_attr_get_int(ctx, 0, "haze:spp_target", &v) == EXR_ERR_SUCCESS) *spp_target = v;
    if (exr_attr_get_int(ctx, 0, "haze:complete", &v) == EXR_ERR_SUCCESS) *complete = v != 0;
    exr_finish(&ctx);
    return HZ_OK;
}
