/* grid: the uniform majorant grid baseline (pbrt-v4 style), walked with a 3D DDA. */
#ifndef HZ_GRID_H
#define HZ_GRID_H

#include <stddef.h>
#include <stdint.h>
#include "haze/haze.h"
#include "segment.h"
#include "vec.h"

struct aggregate;
struct accel_input;

#define GRID_MAX_RES 1024 /* cells per axis; 1024^3 cells would already be 30 GB */
#define GRID_BYTES_PER_CELL (RAY_CLASSES * 8 + 4)

typedef struct grid_range { float min, max; } grid_range;

/* res^3 cells over the aggregate's bounds, x fastest, structure of arrays. */
typedef struct grid_accel {
    box3 bounds;                     /* world */
    int res;                         /* cells per axis */
    uint32_t ncells;
    grid_range *range[RAY_CLASSES];  /* per class, per cell (1/unit) */
    uint32_t *link;                  /* per cell: offset of its list in the pool */
    uint32_t *lists;                 /* list pool: at an offset, a count then volume indices */
    size_t nlist_words;
    uint32_t distinct_lists;
    int built;
} grid_accel;

/* Caller-allocated DDA state (Amanatides & Woo 1987). */
typedef struct grid_walk {
    float o[3], inv[3];              /* ray origin and 1/direction, world */
    uint8_t flat[3];                 /* the ray does not move along this axis */
    int cell[3], step[3];
    float tnext[3];                  /* t of the next cell boundary per axis (+inf if flat) */
    float t, tend;                   /* current position, end of the walk */
    int cls, include_empty, done;
} grid_walk;

typedef struct grid_stats {
    uint32_t cells, empty_cells, distinct_lists;
    size_t bytes;                    /* cell arrays + list pool */
    double mean_volumes_per_cell;
} grid_stats;

hz_status grid_build(grid_accel *g, const struct accel_input *s, const struct aggregate *a, int resolution,
                     int threads, hz_error *err);
void grid_free(grid_accel *g);
void grid_walk_begin(grid_walk *w, const grid_accel *g, const ray3 *r, float tmin, float tmax, int cls,
                     int include_empty);
/* Next cell segment in increasing t; 0 when the walk is over. */
int grid_walk_next(grid_walk *w, const grid_accel *g, struct seg *s);

/* Cell holding the world point p, or UINT32_MAX outside; its box through the optional box. */
uint32_t grid_locate(const grid_accel *g, vec3 p, box3 *box);
/* The volume list of a cell (count through n). */
const uint32_t *grid_cell_list(const grid_accel *g, uint32_t cell, uint32_t *n);
void grid_info(const grid_accel *g, grid_stats *out);

#endif
