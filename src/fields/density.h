/* density: scalar density fields in local space, each with density(p) and a conservative
   range(box). The octree's correctness rests on range() never underestimating. */
#ifndef HZ_DENSITY_H
#define HZ_DENSITY_H

#include <stdint.h>
#include "haze/haze.h"
#include "vec.h"

/* in the order of the scene format's type names (scene_load.c reads them by index);
   DENS_CALLBACK: the caller's functions (hz_set_density_callbacks), in scenes built by calls */
enum { DENS_CONSTANT = 0, DENS_SPHERE, DENS_DENSE, DENS_NANOVDB, DENS_NOISE, DENS_OPENVDB, DENS_CALLBACK };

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
    char *file;         /* dense / nanovdb / openvdb: source file (owned) */
    char grid[64];      /* nanovdb / openvdb grid name */
    int level_set_fog;  /* openvdb: read a level set as fog (density.level_set "fog") */
    void *vdb;          /* nanovdb / openvdb: the density grid (nvdb_grid, a cache reference) */
    /* nanovdb velocity blur (Eulerian, density.velocity): at local point q and time t the
       density is the stored one at q − vel_scale·v(q)·(t − vel_time), v the vec3 grid
       vel_grid of the same file sampled trilinearly at q, in local units per time unit */
    char vel_grid[64];  /* "" : no velocity */
    float vel_scale;    /* multiplies the grid's vectors */
    float vel_time;     /* the time the stored density is at */
    float vel_window[2]; /* the times it is queried at: the shutter (dens_set_window) */
    float vel_dt;       /* largest |t − vel_time| over vel_window (padded) */
    vec3 vel_max;       /* per axis, the largest |vel_scale·v| any sample can give (padded) */
    box3 vel_support;   /* the density grid's own support; bounds = it grown by vel_max·vel_dt */
    void *vel;          /* the velocity grid (nvdb_grid, a cache reference), or NULL */
    hz_density_value_fn cb_value; /* callback: density at a local point (the caller's) */
    hz_density_range_fn cb_range; /* callback: conservative range over a local box */
    void *cb_user;      /* callback: their argument (the caller's) */
} dens_field;

/* A field read from a grid file (nanovdb or openvdb): one sampler serves both. */
static inline int dens_is_grid(const dens_field *f) { return f->type == DENS_NANOVDB || f->type == DENS_OPENVDB; }

struct nvdb_grid;
/* Opens another grid of a grid field's file (emission), as the density was opened (format,
   level-set flag), through the grid cache. Errors start with the reader's "<file>: ". */
hz_status dens_open_grid(const dens_field *f, const char *name, int kind, struct nvdb_grid **out, hz_error *err);

/* Density at local point p as stored (a field with velocity: at its time vel_time; use
   dens_advect first for another time). */
float dens_eval(const dens_field *f, vec3 p);
/* Conservative [lo, hi] of density over the local box b (trilinear support included); a
   field with velocity: of the advected density at any time of its window. */
void dens_range(const dens_field *f, box3 b, float *lo, float *hi);
/* Precomputes what eval and range need (pyramid, noise bound; nanovdb and openvdb: opens
   the grids, velocity included, through the grid cache of nanovdb.h). */
hz_status dens_prepare(dens_field *f, hz_error *err);
/* Velocity blur: the local point whose stored density is at q at `time`,
   q − vel_scale·v(q)·(time − vel_time) (q itself when f has no velocity or time is vel_time).
   No allocation; thread-safe. */
vec3 dens_advect(const dens_field *f, vec3 q, float time);
/* Velocity blur: per axis, how far the points of local box b can be traced back over the
   window (what dens_range grows b by); 0 without velocity. */
vec3 dens_vel_reach(const dens_field *f, box3 b);
/* Sets the times a field with velocity is queried at to [t0, t1] (the shutter): vel_dt and
   the bounds grown by the displacement they allow. No-op without velocity. */
void dens_set_window(dens_field *f, float t0, float t1);
void dens_free(dens_field *f);

/* Noise building block, exposed for tests: fractal value noise in [-1, 1]. */
float dens_fbm(const dens_field *f, vec3 p);

#endif
