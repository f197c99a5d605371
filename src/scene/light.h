/* light: sampling and evaluation of distant, sphere, quad and environment lights. */
#ifndef HZ_LIGHT_H
#define HZ_LIGHT_H

#include "scene.h"

typedef struct env_map env_map; /* envmap.h */

typedef struct light_sample {
    vec3 wi;      /* unit direction from the point toward the light */
    float dist;   /* distance to the light's surface (INFINITY for distant and environment) */
    vec3 li;      /* incident radiance (delta lights: irradiance) */
    float pdf;    /* solid-angle pdf (1 for delta lights) */
    int delta;    /* 1 when no other technique can sample this light */
} light_sample;

/* Loads every environment light's map (the file's RGB × scale, with its sampling
   distribution); call once after loading, before light_prepare_selection and rendering.
   Errors name the scene file, the light (lights[i].map) and the image. The scene's lights
   must not move or change their `map` strings until light_free_all. Calling it again
   reloads. Without it, a light with a map contributes nothing. */
hz_status light_prepare(hz_scene *s, hz_error *err);
/* Releases what light_prepare loaded; call before the scene's lights are freed. */
void light_free_all(hz_scene *s);
/* The loaded map of environment light l, or NULL (constant, or not prepared). */
const env_map *light_env_map(const light *l);

/* Samples light l as seen from p; returns 0 when it cannot contribute (p inside a sphere
   light or on the unlit side of a quad, a black map). Quads: uniform in solid angle for
   rectangles (spherical rectangle sampling), else uniform by area. */
int light_sample_at(const light *l, vec3 p, float u1, float u2, light_sample *out);
/* Solid-angle pdf with which light_sample_at would choose direction wi (unit) from p (0 for
   delta lights or a direction that misses the light, or the lit side of a quad). */
float light_pdf(const light *l, vec3 p, vec3 wi);
/* Radiance that a ray leaving along d sees from environment light l. */
vec3 light_environment(const light *l, vec3 d);
/* Radiance that ray r sees from light l, which it hits at distance t (light_hit): sphere
   radiance, a quad's radiance from its lit side and 0 from its back, the environment's
   radiance along r->d. */
vec3 light_emitted(const light *l, const ray3 *r, float t);
/* Radiance that a ray leaving along unit d, meeting no surface or sphere or quad light, sees
   from light l: an environment's radiance, or a distant light's disk (uniform, E/Ω inside
   its cone when its angle is > 0); 0 for other lights. Next-event estimation samples a disk
   as a delta light (light_sample_at), so the integrator counts it here only where no such
   estimate was made: camera rays and rays after a specular event. */
vec3 light_escaped(const light *l, vec3 d);
/* Nearest sphere or quad light hit by the ray within (tmin, tmax); returns its index or -1.
   Quads stop rays from both sides (only the lit side emits: see light_emitted). */
int light_hit(const hz_scene *s, const ray3 *r, float tmin, float tmax, float *t_hit);
/* The same for a ray of a class: camera rays (camera nonzero) pass through the lights with
   "camera_visible": false. */
int light_hit_ray(const hz_scene *s, const ray3 *r, float tmin, float tmax, int camera, float *t_hit);
/* Former name of light_hit (same behaviour, quads included). */
int light_hit_sphere(const hz_scene *s, const ray3 *r, float tmin, float tmax, float *t_hit);
/* Whether l takes part in next-event estimation. */
int light_samplable(const light *l);
/* Sets every light's selection probability for next-event estimation, in proportion to a
   rough power estimate as seen from the volumes (centre of `around`). Call after
   light_prepare (an environment map's estimate is π × its average luminance). */
void light_prepare_selection(hz_scene *s, box3 around);

#endif
