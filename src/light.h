/* light: sampling and evaluation of distant, sphere and environment lights. */
#ifndef HZ_LIGHT_H
#define HZ_LIGHT_H

#include "scene.h"

typedef struct light_sample {
    vec3 wi;      /* unit direction from the point toward the light */
    float dist;   /* distance to the light's surface (INFINITY for distant and environment) */
    vec3 li;      /* incident radiance (delta lights: irradiance) */
    float pdf;    /* solid-angle pdf (1 for delta lights) */
    int delta;    /* 1 when no other technique can sample this light */
} light_sample;

/* Samples light l as seen from p; returns 0 when it cannot contribute (p inside a sphere light). */
int light_sample_at(const light *l, vec3 p, float u1, float u2, light_sample *out);
/* Solid-angle pdf with which light_sample_at would choose direction wi from p (0 for delta
   lights or a direction that misses the light). */
float light_pdf(const light *l, vec3 p, vec3 wi);
/* Radiance that a ray leaving along d sees from environment light l. */
vec3 light_environment(const light *l, vec3 d);
/* Radiance of the distant lights' disks seen along d (only camera rays count these: other
   rays reach distant lights through next-event estimation alone). */
vec3 light_distant_disks(const hz_scene *s, vec3 d);
/* Nearest sphere light hit by the ray within (tmin, tmax); returns its index or -1. */
int light_hit_sphere(const hz_scene *s, const ray3 *r, float tmin, float tmax, float *t_hit);
/* Whether l takes part in next-event estimation. */
int light_samplable(const light *l);
/* Sets every light's selection probability for next-event estimation, in proportion to a
   rough power estimate as seen from the volumes (centre of `around`). */
void light_prepare_selection(hz_scene *s, box3 around);

#endif
