/* vlight: emissive volumes as next-event-estimation light sources (Villemin & Hery 2013),
   sampled in proportion to emitted power through a per-volume table of cells, optionally
   weighted by a precomputed visibility term. */
#ifndef HZ_VLIGHT_H
#define HZ_VLIGHT_H

#include "scene.h"

/* The sampling table of one emissive volume. Cells tile the density's local bounds; a
   cell's weight is an estimate of its emitted power σa·Le (luminance): a blend of the mean
   of 8 point values and the conservative maximum from dens_range / nvdb_grid_range, so a
   cell whose maximum is 0 (no emission possible) has weight 0 and every other cell a
   positive one. With render.volume_light_sampling "visibility" the weight is multiplied by
   max(V, VL_VIS_FLOOR), V the transmittance from the cell's centre out of the volume's
   bounds, averaged over 14 directions (ray-marched through the volume's own density at
   build time). The table only shapes the pdf: the integrator uses a sampled point only for
   its direction, whose exact solid-angle pdf vl_dir_pdf gives, and estimates the emission
   along it with the collision estimator (integrator.c), so it is unbiased whatever the
   weights, as long as no emitting cell has weight 0. */
typedef struct vl_table {
    int volume;          /* scene volume index */
    int res[3];          /* cells per local axis */
    box3 local;          /* tiled box, the density's local bounds */
    vec3 cell;           /* cell size, local units */
    float *cdf;          /* res product entries: cumulative cell probabilities, last = 1 (owned) */
    float inv_cell_world; /* 1 / world volume of one cell (world units⁻³) */
    float power;         /* Σ weight · cell world volume: the volume's share among volume lights */
    float select;        /* probability that volume-light NEE picks this volume */
} vl_table;

#define VL_VIS_FLOOR 0.02f /* least visibility factor: self-shadowed cells stay reachable */
#define VL_MAX_SHARE 0.01f /* least weight of a cell that may emit, as a share of its bound */

/* Builds the table of every emissive volume that volume-light sampling can cover (emission,
   not matte, visible to indirect and shadow rays, static, in a scene without light links), per
   s->render.volume_light_sampling; VLIGHTS_COLLISION builds none. Sets each covered
   volume's `vlight`. Call after the volumes are prepared (vol_prepare, emission grids
   opened); calling again rebuilds (e.g. after changing the mode). */
hz_status vl_prepare(hz_scene *s, hz_error *err);
/* Releases the tables and clears every volume's `vlight`. */
void vl_free(hz_scene *s);

/* One point sampled on the volume lights. */
typedef struct vl_sample {
    vec3 p;              /* world point */
    float pdf;           /* world volume pdf (units⁻³), the volume's selection included */
    const vl_table *t;   /* the table it came from */
} vl_sample;

/* Picks a volume light by `select` (u0), a cell by the table's CDF (u1) and a point
   uniformly in it (u2, u3, u4). Returns 0 when the scene has no volume lights. */
int vl_sample_point(const hz_scene *s, float u0, float u1, float u2, float u3, float u4, vl_sample *out);
/* The world volume pdf with which vl_sample_point picks world point p of table t (0 outside
   its cells), the selection of t included. */
float vl_pdf(const hz_scene *s, const vl_table *t, vec3 p);
/* The solid-angle pdf with which the direction from o toward a vl_sample_point point is unit
   w: ∫ pdf_V(o + w·t) t² dt over t >= 0, summed over the volume lights (exact: a DDA through
   each table's cells). */
float vl_dir_pdf(const hz_scene *s, vec3 o, vec3 w);

#endif
