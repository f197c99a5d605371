/* grid: the uniform majorant grid baseline (placeholder API until it lands). */
#ifndef HZ_GRID_H
#define HZ_GRID_H
#include "haze/haze.h"
#include "vec.h"
struct hz_scene;
struct aggregate;
struct seg;
typedef struct grid_accel { int built; } grid_accel;
typedef struct grid_walk { int done; } grid_walk;
hz_status grid_build(grid_accel *g, const struct hz_scene *s, const struct aggregate *a, int resolution,
                     int threads, hz_error *err);
void grid_free(grid_accel *g);
void grid_walk_begin(grid_walk *w, const grid_accel *g, const ray3 *r, float tmin, float tmax, int cls,
                     int include_empty);
int grid_walk_next(grid_walk *w, const grid_accel *g, struct seg *s);
#endif
