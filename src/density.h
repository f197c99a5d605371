/* density: scalar density fields in local space, each with density(p) and a conservative
   range(box). The octree's correctness rests on range() never underestimating. */
#ifndef HZ_DENSITY_H
#define HZ_DENSITY_H

#include <stdint.h>
#include "haze/haze.h"
#include "vec.h"

enum { DENS_CONSTANT = 0, DENS_SPHERE, DENS_DENSE, DENS_NANOVDB, DENS_NOISE };

/* min/max pyramid of a dense grid: level 0 is per cell, level k per 2^k cells a side */
typedef struct dens_pyramid {
    int levels;
    int res[24][3];
    float *mn[24], *mx[24];
} dens_pyramid;

typedef struct dens_field {
    int type;
    box3 bounds;        /* local-space support; density is 0 outside (sphere: its cube) */
    float value;        /* constant, sphere: density inside */
    float radius;       /* sphere: outer radius, centred at the local origin */
    float falloff;      /* sphere: width over which density falls linearly to 0 inside radius */
    int res[3];         /* dense: cells per axis */
    float *values;      /* dense: nx·ny·nz, x fastest (owned) */
    dens_pyramid pyr;   /* dense */
    float frequency;    /* noise: lattice cells per local unit */
    int octaves;        /* noise */
    uint32_t seed;      /* noise */
    float coverage;     /* noise: 0..1, the fraction of the shape that is filled */
    float sharpness;    /* noise: contrast of the density edge, > 0 */
    char *file;         /* dense / nanovdb: source file (owned) */
    char grid[64];      /* nanovdb grid name */
    void *vdb;          /* nanovdb: reader state (nanovdb issue) */
} dens_field;

float dens_eval(const dens_field *f, vec3 p);
/* Conservative [lo, hi] of density over the local box b (trilinear support included). */
void dens_range(const dens_field *f, box3 b, float *lo, float *hi);
/* Precomputes what eval and range need (pyramid, noise bound). */
hz_status dens_prepare(dens_field *f, hz_error *err);
void dens_free(dens_field *f);

/* Noise building block, exposed for tests: fractal value noise in [-1, 1]. */
float dens_fbm(const dens_field *f, vec3 p);

#endif
