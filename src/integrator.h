/* integrator: unidirectional volumetric path tracing with next-event estimation, and the
   separate alpha pass. */
#ifndef HZ_INTEGRATOR_H
#define HZ_INTEGRATOR_H

#include "track.h"

typedef struct integ_counters {
    trk_counters trk;
    uint64_t shadow_rays, indirect_rays;
} integ_counters;

/* Radiance along a camera ray (lighting pass; it writes no alpha). */
vec3 integ_radiance(const hz_scene *s, ray3 r, rng *g, integ_counters *c);
/* Alpha along the same camera ray: 1 − transmittance to the first opaque hit, estimated by
   delta tracking (a 0/1 sample) or ratio tracking, per render.alpha_estimator. */
float integ_alpha(const hz_scene *s, ray3 r, rng *g, integ_counters *c);

#endif
