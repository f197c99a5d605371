/* volume: a density field placed in the world with its material; extinction queries. */
#ifndef HZ_VOLUME_H
#define HZ_VOLUME_H

#include "scene.h"

/* Extinction (1/unit) of volume v at world point p and time; counts one density evaluation
   when the point is inside the volume's bounds (the bounds test itself is free). */
static inline float vol_extinction(const volume *v, vec3 p, uint64_t *density_evals);
/* Conservative [lo, hi] of v's extinction over a world box, for the whole shutter. */
void vol_range_world(const volume *v, box3 wb, float *lo, float *hi);
/* Fills to_world/to_local, world_bounds, max_extinction after loading. */
hz_status vol_prepare(volume *v, hz_error *err);

static inline float vol_extinction(const volume *v, vec3 p, uint64_t *density_evals) {
    if (!box_inside(v->world_bounds, p)) return 0.0f;
    vec3 q = xf_point(&v->to_local, p);
    if (!box_inside(v->density.bounds, q)) return 0.0f;
    ++*density_evals;
    return dens_eval(&v->density, q) * v->density_scale;
}

#endif
