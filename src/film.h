/* film: per-pixel accumulation of samples (RGB from the lighting pass, A from the alpha
   pass, AOV channels), with the sums of squares that give standard errors. */
#ifndef HZ_FILM_H
#define HZ_FILM_H

#include "haze/haze.h"

#define FILM_MAX_CHANNELS 24
#define FILM_RGBA 4 /* channels 0..3 are R, G, B, A */

typedef struct film {
    int width, height;
    int spp;                 /* samples per pixel accumulated */
    int nchannels;           /* 4 + AOV channels */
    char names[FILM_MAX_CHANNELS][32]; /* EXR channel names: "R", "G", "B", "A", "albedo.R", ... */
    double *sum;             /* width·height·nchannels */
    double *sumsq;           /* width·height·4: R, G, B, A */
} film;

/* Allocates a zeroed film with the RGBA channels and the AOVs in the aovs bitmask. */
hz_status film_create(film **out, int width, int height, unsigned aovs, hz_error *err);
void film_free(film *f);
/* Mean of channel c at pixel (x, y). */
static inline double film_mean(const film *f, int x, int y, int c) {
    return f->spp > 0 ? f->sum[((size_t)y * f->width + x) * f->nchannels + c] / f->spp : 0.0;
}
/* Finds a channel by name, -1 when absent. */
int film_channel(const film *f, const char *name);

/* Image output (image_io.c). meta_* go into the EXR header. */
typedef struct image_meta {
    const char *scene;       /* scene file name */
    unsigned long long seed;
    int spp;
    double render_seconds;
} image_meta;

/* Writes every channel as 32-bit float scanlines through OpenEXRCore, to path + ".tmp"
   then rename(); never leaves a partial file at path. */
hz_status film_write_exr(const film *f, const image_meta *m, const char *path, hz_error *err);
/* Opaque sRGB 8-bit RGB preview PNG through stb_image_write, clamped (alpha lives in the
   EXR); also through a temporary name. */
hz_status film_write_png(const film *f, const char *path, hz_error *err);
/* Reads back an EXR's channels (for tests and environment maps): allocates *pixels as
   width·height·nchannels floats in the order of names[]; missing channels are an error. */
hz_status image_read_exr(const char *path, const char *const *names, int nnames, int *width,
                         int *height, float **pixels, hz_error *err);

#endif
