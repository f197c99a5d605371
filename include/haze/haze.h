/* haze public C API: load a scene, render it, write images, read statistics. */
#ifndef HAZE_HAZE_H
#define HAZE_HAZE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HZ_VERSION_STRING "0.1.0"

/* Status codes returned by every fallible call. */
typedef enum hz_status {
    HZ_OK = 0,
    HZ_ERR_PARSE,       /* JSON syntax error (message has line:column) */
    HZ_ERR_INVALID,     /* a value of the wrong type, out of range, unknown key */
    HZ_ERR_IO,          /* a file could not be read or written */
    HZ_ERR_NOMEM,       /* allocation failed */
    HZ_ERR_UNSUPPORTED, /* valid per SCENE_FORMAT.md but not implemented yet */
    HZ_ERR_INTERNAL     /* a bug: an invariant failed */
} hz_status;

/* A failed call explains itself here: one line, naming the file and the place. */
typedef struct hz_error {
    hz_status code;
    char message[1024];
} hz_error;

const char *hz_status_name(hz_status s);

typedef struct hz_scene hz_scene;

/* Options that override the scene's render block (negative / NULL = keep the scene's). */
typedef struct hz_overrides {
    int spp;            /* samples per pixel, >0 to override */
    int threads;        /* >=0 to override (0 = all cores); -1 keeps the scene's */
    int64_t seed;       /* >=0 to override */
    int width, height;  /* >0 to override */
    const char *output; /* EXR path */
} hz_overrides;

void hz_overrides_init(hz_overrides *o);

/* Loads and validates a scene file, then builds its aggregates. */
hz_status hz_scene_load(const char *path, const hz_overrides *ov, hz_scene **out, hz_error *err);
void hz_scene_free(hz_scene *s);

/* Render statistics; counters are exact sums of per-thread counters. */
typedef struct hz_stats {
    uint64_t camera_rays;         /* primary rays of the lighting pass */
    uint64_t alpha_rays;          /* primary rays of the alpha pass */
    uint64_t shadow_rays;
    uint64_t indirect_rays;
    uint64_t density_evaluations; /* calls of one volume's density(p) */
    uint64_t segments;            /* majorant segments walked */
    uint64_t real_collisions;
    uint64_t null_collisions;
    uint64_t nonfinite_samples;   /* dropped sample values */
    double build_seconds;         /* aggregate builds */
    double render_seconds;        /* rendering only */
    double samples_per_second;    /* pixel samples per second of render time */
    int spp;                      /* samples per pixel rendered */
    int threads;                  /* render threads used */
    int width, height;            /* image size */
    uint64_t seed;                /* base seed */
} hz_stats;

/* Progress: called about ten times a second from the thread that called hz_render, never
   from a worker; done and total count pixel samples of the frame (the alpha pass runs with
   each sample, so it is not counted apart); done never decreases within one render. */
typedef void (*hz_progress_fn)(void *user, uint64_t done, uint64_t total, double seconds);

/* Renders the loaded scene into its film; progress may be NULL. */
hz_status hz_render(hz_scene *s, hz_progress_fn progress, void *user, hz_stats *stats, hz_error *err);

/* Writes the film: EXR (RGBA + AOVs, metadata) to a temporary name then renames it. */
hz_status hz_write_exr(const hz_scene *s, const char *path, hz_error *err);
/* Writes an sRGB, clamped 8-bit PNG preview. */
hz_status hz_write_png(const hz_scene *s, const char *path, hz_error *err);

/* Scene facts as a JSON string (caller frees with free()). */
char *hz_scene_info_json(const hz_scene *s, int pretty);
/* Human-readable summary (caller frees). */
char *hz_scene_info_text(const hz_scene *s);

const char *hz_scene_output(const hz_scene *s);

/* Warnings recorded while loading (for example NaN voxels set to 0), one line each. */
int hz_scene_warning_count(const hz_scene *s);
const char *hz_scene_warning(const hz_scene *s, int i);

/* The rendered film: size, and per pixel the mean of channels R, G, B, A and the variance of
   that mean (sample variance / spp), so callers can test within standard errors. */
int hz_film_width(const hz_scene *s);
int hz_film_height(const hz_scene *s);
void hz_film_pixel(const hz_scene *s, int x, int y, double mean[4], double var_of_mean[4]);

#ifdef __cplusplus
}
#endif
#endif
