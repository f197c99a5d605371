/* integrator: unidirectional volumetric path tracing with next-event estimation, and the
   separate alpha pass with the matte correction. */
#ifndef HZ_INTEGRATOR_H
#define HZ_INTEGRATOR_H

#include "sampler.h"
#include "track.h"

typedef struct integ_counters {
    trk_counters trk[HZ_RAY_KINDS]; /* per kind of ray (HZ_RAYS_*) */
    uint64_t shadow_rays, indirect_rays;
} integ_counters;

/* The counters of a ray of class cls walked by the path itself: camera or indirect. */
#define INTEG_PATH(c, cls) (&(c)->trk[(cls) == RAY_CAMERA ? HZ_RAYS_CAMERA : HZ_RAYS_INDIRECT])

/* Density evaluations over every kind (the density_evals AOV). */
static inline uint64_t integ_density_evals(const integ_counters *c) {
    uint64_t n = 0;
    for (int k = 0; k < HZ_RAY_KINDS; ++k) n += c->trk[k].density_evals;
    return n;
}

/* One camera sample of the lighting pass, split the way the AOVs need it:
   radiance = emission + direct + indirect. */
typedef struct integ_result {
    vec3 radiance;   /* RGB of the beauty image */
    vec3 emission;   /* emitted light reaching the camera unscattered (volumes, lights) */
    vec3 direct;     /* light that scattered once on its way to the camera */
    vec3 indirect;   /* light that scattered two or more times */
    vec3 albedo;     /* albedo at the camera ray's first real collision (0 for none) */
    float depth;     /* distance to that collision (0 for none) */
    vec3 group[HZ_LIGHTGROUPS_MAX]; /* direct + indirect light from the lights of each light
                                       group (render.nlightgroups of them; the rest untouched) */
} integ_result;

/* Radiance along a camera ray (lighting pass; it writes no alpha), drawing the slots of the
   dimension table from sp and everything else from its stream (sampler.h). */
void integ_radiance(const hz_scene *s, ray3 r, sampler *sp, integ_counters *c, integ_result *out);
/* Alpha along the same camera ray: 1 − T_n − α_m to the first opaque hit, estimated by delta
   tracking (a 0/1 sample: 1 when the first collision belongs to a non-matte volume or an
   opaque surface) or by ratio tracking with the matte correction, per render.alpha_estimator. */
float integ_alpha(const hz_scene *s, ray3 r, rng *g, integ_counters *c);
/* The same, and with event not NULL the distance along the camera ray at which the sample
   ends (for delta tracking: its first collision, opaque hit or matte), for deep output. */
float integ_alpha_at(const hz_scene *s, ray3 r, rng *g, integ_counters *c, float *event);

#endif
