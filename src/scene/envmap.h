/* envmap: equirectangular environment maps with importance sampling by luminance·solid angle. */
#ifndef HZ_ENVMAP_H
#define HZ_ENVMAP_H

#include "haze/haze.h"
#include "vec.h"
#include "xform.h"

/* Texel (i, j) covers u in [i/w, (i+1)/w), v in [j/h, (j+1)/h) of the mapping in
   docs/scene-format.md: u = ½ + atan2(d.x, −d.z)/2π, v = acos(d.y)/π (light space; row 0 is the
   top, +Y). Radiance is constant over a texel (nearest lookup), and sampling picks a texel
   with probability ∝ luminance·solid angle, then a direction uniformly in its solid angle,
   so sampling, env_pdf and env_eval agree exactly: a texel's solid-angle pdf is
   (its probability) / (its solid angle). Texels without radiance have pdf exactly 0; every
   texel with radiance keeps a floor of probability (1e-6 of its row's and of the rows'
   distributions) that float CDFs cannot round away. */
typedef struct env_map {
    int width, height;   /* texels */
    float *rgb;          /* width·height·3 radiance (the file's RGB · scale), row-major from the top */
    float *row_cdf;      /* height + 1: cumulative probability of rows (marginal), [0] = 0, [h] = 1 */
    float *col_cdf;      /* height·(width + 1): per row, cumulative probability of its columns */
    float *row_omega;    /* height: solid angle of one texel of each row (sr) */
    double power;        /* ∫ luminance dω over the sphere (the texel sum), W·m⁻²-like */
    int has_xf;
    xform to_world;      /* light-to-world (directions only) */
    xform to_local;      /* its inverse */
    float det_local;     /* |det| of to_local's linear part: the solid-angle Jacobian's numerator */
} env_map;

/* Reads path's R, G, B channels (exrio_read), multiplies them by scale and builds the
   sampling distribution; to_world (light-to-world, invertible) may be NULL for identity.
   Errors name the file. */
hz_status env_load(env_map **out, const char *path, float scale, const xform *to_world, hz_error *err);
/* The same from width·height·3 texels in memory (copied), row 0 at the top. */
hz_status env_from_texels(env_map **out, int width, int height, const float *rgb, float scale,
                          const xform *to_world, hz_error *err);
void env_free(env_map *m);

/* Radiance seen along world direction dir (any length > 0). */
vec3 env_eval(const env_map *m, vec3 dir);
/* Samples a world direction with probability ∝ luminance; writes the unit direction and its
   solid-angle pdf (0 when the map is black) and returns the radiance along it. */
vec3 env_sample(const env_map *m, float u1, float u2, vec3 *dir, float *pdf);
/* Solid-angle pdf with which env_sample picks world direction dir. */
float env_pdf(const env_map *m, vec3 dir);

/* The equirect mapping in light space: a direction (any length > 0) to (u, v) in [0, 1]²
   and back (a unit direction). */
void env_dir_to_uv(vec3 d, float *u, float *v);
vec3 env_uv_to_dir(float u, float v);

#endif
