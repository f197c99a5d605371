/* film: per-pixel accumulation of samples (RGB from the lighting pass, A from the alpha
   pass, AOV channels), with the spread that gives standard errors and each pixel's sample
   count; and the image writers that read it.

   The sums are 32-bit floats, the spread of R, G, B and A (the sum of squared deviations
   from the pixel's mean, M2) bfloat16: 28 bytes a pixel for RGBA with its variance and
   count, 4 more per AOV channel (AOVs keep no variance). They stay precise and
   deterministic because a pixel's numbers are never updated one sample at a time: the
   worker that renders a tile's pass sums its samples in double and folds them in once
   (film_fold), at pass boundaries that depend only on the sample index (render_pass_end),
   so a pixel's sums take one rounding per pass, in the same order for any thread count, any
   stop and resume, and any split among processes. M2 merges by Chan's rule (the pass's own
   spread, plus the shift of the mean between the two), so it never subtracts two large
   sums of squares and its 8 significant bits are 8 bits of the variance itself. */
#ifndef HZ_FILM_H
#define HZ_FILM_H

#include <pthread.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "haze/haze.h"
#include "exrio.h"

#define FILM_MAX_CHANNELS 48
#define FILM_RGBA 4  /* channels 0..3 are R, G, B, A */
#define FILM_A 3     /* the A channel */
#define FILM_TILE 16 /* side of the tiles a worker folds at once (render.c's tiles), pixels */
#define FILM_LOCKS 64
#define FILM_DEEP_FIELDS 6 /* a deep bin: alpha count, R, G, B, nearest and farthest depth */
#define FILM_DEEP_MAX 64   /* most bins a pixel may have (render.deep_samples) */

typedef struct film {
    int width, height;
    int spp;                 /* the fewest samples any pixel has */
    int complete;            /* 1: the render that filled it finished (every pixel has its
                                samples or met the noise target); 0: stopped early, or not
                                rendered */
    int nchannels;           /* output channels: 4 + AOV channels */
    int nsums;               /* of those, the first nsums are summed per pixel; the rest are
                                derived (spp.Y, from count) */
    int spp_channel;         /* the channel "spp.Y", or -1 */
    int alpha;               /* 1: A is written (render.alpha); 0: A is kept, as zeros, but
                                the EXR holds no A channel */
    char names[FILM_MAX_CHANNELS][32]; /* EXR channel names: "R", "G", "B", "A", "albedo.R", ... */
    float *sum;              /* width·height·nsums: sums of sample values */
    uint16_t *m2;            /* width·height·4: R, G, B and A's sums of squared deviations
                                from the pixel's mean, Σ(x − mean)², bfloat16 (film_bf16) */
    uint32_t *count;         /* width·height: samples of each pixel */
    /* deep (render.deep): per pixel up to `deep` bins of depth along the camera ray, each
       [alpha events, R, G, B, nearest, farthest] (FILM_DEEP_FIELDS floats: the count of
       samples whose alpha pass ended opaque there, the colour of samples whose lighting
       pass first collided there, the span of those events), in depth order, disjoint;
       deep_bg the colour of samples that met nothing (behind everything) */
    int deep;                /* bins per pixel (render.deep_samples); 0: no deep image */
    float *deep_bins;        /* width·height·deep·FILM_DEEP_FIELDS */
    uint32_t *deep_n;        /* width·height: bins in use */
    float *deep_bg;          /* width·height·3 */
    pthread_mutex_t locks[FILM_LOCKS]; /* a tile's pixels change under lock (tile mod FILM_LOCKS),
                                          so a preview written while workers render reads each
                                          tile as of a pass boundary */
} film;

/* Bytes a pixel of the film holds for nsums summed channels. */
static inline size_t film_pixel_bytes(int nsums) {
    return (size_t)nsums * sizeof(float) + FILM_RGBA * sizeof(uint16_t) + sizeof(uint32_t);
}

/* bfloat16 (the top 16 bits of a float, rounded to nearest even) of a non-negative value,
   and back; what does not fit a float becomes infinity. */
static inline uint16_t film_bf16(double v) {
    float x = (float)v;
    uint32_t b;
    memcpy(&b, &x, 4);
    if ((b & 0x7f800000u) == 0x7f800000u) return (uint16_t)((b >> 16) | ((b & 0xffffu) ? 0x40u : 0)); /* inf, NaN */
    b += 0x7fffu + ((b >> 16) & 1u);
    return (uint16_t)(b >> 16);
}
static inline double film_from_bf16(uint16_t h) {
    uint32_t b = (uint32_t)h << 16;
    float x;
    memcpy(&x, &b, 4);
    return x;
}

/* Allocates a zeroed film with the RGBA channels and the AOVs in the aovs bitmask; alpha is
   1 (set it to 0 for a scene without an alpha pass). */
hz_status film_create(film **out, int width, int height, unsigned aovs, hz_error *err);
/* The same with nlayers more RGB layers summed after the AOVs, channels "LAYER.R", ".G",
   ".B" (light groups: "lightgroup_NAME"). */
hz_status film_create_layers(film **out, int width, int height, unsigned aovs, const char *const *layers, int nlayers,
                             hz_error *err);
void film_free(film *f);
/* Zeroes every sum and count (spp 0, not complete). */
void film_reset(film *f);
/* Sets every pixel's count, and spp, to n (for tests and images built by hand). */
void film_set_samples(film *f, uint32_t n);

/* Samples accumulated in pixel p = y·width + x. */
static inline uint32_t film_samples(const film *f, size_t p) { return f->count[p]; }
/* Value of output channel c at pixel p: the mean of a summed channel (0 without samples),
   the sample count for spp.Y. */
static inline double film_value(const film *f, size_t p, int c) {
    uint32_t n = f->count[p];
    if (c >= f->nsums) return (double)n;
    return n > 0 ? (double)f->sum[p * (size_t)f->nsums + (size_t)c] / n : 0.0;
}
/* Mean of channel c at pixel (x, y). */
static inline double film_mean(const film *f, int x, int y, int c) {
    return film_value(f, (size_t)y * (size_t)f->width + (size_t)x, c);
}
/* Finds a channel by name, -1 when absent. */
int film_channel(const film *f, const char *name);

/* The lock of the tile holding pixel (x, y). */
static inline pthread_mutex_t *film_lock(film *f, int x, int y) {
    int tiles_x = (f->width + FILM_TILE - 1) / FILM_TILE;
    return &f->locks[((y / FILM_TILE) * tiles_x + x / FILM_TILE) % FILM_LOCKS];
}
/* Adds one pass of pixel p: n samples whose sums (double, in sample order) are sum[nsums]
   and whose sums of squares are sq[4] (R, G, B, A). One rounding per stored number. The
   caller holds the pixel's tile lock. */
void film_fold(film *f, size_t p, const double *sum, const double *sq, uint32_t n);
/* Variance of the mean of channel c (R, G, B or A) at pixel p: the sample variance over the
   samples, M2 / ((n − 1)·n); 0 below two samples. */
double film_var_of_mean(const film *f, size_t p, int c);
/* Sets channel c's spread at pixel p from a sum of squares (an older checkpoint's): M2 =
   sq − sum²/n, from the pixel's sum and count, which must be in place. */
void film_set_sumsq(film *f, size_t p, int c, double sq);
/* Channel c's sum of squares at pixel p, M2 + sum²/n (to sum films rendered apart). */
double film_sumsq(const film *f, size_t p, int c);

/* The fewest samples of any pixel, each tile read under its lock (safe while workers render). */
uint32_t film_fewest(film *f);

/* Noise target (adaptive sampling): whether pixel p has at least min_spp samples and the
   relative standard error of its mean is at most target. The error is the RMS over R, G and
   B of each channel's standard error, over the mean of the three means (both 0: converged);
   with alpha also A's standard error, which must be at most target (A lies in [0, 1]).
   A pure function of the pixel's sums and count. */
int film_converged(const film *f, size_t p, double target, uint32_t min_spp);

/* Deep output (render.deep). Allocates the film's bins, zeroed, counted against the memory
   limit as the rest of the film. */
hz_status film_add_deep(film *f, int bins, hz_error *err);
/* Adds an event spanning depths [z0, z1] with sums v[4] (alpha count, R, G, B) to the bins
   (double, *n of them, at most max, FILM_DEEP_FIELDS each): into the bins it overlaps, all
   merged with it into one, or as a bin of its own; then, while there are more than max, the
   two neighbours with the smallest gap between them (the nearest pair on a tie) merge. A
   pure function of the bins and the event, so a pixel's bins depend on its samples in
   order only. */
void film_deep_insert(double *bins, uint32_t *n, int max, double z0, double z1, const double v[4]);
/* Folds a pass's bins (double, n of them) and background colour into pixel p's, one
   rounding per float as film_fold. The caller holds the pixel's tile lock. */
void film_deep_fold(film *f, size_t p, const double *bins, uint32_t n, const double bg[3]);
/* Pixel p's deep samples, front to back: at most deep + 1 of [A, R, G, B, Z, ZBack], each
   sample's alpha and premultiplied colour such that compositing them front to back gives the
   flat pixel: for bin k with alpha count a_k and colour sum S_k among n samples, and T_k
   the share of samples whose alpha did not end before it, alpha (a_k/n)/T_k and colour
   S_k/(n·T_k); colour behind full opacity joins the last bin still visible, and the
   background colour is a last transparent sample at FLT_MAX. Returns the count. */
int film_deep_samples(const film *f, size_t p, float (*out)[6]);

/* Adds src's sums, spreads and counts to dst's (the same size and channels), the spreads by
   Chan's rule. Under a split where every pixel has all its samples in one film, x + 0 == x
   keeps it bitwise (a pixel with no samples on one side takes the other's M2 as it is). */
void film_add(film *dst, const film *src);

/* Image output (image_io.c). meta_* go into the EXR header. */
typedef struct image_meta {
    const char *scene;       /* scene file name */
    unsigned long long seed;
    int spp;                 /* samples per pixel reached (the fewest of any pixel) */
    double render_seconds;
    int spp_target;          /* samples per pixel asked for; 0: not recorded */
    int stopped;             /* 1: the render stopped early (haze:complete 0) */
    int exr_type;            /* EXRIO_FLOAT, EXRIO_HALF: colour channels as float or half (depth, counts
                                and spp stay float) */
    int compression;         /* EXRIO_ZIP, ... */
    double noise_target;     /* render.noise_target, 0 when off (haze:noise_target) */
} image_meta;

/* Writes the deep image: deep scanlines of A, B, G, R, Z and ZBack (float, uncompressed),
   film_deep_samples per pixel, as every output is written. Not while workers render. */
hz_status film_write_deep_exr(const film *f, const image_meta *m, const char *path, hz_error *err);
/* Writes every channel (but A when f->alpha is 0) as scanlines through OpenEXRCore, with
   chromaticities (Rec.709 primaries, D65 white), as outfile.h writes every output: never a
   partial file at path. Safe while workers render (each tile read under its lock). */
hz_status film_write_exr(film *f, const image_meta *m, const char *path, hz_error *err);
/* Opaque sRGB 8-bit RGB preview PNG, clamped (alpha lives in the EXR), encoded a row at a
   time with zlib (a few rows of memory at any size); also through a temporary name, and
   safe while workers render. */
hz_status film_write_png(film *f, const char *path, hz_error *err);
#endif
